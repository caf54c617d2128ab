#include "core/match/dense_picture.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/correspondence_picture.h"
#include "core/io/field_io.h"
#include "core/io/vertex_painting.h"

namespace fuzzygeo {

VertexColors CoordinateColors(const Mesh& mesh) {
  const Eigen::RowVector3d lo = mesh.vertices.colwise().minCoeff();
  const Eigen::RowVector3d hi = mesh.vertices.colwise().maxCoeff();
  const Eigen::RowVector3d span = (hi - lo).cwiseMax(1e-300);
  VertexColors c(mesh.num_vertices(), 3);
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    for (int k = 0; k < 3; ++k) {
      const double t = std::clamp((mesh.vertices(v, k) - lo[k]) / span[k], 0.0, 1.0);
      c(v, k) = static_cast<uint8_t>(std::lround(30 + 225 * t));  // keep away from black
    }
  }
  return c;
}

VertexColors TransferColors(const MeshData& target, absl::Span<const VertexId> dense_map,
                            const VertexColors& source_colors) {
  const int n = target.num_vertices();
  Eigen::MatrixXd sum = Eigen::MatrixXd::Zero(n, 3);
  std::vector<int> count(n, 0);
  for (size_t x = 0; x < dense_map.size(); ++x) {
    sum.row(dense_map[x]) += source_colors.row(static_cast<int>(x)).cast<double>();
    ++count[dense_map[x]];
  }
  // Unmapped vertices: the colour of the nearest mapped vertex along edges.
  std::vector<double> dist(n, std::numeric_limits<double>::infinity());
  std::vector<int> from(n, -1);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  for (int v = 0; v < n; ++v) {
    if (count[v] > 0) {
      dist[v] = 0;
      from[v] = v;
      heap.push({0.0, v});
    }
  }
  const MeshTopology& t = target.topology;
  const VertexMatrix& p = target.mesh.vertices;
  while (!heap.empty()) {
    const auto [d, v] = heap.top();
    heap.pop();
    if (d > dist[v]) continue;
    for (int k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      const int u = t.neighbors[k];
      const double du = d + (p.row(u) - p.row(v)).norm();
      if (du < dist[u]) {
        dist[u] = du;
        from[u] = from[v];
        heap.push({du, u});
      }
    }
  }
  VertexColors out(n, 3);
  for (int v = 0; v < n; ++v) {
    if (from[v] < 0) {
      out.row(v) = Eigen::Matrix<uint8_t, 1, 3>(128, 128, 128);
      continue;
    }
    const Eigen::RowVector3d c = sum.row(from[v]) / count[from[v]];
    for (int k = 0; k < 3; ++k) out(v, k) = static_cast<uint8_t>(std::lround(c[k]));
  }
  return out;
}

absl::StatusOr<std::string> EncodeDenseMapPly(const MeshData& source, const MeshData& target,
                                              absl::Span<const VertexId> dense_map,
                                              absl::Span<const VertexId> source_points,
                                              absl::Span<const VertexId> target_points,
                                              double marker_radius) {
  if (static_cast<int>(dense_map.size()) != source.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat("the dense map has ", dense_map.size(),
                                                   " entries for ", source.num_vertices(),
                                                   " source vertices"));
  }
  if (absl::Status s = ValidateVertexIds(target.mesh, dense_map, "dense_map"); !s.ok()) return s;
  if (source_points.size() != target_points.size()) {
    return absl::InvalidArgumentError(absl::StrCat("source_points has ", source_points.size(),
                                                   " entries, target_points ",
                                                   target_points.size()));
  }
  if (absl::Status s = ValidateVertexIds(source.mesh, source_points, "source_points"); !s.ok()) {
    return s;
  }
  if (absl::Status s = ValidateVertexIds(target.mesh, target_points, "target_points"); !s.ok()) {
    return s;
  }
  VertexColors ca = CoordinateColors(source.mesh);
  VertexColors cb = TransferColors(target, dense_map, ca);
  return EncodeSideBySidePly(source, std::move(ca), target, std::move(cb), source_points,
                             target_points, marker_radius);
}

}  // namespace fuzzygeo
