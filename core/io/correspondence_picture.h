// Pictures of correspondences like the paper's Figures 6-12: two meshes side by side in one
// coloured PLY, source point i and its image in the same colour.
#ifndef FUZZYGEO_CORE_IO_CORRESPONDENCE_PICTURE_H_
#define FUZZYGEO_CORE_IO_CORRESPONDENCE_PICTURE_H_

#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/io/vertex_painting.h"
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

// The layout both pictures share: B scaled to A's bounding-box diagonal and placed to A's right
// (+x, a gap of 10% of A's width), in one coloured PLY; `a_colors` / `b_colors` are #V x 3.
// Each match i (a_points[i] on A, b_points[i] on B) is first painted as a disk of
// radius * sqrt(area) in PaletteColor(i). The ids must be valid (the callers check them).
absl::StatusOr<std::string> EncodeSideBySidePly(const MeshData& a, VertexColors a_colors,
                                                const MeshData& b, VertexColors b_colors,
                                                absl::Span<const VertexId> a_points,
                                                absl::Span<const VertexId> b_points,
                                                double radius);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_IO_CORRESPONDENCE_PICTURE_H_
