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
#include "core/match/dense_proxy.h"
#include "core/mesh/mesh_data.h"
#include "core/pipeline/derived_data.h"

namespace fuzzygeo::bench {

struct DenseEvalMesh {
  int id = 0;
  std::shared_ptr<const MeshData> full;  // the mesh as read
  BenchmarkMesh truth;  // landmarks and their distance fields on `full` (the chosen solver)
  // Where the dense map runs: `full` itself, or a decimated proxy of it (--proxy).
  MeshProxy proxy;                       // identity when there is no proxy
  std::shared_ptr<const MeshData> data;  // the mesh the dense map runs on
  Eigen::VectorXd eigenvalues;           // k, unit area, of `data`
  Eigen::MatrixXd basis;                 // #V(data) x k
  std::vector<VertexId> landmarks;       // every landmark moved onto `data` (from_full)
  // Heat-method distance fields on `data` from `landmarks` (#V(data) x L): the matched points'
  // fields when the sparse correspondence is the ground truth (what the server computes).
  Eigen::MatrixXd landmark_heat;
  std::shared_ptr<const DistanceSolver> heat;  // on `data`, built on first use
  double proxy_seconds = 0, spectrum_seconds = 0, landmark_seconds = 0;  // 0 from the cache
};

struct DenseEvalConfig {
  std::string shrec07_dir;
  std::string cache_dir;             // "" = no disk cache
  int eigenpairs = 100;
  int proxy_vertices = 0;            // > 0: run on a decimated proxy of this many vertices
  DistanceMethod truth_method = DistanceMethod::kHeat;  // the benchmark's geodesic distances
};

// Loads mesh `id`, its landmarks and derived data (from the cache when present).
absl::StatusOr<std::unique_ptr<DenseEvalMesh>> LoadDenseEvalMesh(const DenseEvalConfig& config,
                                                                  const Manifest& manifest,
                                                                  int id);

// Distance fields (#V(data) x points) from `points` (vertices of `data`), heat method.
absl::StatusOr<Eigen::MatrixXd> PointDistances(DenseEvalMesh& mesh,
                                               const std::vector<VertexId>& points);

// The ground-truth sparse correspondence of a pair, on the meshes the dense map runs on: the
// manifest's points on A and, on B, the rows the identity map sends them to.
void GroundTruthSparse(const Manifest& manifest, const DenseEvalMesh& a, const DenseEvalMesh& b,
                       std::vector<VertexId>* source, std::vector<VertexId>* target);

// A stand-in for the automatic sparse correspondence (13a's stage) until it landed: the former
// `eval --auto` pipeline on the meshes the dense map runs on — the m most persistent HKS
// maxima on A (m = the manifest's point count) into m' on B (the beam manifest's target count,
// else m + 2) by beam search (prune from level 5, the paper's width) under ICD with the `tuned`
// preset (heat, sigma 5%, p = 4, cosine) + 0.1 HKS. Cached per pair in cache_dir (a text file of
// "source target" lines). FailedPrecondition when a mesh has fewer than 2 maxima.
absl::Status StandinSparse(const DenseEvalConfig& config, DerivedData& derived,
                           const Manifest& manifest, const DenseEvalMesh& a,
                           const DenseEvalMesh& b, std::vector<VertexId>* source,
                           std::vector<VertexId>* target);

}  // namespace fuzzygeo::bench

#endif  // FUZZYGEO_BENCH_DENSE_EVAL_H_
