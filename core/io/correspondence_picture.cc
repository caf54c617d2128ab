#include "core/io/correspondence_picture.h"

#include <algorithm>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/field_io.h"
#include "core/io/vertex_painting.h"
#include "core/mesh/generators.h"

namespace fuzzygeo {

absl::StatusOr<std::string> EncodeCorrespondencePly(const MeshData& a, const MeshData& b,
                                                    absl::Span<const VertexId> a_points,
                                                    absl::Span<const VertexId> b_points,
                                                    absl::Span<const int> map, double radius) {
  if (map.size() != a_points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("the map has ", map.size(),
                                                   " entries for ", a_points.size(),
                                                   " source points"));
  }
  for (size_t i = 0; i < map.size(); ++i) {
    if (map[i] < 0 || map[i] >= static_cast<int>(b_points.size())) {
      return absl::InvalidArgumentError(absl::StrCat("map[", i, "] = ", map[i],
                                                     " is not a target position"));
    }
  }
  if (absl::Status s = ValidateVertexIds(a.mesh, a_points, "a_points"); !s.ok()) return s;
  if (absl::Status s = ValidateVertexIds(b.mesh, b_points, "b_points"); !s.ok()) return s;
  VertexColors ca(a.num_vertices(), 3), cb(b.num_vertices(), 3);
  ca.rowwise() = Eigen::Matrix<uint8_t, 1, 3>(200, 200, 200);
  cb.rowwise() = Eigen::Matrix<uint8_t, 1, 3>(200, 200, 200);
  std::vector<VertexId> images;
  for (int position : map) images.push_back(b_points[position]);
  return EncodeSideBySidePly(a, std::move(ca), b, std::move(cb), a_points, images, radius);
}

absl::StatusOr<std::string> EncodeSideBySidePly(const MeshData& a, VertexColors a_colors,
                                                const MeshData& b, VertexColors b_colors,
                                                absl::Span<const VertexId> a_points,
                                                absl::Span<const VertexId> b_points,
                                                double radius) {
  for (size_t i = 0; i < a_points.size() && i < b_points.size(); ++i) {
    const VertexId pa[1] = {a_points[i]};
    const VertexId pb[1] = {b_points[i]};
    PaintVertexDisks(a, pa, radius, PaletteColor(static_cast<int>(i)), &a_colors);
    PaintVertexDisks(b, pb, radius, PaletteColor(static_cast<int>(i)), &b_colors);
  }
  // B at A's scale, to A's right with a gap of 10% of A's width.
  const Eigen::RowVector3d a_min = a.mesh.vertices.colwise().minCoeff();
  const Eigen::RowVector3d a_max = a.mesh.vertices.colwise().maxCoeff();
  const Eigen::RowVector3d b_min = b.mesh.vertices.colwise().minCoeff();
  const Eigen::RowVector3d b_max = b.mesh.vertices.colwise().maxCoeff();
  const double scale = (a_max - a_min).norm() / std::max(1e-300, (b_max - b_min).norm());
  Mesh moved = b.mesh;
  const Eigen::RowVector3d b_center = 0.5 * (b_min + b_max);
  const Eigen::RowVector3d a_center = 0.5 * (a_min + a_max);
  for (int v = 0; v < moved.num_vertices(); ++v) {
    moved.vertices.row(v) = (moved.vertices.row(v) - b_center) * scale + a_center;
  }
  const double a_width = a_max.x() - a_min.x();
  const double b_width = (b_max.x() - b_min.x()) * scale;
  moved.vertices.col(0).array() += 0.55 * (a_width + b_width) + 0.1 * a_width;
  const Mesh both = ConcatenateMeshes({a.mesh, moved});
  VertexColors colors(both.num_vertices(), 3);
  colors << a_colors, b_colors;
  return EncodeFieldPly(both, Eigen::VectorXd::Zero(both.num_vertices()), colors);
}

}  // namespace fuzzygeo
