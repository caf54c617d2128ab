// Automatic sparse correspondence between two shapes (issue 13a): the paper's pipeline without
// landmarks (Sun, Chen, Funkhouser 2010, Section 5.2), with its choices made automatically.
//
//   per mesh (sparse_features.h): spectrum -> HKS maxima by persistence -> candidates, their
//     HKS descriptors and distance fields;
//   per pair (here):
//     1. m, the source's feature count, from its persistence diagram within caller bounds;
//        m' > m on the target (its own count plus slack), so that a source feature without a
//        counterpart among the target's first m points can still find it;
//     2. the scorer, ICD + lambda HKS (unary_term_scorer.h) on the intersection configurations
//        of the two point sets (Definition 4.2);
//     3. the search for the best injective maps of the m points into the m' (beam search,
//        Section 5.2, or the exact ranking of permutation_ranking.h);
//     4. the output: the best map with a per-match confidence and its score, and the
//        alternatives: the other maps the scorer cannot tell apart from it within a stated
//        margin (the symmetric solutions: the other side of a bilaterally symmetric shape, the
//        rotations of an octopus), each with its score and confidences;
//     5. steps 1-4 again from the target to the source, that result inverted and taken when it
//        scores clearly better (SparseMatchOptions::reverse_ratio); MatchShapes judges the two
//        directions by their dense maps instead (MatchDenseBothWays, dense_match.h).
//
// Alternatives. A map found by the search is an alternative when its score is within
// alternative_margin of the best (relative) and it differs from the best and from every
// earlier alternative in at least half of the source points: a symmetric solution moves most
// points (a human's flip moves 4 of its 5 extremities), while maps that differ in one or two
// assignments are variations of one solution, which is what the confidences measure.
//
// Confidence of a match i -> t in a map h: how much the score rises when that match alone is
// changed, delta_i = min over t' != t of score(h with i -> t') - score(h) (t' an unused target,
// or the target of another source point j, which then takes t: a swap), as
// confidence = 1 - exp(-delta_i / (confidence_scale * score(h))), in [0, 1). A match whose
// removal the scorer barely notices (a neighbouring target fits as well) gets a confidence near
// 0; SHREC'07 calibration in the README (issue 13).
#ifndef FUZZYGEO_CORE_MATCH_SPARSE_CORRESPONDENCE_H_
#define FUZZYGEO_CORE_MATCH_SPARSE_CORRESPONDENCE_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "core/geodesic/distance_solver.h"
#include "core/ic/intersection_configuration.h"
#include "core/match/sparse_features.h"
#include "core/mesh/mesh_data.h"
#include "core/pipeline/derived_data.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

enum class SparseSearchMethod {
  kBeam,   // beam search (Section 5.2), incremental scores, pruned from prune_from_level
  kExact,  // branch and bound over all injective maps (permutation_ranking.h): the true top-K
};

absl::StatusOr<SparseSearchMethod> ParseSparseSearchMethod(absl::string_view name);
absl::string_view SparseSearchMethodName(SparseSearchMethod method);

// How the number of feature points is read off a persistence diagram.
enum class FeatureCountRule {
  // Every candidate whose relative persistence is at least min_relative_persistence.
  kThreshold,
  // The count k at the widest gap of the diagram: the largest ratio p_k / p_(k+1) over
  // min_count <= k <= max_count, k < n (p relative persistence, decreasing; n candidates).
  kLargestGap,
};

absl::StatusOr<FeatureCountRule> ParseFeatureCountRule(absl::string_view name);
absl::string_view FeatureCountRuleName(FeatureCountRule rule);

struct FeatureCountOptions {
  FeatureCountRule rule = FeatureCountRule::kThreshold;
  int min_count = 3;   // fewer features on a mesh is FailedPrecondition (an ICD needs 3 points)
  int max_count = 12;  // the search's cost grows like m'^5 for the beam
  // kThreshold only, in (0, 1]: chosen for the dense figure by leave-one-category-out
  // cross-validation, first over {0.05, 0.03, 0.02, 0.01} (0.01 at the HKS time factor 1),
  // then jointly with the HKS time (SparseFeatureOptions::hks_time_factor; README, "The
  // feature scale").
  double min_relative_persistence = 0.02;
  // A candidate whose relative persistence is below this floor is a ripple of the
  // discretisation (an ellipsoid's equator at the default HKS time: 0.0003), not a feature
  // point: a mesh with fewer than min_count candidates above it is FailedPrecondition rather
  // than matched through noise. Such candidates still serve as the target's slack (m' > m;
  // dropping them costs 0.006-0.009 on human, armadillo and fourleg). In [0, 1).
  double min_feature_persistence = 1e-3;
};

