// In-process evaluation of the dense map (issue 13b) on the SHREC'07 manifests: the derived
// data of every mesh (Laplace-Beltrami basis, distance fields from every landmark), cached on
// disk outside the repository because it derives from the licensed meshes, and one pair run
// through core/match/dense_map.h and scored by core/eval/dense_benchmark.h.
#ifndef FUZZYGEO_BENCH_DENSE_EVAL_H_
#define FUZZYGEO_BENCH_DENSE_EVAL_H_

#include <map>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/eval/dense_benchmark.h"
#include "core/eval/manifest.h"
#include "core/geodesic/distance_solver.h"
#include "core/match/dense_map.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo::bench {

struct DenseEvalMesh {
  int id = 0;
  std::shared_ptr<const MeshData> data;
  Eigen::VectorXd eigenvalues;  // k, unit area
  Eigen::MatrixXd basis;        // #V x k
  BenchmarkMesh truth;          // landmarks and their distance fields (the chosen solver)
  // Heat-method distance fields from every landmark (#V x L): the matched points' fields
  // when the sparse correspondence is the ground truth (what the server would compute).
  Eigen::MatrixXd landmark_heat;
  std::shared_ptr<const DistanceSolver> heat;  // built on first use
  double spectrum_seconds = 0, landmark_seconds = 0;  // 0 when read from the cache
};

struct DenseEvalConfig {
  std::string shrec07_dir;
  std::string cache_dir;             // "" = no disk cache
  int eigenpairs = 100;
  DistanceMethod truth_method = DistanceMethod::kHeat;  // the benchmark's geodesic distances
};

// Loads mesh `id`, its landmarks and derived data (from the cache when present).
absl::StatusOr<std::unique_ptr<DenseEvalMesh>> LoadDenseEvalMesh(const DenseEvalConfig& config,
                                                                  const Manifest& manifest,
                                                                  int id);

// Distance fields (#V x points) from `points` with the mesh's heat solver.
absl::StatusOr<Eigen::MatrixXd> PointDistances(DenseEvalMesh& mesh,
                                               const std::vector<VertexId>& points);

// The ground-truth sparse correspondence of a pair: the manifest's points on A and, on B, the
// rows the identity map sends them to.
void GroundTruthSparse(const Manifest& manifest, const DenseEvalMesh& a, const DenseEvalMesh& b,
                       std::vector<VertexId>* source, std::vector<VertexId>* target);

}  // namespace fuzzygeo::bench

#endif  // FUZZYGEO_BENCH_DENSE_EVAL_H_
