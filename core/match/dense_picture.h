// A picture of a dense map: both meshes in one coloured PLY (for f3d or MeshLab), the source
// coloured by its own coordinates (x, y, z over its bounding box -> red, green, blue) and the
// target by the colours the map carries over, with the sparse matches marked in the same
// palette colour on both sides. A good map shows the same smooth rainbow on both shapes; a
// flip or a fold shows as a colour jump.
#ifndef FUZZYGEO_CORE_MATCH_DENSE_PICTURE_H_
#define FUZZYGEO_CORE_MATCH_DENSE_PICTURE_H_

#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/io/vertex_painting.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

// #V_target x 3 colours from the source colours through the dense map (#V_source target
// vertices): a target vertex takes the mean colour of the source vertices mapped onto it, and one
// that nothing maps onto takes the colour of the nearest such vertex along the target's edges.
VertexColors TransferColors(const MeshData& target, absl::Span<const VertexId> dense_map,
                            const VertexColors& source_colors);

// Source colours from its coordinates: (p - bbox_min) / (bbox_max - bbox_min), per axis.
VertexColors CoordinateColors(const Mesh& mesh);

// Binary PLY: the source, and the target scaled to the source's bounding-box diagonal and
// placed to its right (+x). Disks of radius marker_radius * sqrt(area) around each sparse match
// (source_points[i] and target_points[i] in PaletteColor(i)). InvalidArgument for a dense map of
// the wrong size, out-of-range ids or sparse lists of different lengths.
absl::StatusOr<std::string> EncodeDenseMapPly(const MeshData& source, const MeshData& target,
                                              absl::Span<const VertexId> dense_map,
                                              absl::Span<const VertexId> source_points,
                                              absl::Span<const VertexId> target_points,
                                              double marker_radius = 0.02);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_PICTURE_H_
