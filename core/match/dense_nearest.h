// Nearest neighbours between per-vertex embeddings (rows of a matrix): exact by blocked matrix
// products for small sets, and a greedy descent along a mesh's edges for the full resolution,
// where the embedding varies continuously over the surface.
#ifndef FUZZYGEO_CORE_MATCH_DENSE_NEAREST_H_
#define FUZZYGEO_CORE_MATCH_DENSE_NEAREST_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/mesh/mesh_topology.h"

namespace fuzzygeo {

// One point per row, contiguous rows.
using Embedding = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

// For every row of `queries` (n_q x d), the index of the nearest row of `data` (n_x x d) in
// Euclidean distance, and (if `squared_distance` is given) its squared distance. Ties go to the
// lower index. Cost: n_q n_x d multiply-adds in blocks of 64 queries (memory 64 n_x doubles).
std::vector<int32_t> NearestRows(const Embedding& queries, const Embedding& data,
                                 std::vector<double>* squared_distance = nullptr);

// Greedy descent on the edge graph of `topology` (the mesh whose vertices are the rows of
// `data`): from `start`, move to the neighbour whose row is nearest to `query` (d values) while
// that is nearer than the current vertex. Returns the local minimum reached and its squared
// distance; `steps` (optional) counts the moves. Exact when the squared distance to `query`
// has a single local minimum on the graph, which holds near the true image of a continuous map.
int32_t DescendToNearest(const double* query, const Embedding& data, const MeshTopology& topology,
                         int32_t start, double* squared_distance, int* steps = nullptr);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_DENSE_NEAREST_H_
