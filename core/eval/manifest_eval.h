// Running the paper's experiments over a benchmark manifest (core/eval/manifest.h) and
// reporting them: Figure 5's statistics for permutation manifests (Section 5.1), the best
// beam leaf for beam manifests (Section 5.2), and the automatic mode (HKS feature points
// instead of landmarks, scored by the correspondence benchmark's error). What computes a
// ranking is an EvalBackend: the CLI's `fuzzygeo eval` asks the server over RPC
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
  // Automatic mode: the `count` most persistent HKS maxima (fewer if the mesh has fewer).
  virtual absl::StatusOr<std::vector<VertexId>> FeaturePoints(const EvalMesh& mesh,
                                                              int count) = 0;
  // Automatic mode: geodesic distances (the scorer's metric) from each source to each
  // landmark, #sources x #landmarks, in mesh units.
  virtual absl::StatusOr<Eigen::MatrixXd> DistancesToLandmarks(
      absl::string_view scorer, const EvalMesh& mesh, absl::Span<const VertexId> sources) = 0;
  virtual absl::StatusOr<double> SurfaceArea(const EvalMesh& mesh) = 0;
};

struct EvalOptions {
  std::vector<std::string> scorers = {"icd", "gdd"};
  int jobs = 4;       // work items in flight
  int max_pairs = 0;  // only the first N pairs of each manifest; 0 = all
  EvalBeamSettings beam;
  // Automatic mode: m feature points on A into m' on B by beam search.
  bool automatic = false;
  int auto_m = 0;         // 0: the manifest's m
  int auto_m_target = 0;  // 0: the manifest's m' (beam manifests) or m + 2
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

struct AutoManifestResult {
  std::string scorer;
  int m = 0, m_target = 0;
  int pairs = 0;
  std::vector<double> plain, symmetric;  // every match's error, in units of sqrt(area of B)
  double seconds = 0;
};

struct ManifestResult {
  Manifest manifest;
  std::vector<PermutationManifestResult> permutation;
  std::vector<BeamManifestResult> beam;
  std::vector<AutoManifestResult> automatic;
};

// The automatic mode's error thresholds (units of sqrt(area of B)).
inline const std::vector<double> kAutoErrorThresholds = {0.05, 0.10, 0.25};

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
// Per-pair JSON, summary.md (with what the paper says) and Figure-5-style SVG histograms.
absl::Status WriteManifestReport(const std::string& dir, const std::vector<ManifestResult>& results,
                                 double seconds, const std::string& settings);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_MANIFEST_EVAL_H_