// The count the rule reads off `relative_persistence` (decreasing, as SparseFeatures holds it),
// clamped to [min_count, max_count] and to the number of candidates. May be below min_count
// only when there are fewer candidates than that (the caller reports it).
int ChooseFeatureCount(absl::Span<const double> relative_persistence,
                       const FeatureCountOptions& options);

struct SparseMatchOptions {
  // hks_weight and residual_weight are cross-validated on the dense figure at the finer feature
  // scale (their own comments; README, "The feature scale"), which also re-checked
  // distance_weight and max_outliers. Before that, the defaults of hks_weight, distance_weight,
  // max_outliers, residual_weight and SparseFeatureOptions::min_separation were chosen on the
  // sparse figure at the coarser scale: of the 48 configurations of the
  // grid min_separation {0, 0.2} x hks_weight {0.1, 0.3} x distance_weight {0, 0.1, 0.3} x
  // max_outliers {0, 1} x residual_weight {1, 3}, the one with the best mean fraction of sparse
  // matches within 0.10 (with the symmetry group) over the six SHREC'07 development manifests
  // (82.2%), also the choice of 4 of the 6 leave-one-category-out folds, the other two choosing
  // it with distance_weight 0.1 (82.0% out of sample; bench/sparse_tuner --grid piped into
  // bench/sparse_loco.py, README). Before, with min_separation 0 (which the generated stars
  // needed while the heat method returned d = 0 on their obtuse triangles): 78.7%.

  // --- 1. feature counts
  FeatureCountOptions count;
  // m = the source's own count + extra_source_features (capped by its candidates): points the
  // diagram calls weak but that may exist on both (a hand's forearm end); with max_outliers > 0
  // the ones without a counterpart are left out again.
  int extra_source_features = 0;
  // m' = clamp(target's own count + extra_target_features, m + min_extra, n_target): slack for
  // the target's detector to rank a counterpart lower than the source's did.
  int extra_target_features = 3;
  int min_extra_target_features = 1;

  // --- 2. scoring: ICD (Definition 4.3) on ICs with these options, plus lambda HKS
  IcOptions ic = {.p = 4.0,
                  .weighting = IcWeighting::kAreaNormalized,
                  .sigma = Sigma::FractionOfDiameter(0.05),
                  .normalization = IcNormalization::kCosine};
  // lambda of ICD + lambda HKS, per ICD term (UnaryWeightPerIcdTerm); 0 = ICD alone. 0.1 since
  // the directions are judged by the dense maps with two outliers: leave one category out on
  // the dense figure over {0.05, 0.1, 0.15, 0.2}, the in-sample choice and five folds' (the
  // octopus's chose 0.2; README, "The HKS term again"). It was 0.15 after the feature scale
  // changed (SparseFeatureOptions::hks_time_factor; over {0.1, 0.15, 0.2, 0.3, 0.5} x mu {0.1,
  // 0.3, 0.5}, README "The feature scale"), 0.3 before (the sparse figure's grid below).
  double hks_weight = 0.1;
  // mu of a second unary term, mu times the RMS difference of the two points' distance-
  // distribution descriptors (SparseFeatures::distance_quantiles), per ICD term; 0 = off.
  double distance_weight = 0.3;

  // --- 3. search
  SparseSearchMethod search = SparseSearchMethod::kBeam;
  int prune_from_level = 5;  // beam: first pruned level (clamped to m)
  int64_t beam_width = 0;    // beam: nodes per pruned level; 0 = the paper's 1/m' rule
  // beam, with beam_width 0: the paper's rule but at least this many nodes. The rule keeps
  // 1,680 nodes for 6 points into 9 and missed better-scoring maps on fourleg and octopus
  // pairs. 5000: leave one category out over {0, 2000, 5000, 10000, 30000} on the dense
  // figure, the in-sample choice and five folds' (the octopus's chose 2000; README, "The
  // beam's width").
  int64_t min_beam_width = 5000;
  int top_k = 256;           // maps kept from the search (alternatives are drawn from them)

