#include "core/geodesic/dijkstra.h"

#include <limits>
#include <queue>
#include <utility>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {

DijkstraDistanceSolver::DijkstraDistanceSolver(std::shared_ptr<const MeshData> data)
    : DistanceSolver(std::move(data)) {
  const MeshData& d = mesh_data();
  const Eigen::VectorXd lengths = EdgeLengths(d.mesh, d.topology);
  neighbor_length_.resize(d.topology.neighbors.size());
  for (size_t k = 0; k < neighbor_length_.size(); ++k) {
    neighbor_length_[k] = lengths[d.topology.neighbor_edge[k]];
  }
}

absl::StatusOr<std::shared_ptr<const DijkstraDistanceSolver>> DijkstraDistanceSolver::Create(
    std::shared_ptr<const MeshData> data) {
  return std::shared_ptr<const DijkstraDistanceSolver>(
      new DijkstraDistanceSolver(std::move(data)));
}

size_t DijkstraDistanceSolver::MemoryBytes() const {
  return sizeof(*this) + neighbor_length_.size() * sizeof(double);
}

void DijkstraDistanceSolver::SingleSource(VertexId source, Eigen::Ref<Eigen::VectorXd> out) const {
  const MeshTopology& t = mesh_data().topology;
  out.setConstant(std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> heap;
  out[source] = 0.0;
  heap.emplace(0.0, source);
  while (!heap.empty()) {
    const auto [dist, v] = heap.top();
    heap.pop();
    if (dist > out[v]) continue;  // stale entry
    for (int32_t k = t.offsets[v]; k < t.offsets[v + 1]; ++k) {
      const int32_t w = t.neighbors[k];
      const double nd = dist + neighbor_length_[k];
      if (nd < out[w]) {
        out[w] = nd;
        heap.emplace(nd, w);
      }
    }
  }
}

absl::StatusOr<Eigen::MatrixXd> DijkstraDistanceSolver::ComputeDistances(
    absl::Span<const VertexId> sources, const StopCondition& stop) const {
  Eigen::MatrixXd out(mesh_data().num_vertices(), static_cast<int>(sources.size()));
  for (size_t j = 0; j < sources.size(); ++j) {
    // One source is ~20 ms at 100k vertices.
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn(absl::StrCat("Dijkstra, after ", j, " of ", sources.size(), " sources"), s);
    }
    SingleSource(sources[j], out.col(j));
  }
  return out;
}

}  // namespace fuzzygeo
