// The benchmark protocol of Blended Intrinsic Maps (Kim, Lipman, Funkhouser, SIGGRAPH 2011) for
// a dense map from mesh A to mesh B: a landmark r of A is mapped through the dense map and its
// error is the geodesic distance on B from its image to B's landmark r, divided by
// sqrt(area of B). Three figures per manifest (core/eval/manifest.h):
//
//   dense            the manifest's points (A's `points` rows; on B the rows a correct map
//                    sends them to). Symmetric: per pair, the element of the manifest's group
//                    (`correct`, e.g. D8 for the octopus) with the smallest mean error.
//   dense_landmarks  every landmark of the two meshes (every row of the .vts files), the
//                    benchmark's standard figure. Symmetric: per pair, the better on average of
//                    the identity and the category's flip (gt/<k>.sym.info, benchmark_error.h).
//   sparse           each sparse match (a, b): the manifest point nearest to a on A, scored at b
//                    on B; symmetric with the manifest's group as for `dense`.
//
// Every pair of the manifest counts: a failed pair contributes an error of 1 for each of its
// manifest points, landmarks and (as many as the manifest has points) sparse matches, and is
// listed. Plain and symmetric figures choose their group element independently per figure.
#ifndef FUZZYGEO_CORE_EVAL_DENSE_BENCHMARK_H_
#define FUZZYGEO_CORE_EVAL_DENSE_BENCHMARK_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/eval/manifest.h"
#include "core/mesh/mesh.h"

namespace fuzzygeo {

// The thresholds of the JSON (fractions of sqrt(area)).
inline const std::vector<double> kDenseThresholds = {0.05, 0.10, 0.25};

// Ground truth on one mesh of a category.
struct BenchmarkMesh {
  std::vector<VertexId> landmarks;     // L: every .vts row, in file order
  Eigen::MatrixXd landmark_distances;  // #V x L: column r = d(., landmarks[r]), mesh unit
  double surface_area = 0;             // mesh unit^2
};

// What a pipeline produced for one pair (A -> B).
struct PairCorrespondence {
  std::vector<VertexId> dense;  // #V_A images on B; empty when the pair failed
  std::vector<VertexId> sparse_source, sparse_target;  // the sparse matches (a_i, b_i)
  std::vector<double> sparse_confidence;  // one per sparse match in [0, 1], or empty
};

struct PairScore {
  // Per manifest point (m), per landmark (L), per sparse match; units of sqrt(area of B).
  std::vector<double> dense_plain, dense_symmetric;
  std::vector<double> landmarks_plain, landmarks_symmetric;
  std::vector<double> sparse_plain, sparse_symmetric;
  // Per sparse match: the distance on A from a_i to its nearest manifest point (sqrt(area of
  // A)), which sparse_* include: a match is judged through that point.
  std::vector<double> sparse_source_offset;
  std::vector<double> sparse_confidence;  // the correspondence's, copied (may be empty)
  int dense_group_element = 0;   // index into manifest.correct chosen for dense_symmetric
  int sparse_group_element = 0;  // ... for sparse_symmetric
  bool landmarks_flipped = false;
};

// InvalidArgument when the sizes disagree (dense map vs A's vertices, landmark counts of A and
// B, a flip of the wrong size, sparse lists of different lengths, ids out of range).
absl::StatusOr<PairScore> ScorePair(const Manifest& manifest, absl::Span<const int> flip,
                                    const BenchmarkMesh& a, const BenchmarkMesh& b,
                                    const PairCorrespondence& correspondence);

// The mean of a pair's errors (0 for none).
double MeanError(const std::vector<double>& errors);

// A failed pair: every term 1 (m dense, L landmarks, m sparse).
PairScore FailedPairScore(const Manifest& manifest, int num_landmarks);

struct FigureSummary {
  std::vector<double> plain, symmetric;  // every error pooled over the pairs
  void Add(const std::vector<double>& p, const std::vector<double>& s);
};

// How well the sparse matches' confidences predict their errors: the matches of every pair
// that did not fail, binned by confidence, each bin's count and fraction within 0.10 (the
// sparse figure, with the group). Only matches whose source lies within 0.05 of a manifest
// point count (the others' error is mostly that offset, whatever the match).
inline const std::vector<double> kConfidenceBins = {0, 0.5, 0.9, 0.99, 0.999, 1};
struct ConfidenceCalibration {
  std::vector<int> matches;         // per bin [kConfidenceBins[i], kConfidenceBins[i + 1])
  std::vector<int> within;          // of them, error <= 0.10 (the last bin includes 1)
  int left_out = 0;                 // matches farther than 0.05 from every manifest point
  void Add(const PairScore& score);
  double Fraction(int bin) const;   // within / matches (0 when empty)
  int Counted() const;              // matches in the bins plus left_out: 0 = no confidences
};

struct DenseManifestSummary {
  std::string name;
  std::string mode = "automatic";  // "automatic" (sparse found by the pipeline) or "landmarks"
  int pairs = 0;
  std::vector<std::string> failed_pairs;  // "a-b: reason"
  FigureSummary dense, dense_landmarks, sparse;
  ConfidenceCalibration confidence;
  double seconds_per_pair = 0;
  void Add(const PairScore& score);
};

// The per-manifest JSON: {"name", "mode", "pairs", "failed_pairs", "thresholds",
// "dense": {"within_plain", "within_symmetric"}, "dense_landmarks": {...}, "sparse": {...},
// "seconds_per_pair"}; failed_pairs is the list of "a-b: reason" strings. Exactly these keys:
// the confidence calibration is in the text output and the per-pair report.
std::string DenseManifestJson(const DenseManifestSummary& summary,
                              const std::vector<double>& thresholds = kDenseThresholds);

// Error curves (fraction of errors <= t for t in [0, 0.25]) as one SVG: a panel per figure
// (dense, dense_landmarks, sparse), a solid line per manifest with its group, dashed plain.
std::string DenseErrorCurvesSvg(const std::vector<DenseManifestSummary>& summaries,
                                const std::string& title);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_DENSE_BENCHMARK_H_
