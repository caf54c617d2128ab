// In-process evaluation of the automatic sparse correspondence (issue 13a) on the SHREC'07
// benchmark manifests, for bench/sparse_tuner: per-mesh derived data with an on-disk cache,
// and the sparse figure of the correspondence benchmark with the manifest's symmetry group.
//
// The sparse figure (the definition of core/eval/dense_benchmark.h on branch `dense`, issue
// 13b). Each match (a on A, b on B) is scored through the manifest point nearest to a on A
// (geodesically): i = argmin_i d_A(a, landmark points[i]); under an element c of the
// manifest's group (`correct`: c[i] is the position on B, in `points`, or `target_points` for a
// beam manifest) the error is d_B(b, B's landmark at that position) / sqrt(area of B). Per pair
// the element with the smallest mean error is taken ("symmetric"); "plain" scores against B's
// landmark of the same row.
//
// The cache holds data derived from the licensed meshes: keep it outside the repository.
#ifndef FUZZYGEO_BENCH_SPARSE_EVAL_H_
#define FUZZYGEO_BENCH_SPARSE_EVAL_H_

#include <Eigen/Core>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/eval/manifest.h"
#include "core/geodesic/distance_solver.h"
#include "core/match/dense_map.h"
#include "core/match/dense_match.h"
#include "core/match/sparse_correspondence.h"
#include "core/match/sparse_proxy.h"
#include "core/match/sparse_features.h"
#include "core/mesh/mesh_data.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo::bench {

// What a mesh needs for matching and for scoring matches against the ground truth.
struct EvalMesh {
  int id = 0;
  std::shared_ptr<const MeshData> data;
  SparseFeatures features;
  std::vector<VertexId> landmarks;  // L: every .vts row
  // n x L: geodesic distance from candidate i to landmark row r (from the candidates' fields).
  Eigen::MatrixXd candidate_to_landmarks;
  double seconds = 0;  // time to compute (or load) the features
  bool from_cache = false;
};

struct PrepareOptions {
  std::string cache_dir;     // "" = no disk cache
  SparseShapeOptions shape;  // what core/match computes per mesh
  DenseMapOptions dense;     // --phase dense: the dense map's (MatchShapes' defaults unless set)
  SparseProxyOptions proxy;  // --phase dense: when the sparse stage runs on a proxy
  DenseMatchMeshOptions dense_mesh;  // --phase dense: the dense map's proxy and eigenpairs
};

// The manifest with its group as landmark rows: rows_b[g][i] is the row on B that position i of
// `points` goes to under element g of `correct`.
struct EvalManifest {
  Manifest manifest;
  std::vector<std::vector<int>> rows_b;
};

absl::StatusOr<EvalManifest> LoadEvalManifest(const std::string& shrec07_dir,
                                              const std::string& name);

// Loads mesh `id` and its features (from the cache when present, otherwise computing the
// spectrum, the distance solver and the features, and writing the cache).
absl::StatusOr<EvalMesh> PrepareEvalMesh(const std::string& shrec07_dir, const EvalManifest& m,
                                         int id, const PrepareOptions& options);

// Errors of one pair's matches (source candidate index i -> target candidate index j), plain
// and under the best group element; see the file comment.
//
// The matcher's decisions, apart from where the detector put the features: per match, under the
// chosen group element, `oracle` is the smallest error any of the target candidates
// 0..target_count-1 would have given that source feature; a decision is right when its error is
// within 0.05 of the oracle's (a feature far from every manifest point has a large error even
// when matched to its true counterpart).
struct PairErrors {
  std::vector<double> plain, symmetric;
  std::vector<double> oracle;  // per match, under the chosen element
  int group_element = 0;       // the element chosen for `symmetric`
};
PairErrors SparseErrors(const EvalMesh& a, const EvalMesh& b, const EvalManifest& m,
                        const std::vector<std::pair<int, int>>& matches, int target_count);

// Serialisation of SparseFeatures for the cache (not a stable format: the key holds a version).
std::string EncodeSparseFeatures(const SparseFeatures& f);
absl::StatusOr<SparseFeatures> DecodeSparseFeatures(const std::string& bytes);

}  // namespace fuzzygeo::bench

#endif  // FUZZYGEO_BENCH_SPARSE_EVAL_H_
