// Pictures of correspondences like the paper's Figures 6-12: two meshes side by side in one
// coloured PLY, source point i and its image in the same colour.
#ifndef FUZZYGEO_CORE_IO_CORRESPONDENCE_PICTURE_H_
#define FUZZYGEO_CORE_IO_CORRESPONDENCE_PICTURE_H_

#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

// B is scaled to A's bounding-box diagonal and placed to A's right (+x), both light grey; a disk
// of radius * sqrt(area) around a_points[i] on A and around b_points[map[i]] on B is painted in
// PaletteColor(i). InvalidArgument for a map of the wrong size or out-of-range positions.
absl::StatusOr<std::string> EncodeCorrespondencePly(const MeshData& a, const MeshData& b,
                                                    absl::Span<const VertexId> a_points,
                                                    absl::Span<const VertexId> b_points,
                                                    absl::Span<const int> map,
                                                    double radius = 0.06);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IO_CORRESPONDENCE_PICTURE_H_
