// Painting per-vertex colours on a mesh for pictures: marker disks around points, and a palette
// of distinct colours for numbered markers (correspondence pictures, feature points).
#ifndef FUZZYGEO_CORE_IO_VERTEX_PAINTING_H_
#define FUZZYGEO_CORE_IO_VERTEX_PAINTING_H_

#include <cstdint>

#include <Eigen/Core>

#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

using VertexColors = Eigen::Matrix<uint8_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Paints, around each center, the patch of vertices within Euclidean distance
// radius * sqrt(surface area) that is reached along edges (so a marker does not jump to a
// nearby other part, e.g. a neighbouring finger). `colors` is #V x 3.
void PaintVertexDisks(const MeshData& data, absl::Span<const VertexId> centers, double radius,
                      const Eigen::Matrix<uint8_t, 1, 3>& color, VertexColors* colors);

// The i-th of 20 distinct, well separated colours (i wraps around).
Eigen::Matrix<uint8_t, 1, 3> PaletteColor(int i);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IO_VERTEX_PAINTING_H_