  // --- 4. verification (sparse_verification.h): the distinct solutions among the search's maps
  // (see Alternatives above), each represented by its best-scoring variation, the first
  // verify_candidates of them within verify_margin of the best (relative), are ranked by
  //   score / m^4 + residual_weight * R(h),
  // the mean ICD + lambda HKS term plus the distance-profile residual (units of sqrt(area)).
  // verify_candidates = 0 (or features without samples) keeps the search's order.
  int verify_candidates = 32;
  double verify_margin = 0.5;
  // 0.3 since the feature scale changed: leave one category out on the dense figure over
  // {0, 0.1, 0.2, 0.3, 0.5, 1, 3}, every fold's choice (README, "The feature scale"); it was 1
  // (the sparse figure's grid above, at the earlier scale).
  double residual_weight = 0.3;
  // ... + orientation_weight * (1 - |O(h)|), O the map's orientation agreement
  // (sparse_orientation.h: +1 keeps the surface's orientation, -1 mirrors all of it): a map
  // that mirrors part of the shape ranks below one that keeps or mirrors all of it. Off (0) by
  // default: leave-one-category-out over {0, 0.03, 0.1, 0.3} chooses 0 (octopus 0.896 -> 0.912
  // at 0.1, fourleg 0.684 -> 0.657, human 0.838 -> 0.824; README). Its one-sided form,
  // (1 - O) / 2, is wrong on SHREC'07: 7 of its 20 hands mirror 12 others.
  double orientation_weight = 0.0;

  // --- 5. outliers: up to max_outliers source points are left out, one at a time, when the
  // best map without one of them has a mean term (score / k^4) lower by more than the fraction
  // outlier_gain. Each round tries the outlier_candidates points whose match is least certain
  // (smallest change cost, see Confidence), one search each. 2 (was 1): leave one category out
  // on the dense figure over max_outliers {1, 2, 3} x outlier_gain {0.2, 0.3, 0.4}, with the
  // two directions judged by their dense maps; 2, 3 and gain 0.3, 0.4 tie within 0.001, and 2
  // with 0.3 is the first of them and no category's figure is lower than at 1 (README, "Two
  // outliers").
  int max_outliers = 2;
  double outlier_gain = 0.3;
  // 5 (was 3): leave one category out over {3, 4, 5, 8} at two outliers, the in-sample choice
  // and four folds' (the armadillo's chose 3, the fourleg's 8; README, "Two outliers").
  int outlier_candidates = 5;

  // --- 6. direction: the search also runs from the target to the source (m on the target, m'
  // on the source), and that map, inverted, is taken when its ranking score is below
  // reverse_ratio times the forward one's (0 = forward only). The counts make the search
  // one-sided: a target with few candidates leaves it no slack (m' = m), so every spurious
  // target feature must be matched. 0.85: leave one category out over {0, 1, 0.9, 0.85, 0.8}
  // on the dense figure, the in-sample choice and five folds' (the fourleg's chose 1; README,
  // "Both directions").
  double reverse_ratio = 0.85;
  // With the dense map (MatchShapes: MatchDenseBothWays, dense_match.h) the two directions are
  // judged by their dense maps instead: the reverse map is taken when its dense map's geodesic
  // distortion (dense_distortion.h, over distortion_samples farthest-point samples) is below
  // reverse_distortion_ratio times the forward one's; 0 = by the scores as above. The ranking
  // scores of the two directions are sums over different point sets (m on one mesh, all of
  // the other's matched), the distortion is measured on the whole surface, the same way for
  // both. 1: leave one category out over {0 (the score rule), 0.8, 0.9, 1, 1.1} on the dense
  // figure, the in-sample choice and four folds' (the hand's and the fourleg's chose 0.9;
  // README, "Judged by the dense maps").
  double reverse_distortion_ratio = 1.0;
  int distortion_samples = 64;

  // --- 7. output
  // An alternative's ranking score is at most best (1 + alternative_margin) + alternative_slack
  // (the slack in units of the ranking score: mean ICD term + residual). The slack keeps the
  // margin meaningful when the best score is ~0 (a shape against itself or a rigid copy).
  double alternative_margin = 0.1;
  double alternative_slack = 0.02;
  int max_alternatives = 16;        // at most this many alternatives (0: none)
  double confidence_scale = 0.05;   // see the file comment, relative to the map's score

  StopCondition stop;  // checked in every stage

  // A short stable key of every option that changes the result (not `stop`).
  std::string CacheKey() const;
};

struct SparseMatch {
  VertexId source = -1;
  VertexId target = -1;
  double confidence = 0;  // in [0, 1), see the file comment
};

struct SparseMap {
  std::vector<SparseMatch> matches;  // m, in the order of the source's features
  std::vector<int> map;              // map[i] = index of the target feature of source feature i
  // What maps are ranked by: score_icd / m^4 + residual_weight * residual (score_icd alone when
  // verification is off).
  double score = 0;
  double score_icd = 0;  // ICD + lambda HKS (CorrespondenceScorer::Score)
  double residual = 0;   // R(h), sparse_verification.h (0 when verification is off)
  // O(h), sparse_orientation.h, in [-1, 1] (0 when verification or orientation_weight is off)
  double orientation = 0;
};

