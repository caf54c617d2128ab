// Farthest-point samples of a mesh along its edges, with their geodesic Voronoi cells: the
// small vertex sets the dense map iterates on (core/match/dense_map.h) before it is evaluated at
// every vertex.
#ifndef FUZZYGEO_CORE_MATCH_DENSE_SAMPLING_H_
#define FUZZYGEO_CORE_MATCH_DENSE_SAMPLING_H_

#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

struct VertexSamples {
  std::vector<VertexId> vertices;  // s samples, the seeds first, then in farthest-point order
  std::vector<int32_t> cell;       // #V: index into `vertices` of the sample nearest along edges
  Eigen::VectorXd cell_area;       // s: the summed vertex areas of each cell (mesh unit^2)
  // #V: distance along edges to the vertex's sample (mesh unit), and the neighbour it was
  // reached from on its shortest path (-1 for samples and unreached vertices): every vertex's
  // parent is nearer its sample, so visiting by increasing distance meets parents first.
  std::vector<double> distance;
  std::vector<int32_t> parent;
  // Largest edge-graph distance from a vertex to its sample (mesh unit): the sampling radius.
  double radius = 0;
};

// Farthest-point sampling on the edge graph (Euclidean edge lengths): starts from `seeds` (may
// be empty: then from the vertex farthest from the first vertex with area), adds the vertex
// farthest from every chosen sample until `count` samples are chosen (or every vertex with a
// finite distance is one).
// Each addition is an incremental Dijkstra that visits only the vertices it gets closer to,
// O(#V log #V) per sample in the worst case and ~#V / s on average.
// Repeated seeds count once. InvalidArgument for count < 1 or an out-of-range seed. Vertices on
// a component without a sample get cell -1 (seeds should cover every component that matters).
// `stop` is checked every 64 samples.
absl::StatusOr<VertexSamples> FarthestPointSamples(const MeshData& data, int count,
                                                   absl::Span<const VertexId> seeds = {},
                                                   const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_SAMPLING_H_
