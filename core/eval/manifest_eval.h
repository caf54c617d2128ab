// Running the paper's experiments over a benchmark manifest (core/eval/manifest.h) and
// reporting them: Figure 5's statistics for permutation manifests (Section 5.1), the best
// beam leaf for beam manifests (Section 5.2), and the automatic mode (issue 13): every pair
// matched without landmarks by the MatchShapes pipeline (sparse correspondence + dense map,
// its defaults) and scored by the benchmark protocol of Blended Intrinsic Maps
// (core/eval/dense_benchmark.h). What computes a ranking or a match is an EvalBackend: the CLI's `fuzzygeo eval` asks the server over RPC
// (client/eval.cc); benches and tests compute in-process (in_process_backend.h). Both share
// everything here, so their figures are produced by the same code.
#ifndef FUZZYGEO_CORE_EVAL_MANIFEST_EVAL_H_
#define FUZZYGEO_CORE_EVAL_MANIFEST_EVAL_H_

#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/eval/dense_benchmark.h"
#include "core/eval/figure5.h"
#include "core/eval/manifest.h"
#include "core/mesh/mesh.h"
#include "core/search/scored_map.h"

namespace fuzzygeo {

// A mesh of the manifest as the backend knows it, with its ground truth as vertex ids.
struct EvalMesh {
  int id = 0;                          // the benchmark's mesh id
  std::string handle;                  // the backend's name for it (e.g. the service's mesh id)
  std::vector<VertexId> landmarks;     // every ground-truth landmark (all rows of the .vts)
  std::vector<VertexId> points;        // the manifest's points
  std::vector<VertexId> target_points;  // beam manifests: the manifest's target points
};

// Beam search settings of Section 5.2; 0 = the backend's (core's) defaults.
struct EvalBeamSettings {
  int prune_from_level = 0;
  int64_t beam_width = 0;
};

// What an evaluation needs computed. `scorer` names one of EvalOptions::scorers; the backend
// maps it to its own scoring configuration. Thread-safe: called from EvalOptions::jobs threads.
class EvalBackend {
 public:
  virtual ~EvalBackend() = default;
  // Makes the mesh file known to the backend (e.g. uploads it) and returns its handle.
  virtual absl::StatusOr<std::string> AddMesh(const std::string& path) = 0;
  // Section 5.1: where each of `correct` (maps of a's points onto b's) stands among all
  // permutations, by `scorer`.
  virtual absl::StatusOr<std::vector<CorrectMapRank>> RankCorrectMaps(
      absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> a_points,
      const EvalMesh& b, absl::Span<const VertexId> b_points,
      const std::vector<std::vector<int>>& correct) = 0;
  // Section 5.2: the best leaf of the beam search of a_points into b_points (none if the
  // search returned nothing).
  virtual absl::StatusOr<std::optional<ScoredMap>> BestBeamMap(
      absl::string_view scorer, const EvalMesh& a, absl::Span<const VertexId> a_points,
      const EvalMesh& b, absl::Span<const VertexId> b_points, const EvalBeamSettings& beam) = 0;
  // Automatic mode: the MatchShapes pipeline with its defaults, a onto b: the sparse matches
  // and the dense map (one target vertex per vertex of a), full-resolution ids. An error whose
  // code IsPairFailure accepts (e.g. FailedPrecondition: too few features) fails this pair
  // only; any other stops the evaluation.
  virtual absl::StatusOr<PairCorrespondence> MatchShapes(const EvalMesh& a, const EvalMesh& b) = 0;
  // Automatic mode: the benchmark's ground-truth metric, #V x #landmarks: column r = the
  // geodesic distance from every vertex to mesh.landmarks[r], in mesh units. Heat method with
  // core's default options (DistanceOptions{}), as bench/dense_eval's ground truth.
  virtual absl::StatusOr<Eigen::MatrixXd> LandmarkDistanceFields(const EvalMesh& mesh) = 0;
  virtual absl::StatusOr<double> SurfaceArea(const EvalMesh& mesh) = 0;
};

struct EvalOptions {
  std::vector<std::string> scorers = {"icd", "gdd"};
  int jobs = 4;       // work items in flight
  int max_pairs = 0;  // only the first N pairs of each manifest; 0 = all
  EvalBeamSettings beam;
  // Automatic mode: MatchShapes on every pair, scored by core/eval/dense_benchmark.h
  // (`scorers` and `beam` do not apply: the pipeline uses its own defaults).
  bool automatic = false;
  // Progress: label, done, total (called from worker threads, serialised).
  std::function<void(const std::string&, int, int)> progress;
};

struct PermutationManifestResult {
  std::string scorer;
  std::vector<PairStatistics> pairs;
  Figure5Summary summary;
  double seconds = 0;
};

struct BeamPairResult {
  int a = 0, b = 0;
  bool best_is_correct = false;
  int points_correct = 0;  // best leaf vs the closest correct map
  std::vector<int32_t> best_map;
  double best_score = 0;
};

struct BeamManifestResult {
  std::string scorer;
  std::vector<BeamPairResult> pairs;
  double fraction_correct = 0;
  double mean_points_correct = 0;
  double seconds = 0;
};

// One pair of the automatic mode.
struct AutoPairResult {
  int a = 0, b = 0;
  std::string failure;  // non-empty: the pair failed (its score is FailedPairScore's)
  PairScore score;
  int sparse_matches = 0;
  std::vector<VertexId> sparse_source, sparse_target;  // the matches (for the report's views)
  double seconds = 0;  // the backend's MatchShapes call, wall clock
};

struct AutoManifestResult {
  DenseManifestSummary summary;  // the figures (DenseManifestJson)
  std::vector<AutoPairResult> pairs;
  double seconds = 0;  // wall clock of all pairs (jobs in parallel)
};

struct ManifestResult {
  Manifest manifest;
  std::vector<PermutationManifestResult> permutation;
  std::vector<BeamManifestResult> beam;
  std::optional<AutoManifestResult> automatic;
};

// Whether a backend's MatchShapes error fails the pair (counted with error 1 and listed)
// rather than the evaluation: FailedPrecondition (too few features), InvalidArgument,
// OutOfRange, ResourceExhausted (over a server limit), DeadlineExceeded and Internal. Transport
// and set-up errors (Unavailable, NotFound, Unimplemented, ...) stop the evaluation.
bool IsPairFailure(const absl::Status& status);

// SHREC'07 ids run in blocks of 20 per category: ids 20 (k - 1) + 1 .. 20 k are category k.
int Shrec07CategoryNumber(int mesh_id);

// Every pair of the manifest (the first max_pairs), each scorer, through the backend.
absl::StatusOr<ManifestResult> EvaluateManifest(const Manifest& manifest,
                                                const std::string& shrec07_dir,
                                                EvalBackend& backend, const EvalOptions& options);

// Reports. `settings` is one line describing the configuration.
std::string ManifestResultsJson(const std::vector<ManifestResult>& results,
                                const std::string& settings, double seconds);
std::string ManifestResultsTable(const std::vector<ManifestResult>& results,
                                 const std::string& settings, double seconds);
// Per-pair JSON, summary.md (with what the paper says), Figure-5-style SVG histograms and, for
// the automatic mode, its error curves (0 to 0.25) as SVG.
absl::Status WriteManifestReport(const std::string& dir, const std::vector<ManifestResult>& results,
                                 double seconds, const std::string& settings);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_MANIFEST_EVAL_H_
