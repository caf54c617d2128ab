#include "core/match/dense_sampling.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <utility>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

using Item = std::pair<double, int32_t>;

// Max-heap order on (distance, vertex): farther first, ties to the lower vertex id, so the
// samples do not depend on the heap's history.
struct Farther {
  bool operator()(const Item& x, const Item& y) const {
    return x.first < y.first || (x.first == y.first && x.second > y.second);
  }
};

}  // namespace

absl::StatusOr<VertexSamples> FarthestPointSamples(const MeshData& data, int count,
                                                   absl::Span<const VertexId> seeds,
                                                   const StopCondition& stop) {
  if (count < 1) {
    return absl::InvalidArgumentError(absl::StrCat("sample count = ", count, " must be >= 1"));
  }
  if (absl::Status s = ValidateVertexIds(data.mesh, seeds, "seeds"); !s.ok()) return s;
  const int n = data.num_vertices();
  const MeshTopology& t = data.topology;
  const VertexMatrix& x = data.mesh.vertices;
  std::vector<double> length(t.neighbors.size());
  for (int v = 0; v < n; ++v) {
    for (int k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      length[k] = (x.row(t.neighbors[k]) - x.row(v)).norm();
    }
  }
  constexpr double kInf = std::numeric_limits<double>::infinity();
  VertexSamples out;
  out.cell.assign(n, -1);
  out.parent.assign(n, -1);
  std::vector<double>& dist = out.distance;
  dist.assign(n, kInf);
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  // The farthest vertex, lazily: every distance decrease pushes an entry; entries whose
  // distance is stale, or whose vertex was chosen, are skipped when they surface.
  std::priority_queue<Item, std::vector<Item>, Farther> farthest;
  // Adds sample v and relaxes only the vertices it is now nearest to.
  auto add = [&](VertexId v) {
    const int32_t index = static_cast<int32_t>(out.vertices.size());
    out.vertices.push_back(v);
    dist[v] = 0;
    out.cell[v] = index;
    out.parent[v] = -1;
    heap.push({0.0, v});
    while (!heap.empty()) {
      const auto [d, u] = heap.top();
      heap.pop();
      if (d > dist[u]) continue;
      for (int k = t.offsets[u]; k < t.offsets[u + 1]; ++k) {
        const int32_t w = t.neighbors[k];
        const double dw = d + length[k];
        if (dw < dist[w]) {
          dist[w] = dw;
          out.cell[w] = index;
          out.parent[w] = u;
          heap.push({dw, w});
          farthest.push({dw, w});
        }
      }
    }
  };
  std::vector<uint8_t> chosen(n, 0);
  for (VertexId s : seeds) {
    if (chosen[s] || static_cast<int>(out.vertices.size()) >= count) continue;
    chosen[s] = 1;
    add(s);
  }
  if (out.vertices.empty()) {
    // No seed: start from the vertex farthest from the first vertex with area (a stable,
    // extremal start; vertex 0 itself may be an unreferenced vertex, alone in its component).
    VertexId start = 0;
    while (start + 1 < n && !(data.vertex_areas[start] > 0)) ++start;
    add(start);
    int far = 0;
    for (int v = 0; v < n; ++v) {
      if (std::isfinite(dist[v]) && dist[v] > dist[far]) far = v;
    }
    std::fill(dist.begin(), dist.end(), kInf);
    std::fill(out.cell.begin(), out.cell.end(), -1);
    std::fill(out.parent.begin(), out.parent.end(), -1);
    out.vertices.clear();
    farthest = {};
    chosen[far] = 1;
    add(far);
  }
  while (static_cast<int>(out.vertices.size()) < count) {
    if (out.vertices.size() % 64 == 0) {
      if (absl::Status s = stop.Check(); !s.ok()) {
        return StoppedIn(absl::StrCat("farthest-point sampling, after ", out.vertices.size(),
                                      " of ", count, " samples"),
                         s);
      }
    }
    while (!farthest.empty() &&
           (chosen[farthest.top().second] || farthest.top().first != dist[farthest.top().second])) {
      farthest.pop();
    }
    if (farthest.empty()) break;  // every reachable vertex is a sample
    const int32_t far = farthest.top().second;
    farthest.pop();
    chosen[far] = 1;
    add(far);
  }
  out.cell_area = Eigen::VectorXd::Zero(static_cast<int>(out.vertices.size()));
  for (int v = 0; v < n; ++v) {
    if (out.cell[v] < 0) continue;
    out.cell_area[out.cell[v]] += data.vertex_areas[v];
    out.radius = std::max(out.radius, dist[v]);
  }
  return out;
}

}  // namespace fuzzygeo