struct SparseTimings {  // seconds, wall clock
  double spectrum = 0;  // Laplace-Beltrami spectra (both meshes; 0 when given)
  double solver = 0;    // distance solver set-up (factorisations; 0 when given)
  double features = 0;  // HKS maxima, descriptors and distance fields of the candidates
  double ic = 0;        // the two intersection configurations and the scorer
  double search = 0;
  double verify = 0;  // distance-profile residuals
  double output = 0;  // alternatives and confidences
  double total = 0;
};

struct SparseCorrespondence {
  SparseMap best;
  std::vector<SparseMap> alternatives;  // best first; see the file comment
  int source_count = 0;                 // m (after leaving out outliers)
  int target_count = 0;                 // m'
  std::vector<int> source_candidates;   // m: index into the source's SparseFeatures of each point
  std::vector<VertexId> source_points;  // the m source features
  std::vector<VertexId> target_points;  // the m' target features (its first m' candidates)
  // The map was found from the target to the source (reverse_ratio) and inverted: every map's
  // matches still go from source to target, in the order of the target's features; m' is
  // then the target's first candidates up to the last one matched. The best map's `map` and
  // source_candidates are as above; an alternative's matches may start from other source
  // features than the best's, so only its matches (not its `map`) describe it.
  bool reversed = false;
  int64_t search_nodes = 0;
  SparseTimings timings;
};

// Both directions' results before one is chosen: `reverse` (absent when reverse_ratio is 0)
// is the search from the target to the source, inverted (SparseCorrespondence::reversed).
struct SparseDirections {
  SparseCorrespondence forward;
  std::optional<SparseCorrespondence> reverse;
};

// Steps 1-4 in both directions (the forward search only when options.reverse_ratio is 0); errors
// as MatchSparseFeatures'. For a caller that judges the directions itself (MatchShapes judges
// them by their dense maps, dense_direction.h).
absl::StatusOr<SparseDirections> MatchSparseBothWays(const MeshData& source,
                                                    const SparseFeatures& source_features,
                                                    const MeshData& target,
                                                    const SparseFeatures& target_features,
                                                    const SparseMatchOptions& options = {});

// Whether the score rule (SparseMatchOptions::reverse_ratio) takes the reverse result: its
// ranking score below reverse_ratio times the forward one's.
bool ReverseScoresBetter(const SparseDirections& directions, double reverse_ratio);

// The reverse result when `reversed` (and present), else the forward one, with the other's
// search nodes and search-stage timings added (both searches ran).
SparseCorrespondence TakeDirection(SparseDirections directions, bool reversed);

// The pair half, from each mesh's features (computed with the same distance method and
// descriptor options on both). FailedPrecondition when a mesh has fewer than
// count.min_count features (saying which mesh and how many were found); InvalidArgument for
// bad options, naming the field and value; DeadlineExceeded / Cancelled when options.stop fires.
absl::StatusOr<SparseCorrespondence> MatchSparseFeatures(const MeshData& source,
                                                         const SparseFeatures& source_features,
                                                         const MeshData& target,
                                                         const SparseFeatures& target_features,
                                                         const SparseMatchOptions& options = {});

// What one mesh needs, computed by PrepareSparseShape or taken from a cache.
struct SparseShape {
  std::shared_ptr<const MeshData> mesh;
  std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum;
  std::shared_ptr<const DistanceSolver> solver;
  std::shared_ptr<const SparseFeatures> features;
};

struct SparseShapeOptions {
  // The spectrum behind the HKS feature field and the descriptors.
  SpectrumOptions spectrum = {.num_eigenpairs = 30};
  DistanceOptions distance;  // the distances of the fuzzy geodesics (heat by default)
  SparseFeatureOptions features;
  std::string CacheKey() const;
};

// Fills what `shape` lacks (spectrum, solver, features) for shape.mesh; adds the time spent to
// `timings` (spectrum, solver, features) when given. The spectrum and the solver are the
// pipeline's stages (core/pipeline/derived_data.h), taken from `data` when given (the
// server's cache, a bench's InMemoryDerivedData), so they are shared with every other request
// on the mesh; without it they are computed for this call only.
absl::Status PrepareSparseShape(const SparseShapeOptions& options, const StopCondition& stop,
                                SparseShape* shape, SparseTimings* timings = nullptr,
                                DerivedData* data = nullptr);

// Both halves: prepares what each shape lacks (through `data` when given), then matches.
// timings covers every stage.
absl::StatusOr<SparseCorrespondence> MatchShapesSparse(SparseShape source, SparseShape target,
                                                       const SparseShapeOptions& shape_options,
                                                       const SparseMatchOptions& options,
                                                       DerivedData* data = nullptr);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_MATCH_SPARSE_CORRESPONDENCE_H_
