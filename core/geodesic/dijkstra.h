// Dijkstra's algorithm on the mesh's 1-skeleton: the paper's distance (Section 3: "Dijkstra's
// algorithm ... over the 1-skeleton of the mesh ... O(n log n)").
#ifndef FUZZYGEO_CORE_GEODESIC_DIJKSTRA_H_
#define FUZZYGEO_CORE_GEODESIC_DIJKSTRA_H_

#include <vector>

#include "core/geodesic/distance_solver.h"

namespace fuzzygeo {

// Stateful: stores the adjacency with edge lengths once; each query runs one Dijkstra per
// source with a binary heap. Thread-safe.
class DijkstraDistanceSolver final : public DistanceSolver {
 public:
  static absl::StatusOr<std::shared_ptr<const DijkstraDistanceSolver>> Create(
      std::shared_ptr<const MeshData> data);

  DistanceMethod method() const override { return DistanceMethod::kDijkstra; }
  size_t MemoryBytes() const override;

  // One field, #V, written into `out` (resized). Exposed for benchmarks.
  void SingleSource(VertexId source, Eigen::Ref<Eigen::VectorXd> out) const;

 private:
  explicit DijkstraDistanceSolver(std::shared_ptr<const MeshData> data);
  absl::StatusOr<Eigen::MatrixXd> ComputeDistances(absl::Span<const VertexId> sources,
                                                   const StopCondition& stop) const override;

  std::vector<double> neighbor_length_;  // aligned with topology.neighbors
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_DIJKSTRA_H_
