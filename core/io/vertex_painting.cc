#include "core/io/vertex_painting.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace fuzzygeo {

void PaintVertexDisks(const MeshData& data, absl::Span<const VertexId> centers, double radius,
                      const Eigen::Matrix<uint8_t, 1, 3>& color, VertexColors* colors) {
  const double r = radius * std::sqrt(data.stats.surface_area);
  const MeshTopology& t = data.topology;
  std::vector<VertexId> stack;
  std::vector<uint8_t> seen(data.num_vertices(), 0);
  for (VertexId c : centers) {
    const Eigen::RowVector3d center = data.mesh.vertices.row(c);
    std::fill(seen.begin(), seen.end(), 0);
    stack.assign(1, c);
    seen[c] = 1;
    while (!stack.empty()) {
      const VertexId v = stack.back();
      stack.pop_back();
      colors->row(v) = color;
      for (int32_t e = t.offsets[v]; e < t.offsets[v + 1]; ++e) {
        const VertexId u = t.neighbors[e];
        if (!seen[u] && (data.mesh.vertices.row(u) - center).norm() <= r) {
          seen[u] = 1;
          stack.push_back(u);
        }
      }
    }
  }
}

Eigen::Matrix<uint8_t, 1, 3> PaletteColor(int i) {
  // Tableau 20, strong colours first.
  static constexpr uint8_t kColors[20][3] = {
      {31, 119, 180},  {255, 127, 14},  {44, 160, 44},   {214, 39, 40},   {148, 103, 189},
      {140, 86, 75},   {227, 119, 194}, {188, 189, 34},  {23, 190, 207},  {127, 127, 127},
      {174, 199, 232}, {255, 187, 120}, {152, 223, 138}, {255, 152, 150}, {197, 176, 213},
      {196, 156, 148}, {247, 182, 210}, {219, 219, 141}, {158, 218, 229}, {199, 199, 199}};
  const auto* c = kColors[((i % 20) + 20) % 20];
  return Eigen::Matrix<uint8_t, 1, 3>(c[0], c[1], c[2]);
}

}  // namespace fuzzygeo
