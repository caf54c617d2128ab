// Persistent maxima of a vertex function: 0-dimensional persistent homology of the
// superlevel-set filtration {x : f(x) >= c}, c decreasing, on the mesh's vertex graph
// (Edelsbrunner, Letscher, Zomorodian, "Topological Persistence and Simplification", FOCS
// 2000), the feature detector of Sun, Chen, Funkhouser 2010 ("Point feature detection").
//
// Vertices enter in order of decreasing value (ties: smaller vertex id first, which makes the
// order total and the result deterministic). A vertex with no earlier neighbour is a local
// maximum and starts a component; a vertex joining components merges them, and by the elder
// rule every component but the one with the highest maximum dies there:
//   persistence(m) = f(m) - f(saddle),
// the saddle being the vertex whose entry merged m's component into an elder one. The highest
// maximum of every connected component never dies: persistence +infinity.
// O(#E + #V log #V): a sort and a union-find with path halving and union by rank.
#ifndef FUZZYGEO_CORE_FEATURES_PERSISTENCE_H_
#define FUZZYGEO_CORE_FEATURES_PERSISTENCE_H_

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/mesh/mesh.h"
#include "core/mesh/mesh_topology.h"

namespace fuzzygeo {

struct PersistentMaximum {
  VertexId vertex = -1;
  double value = 0;        // f(vertex)
  double persistence = 0;  // f(vertex) - f(saddle) >= 0, +infinity for a global maximum
  VertexId saddle = -1;    // where it died, -1 for a global maximum
};

// Every local maximum of `field` (#V) on the vertex graph of `topology`, sorted by decreasing
// persistence (ties: higher value, then smaller vertex id). Vertices whose value is -infinity
// never enter the filtration (a way to exclude them). InvalidArgument if the size does not
// match or a value is NaN or +infinity (naming the vertex).
absl::StatusOr<std::vector<PersistentMaximum>> PersistentMaxima(
    const Eigen::Ref<const Eigen::VectorXd>& field, const MeshTopology& topology);

// The same on any graph given in CSR form: the neighbours of v are
// neighbors[offsets[v] .. offsets[v + 1]), offsets has #V + 1 entries, symmetric adjacency.
absl::StatusOr<std::vector<PersistentMaximum>> PersistentMaxima(
    const Eigen::Ref<const Eigen::VectorXd>& field, absl::Span<const int32_t> offsets,
    absl::Span<const int32_t> neighbors);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_FEATURES_PERSISTENCE_H_
