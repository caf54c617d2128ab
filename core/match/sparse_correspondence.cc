#include "core/match/sparse_correspondence.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <numeric>
#include <optional>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/features/hks_descriptor.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/unary_term_scorer.h"
#include "core/match/sparse_orientation.h"
#include "core/match/sparse_verification.h"
#include "core/search/beam_search.h"
#include "core/search/permutation_ranking.h"

namespace fuzzygeo {
namespace {

using Clock = std::chrono::steady_clock;

double Since(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

absl::Status ValidateOptions(const SparseMatchOptions& o) {
  const FeatureCountOptions& c = o.count;
  if (c.min_count < 3) {
    return absl::InvalidArgumentError(absl::StrCat(
        "count.min_count = ", c.min_count, " must be at least 3 (fewer points have no ICD)"));
  }
  if (c.max_count < c.min_count || c.max_count > 64) {
    return absl::InvalidArgumentError(absl::StrCat("count.max_count = ", c.max_count,
                                                   " must be in count.min_count = ", c.min_count,
                                                   " .. 64"));
  }
  if (!(c.min_relative_persistence > 0 && c.min_relative_persistence <= 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "count.min_relative_persistence = ", c.min_relative_persistence, " must be in (0, 1]"));
  }
  if (!(c.min_feature_persistence >= 0 && c.min_feature_persistence < 1)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "count.min_feature_persistence = ", c.min_feature_persistence, " must be in [0, 1)"));
  }
  if (o.extra_source_features < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("extra_source_features = ", o.extra_source_features, " must be >= 0"));
  }
  if (o.extra_target_features < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("extra_target_features = ", o.extra_target_features, " must be >= 0"));
  }
  if (o.min_extra_target_features < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_extra_target_features = ", o.min_extra_target_features, " must be >= 0"));
  }
  if (!(o.distance_weight >= 0) || !std::isfinite(o.distance_weight)) {
    return absl::InvalidArgumentError(
        absl::StrCat("distance_weight = ", o.distance_weight, " must be a finite number >= 0"));
  }
  if (!(o.hks_weight >= 0) || !std::isfinite(o.hks_weight)) {
    return absl::InvalidArgumentError(
        absl::StrCat("hks_weight = ", o.hks_weight, " must be a finite number >= 0"));
  }
  if (o.prune_from_level < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("prune_from_level = ", o.prune_from_level, " must be >= 1"));
  }
  if (o.beam_width < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("beam_width = ", o.beam_width, " must be >= 0 (0 = the paper's 1/m' rule)"));
  }
  if (!(o.reverse_ratio >= 0) || !std::isfinite(o.reverse_ratio)) {
    return absl::InvalidArgumentError(
        absl::StrCat("reverse_ratio = ", o.reverse_ratio, " must be a finite number >= 0"));
  }
  if (!(o.reverse_distortion_ratio >= 0) || !std::isfinite(o.reverse_distortion_ratio)) {
    return absl::InvalidArgumentError(absl::StrCat("reverse_distortion_ratio = ",
                                                   o.reverse_distortion_ratio,
                                                   " must be a finite number >= 0"));
  }
  if (o.distortion_samples < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("distortion_samples = ", o.distortion_samples, " must be >= 2"));
  }
  if (o.min_beam_width < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_beam_width = ", o.min_beam_width, " must be >= 0"));
  }
  if (o.top_k < 1 || o.top_k > 100000) {
    return absl::InvalidArgumentError(absl::StrCat("top_k = ", o.top_k, " must be in 1..100000"));
  }
  if (!(o.alternative_margin >= 0) || !std::isfinite(o.alternative_margin)) {
    return absl::InvalidArgumentError(absl::StrCat("alternative_margin = ", o.alternative_margin,
                                                   " must be a finite number >= 0"));
  }
  if (o.max_alternatives < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_alternatives = ", o.max_alternatives, " must be >= 0"));
  }
  if (o.verify_candidates < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("verify_candidates = ", o.verify_candidates, " must be >= 0"));
  }
  if (!(o.verify_margin >= 0) || !std::isfinite(o.verify_margin)) {
    return absl::InvalidArgumentError(
        absl::StrCat("verify_margin = ", o.verify_margin, " must be a finite number >= 0"));
  }
  if (!(o.orientation_weight >= 0) || !std::isfinite(o.orientation_weight)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "orientation_weight = ", o.orientation_weight, " must be a finite number >= 0"));
  }
  if (!(o.residual_weight >= 0) || !std::isfinite(o.residual_weight)) {
    return absl::InvalidArgumentError(
        absl::StrCat("residual_weight = ", o.residual_weight, " must be a finite number >= 0"));
  }
  if (o.max_outliers < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_outliers = ", o.max_outliers, " must be >= 0"));
  }
  if (o.outlier_candidates < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("outlier_candidates = ", o.outlier_candidates, " must be >= 1"));
  }
  if (!(o.outlier_gain >= 0 && o.outlier_gain < 1)) {
    return absl::InvalidArgumentError(
        absl::StrCat("outlier_gain = ", o.outlier_gain, " must be in [0, 1)"));
  }
  if (!(o.alternative_slack >= 0) || !std::isfinite(o.alternative_slack)) {
    return absl::InvalidArgumentError(absl::StrCat("alternative_slack = ", o.alternative_slack,
                                                   " must be a finite number >= 0"));
  }
  if (!(o.confidence_scale > 0) || !std::isfinite(o.confidence_scale)) {
    return absl::InvalidArgumentError(absl::StrCat("confidence_scale = ", o.confidence_scale,
                                                   " must be a positive finite number"));
  }
  return absl::OkStatus();
}

int Differences(const std::vector<int>& a, const std::vector<int>& b) {
  int n = 0;
  for (size_t i = 0; i < a.size(); ++i) n += a[i] != b[i];
  return n;
}

// delta_i of the file comment for every source point of `map`.
std::vector<double> ChangeCosts(const CorrespondenceScorer& scorer, const std::vector<int>& map,
                                double score) {
  const int m = scorer.source_size(), mt = scorer.target_size();
  std::vector<int> user(mt, -1);
  for (int i = 0; i < m; ++i) user[map[i]] = i;
  std::vector<double> delta(m, std::numeric_limits<double>::infinity());
  std::vector<int> h = map;
  for (int i = 0; i < m; ++i) {
    for (int t = 0; t < mt; ++t) {
      if (t == map[i]) continue;
      const int j = user[t];
      h[i] = t;
      if (j >= 0) h[j] = map[i];
      const double d = scorer.Score(h) - score;
      delta[i] = std::min(delta[i], d);
      if (j >= 0) delta[j] = std::min(delta[j], d);
      h[i] = map[i];
      if (j >= 0) h[j] = t;
    }
  }
  return delta;
}

// A map of the search with its ranking score.
struct Ranked {
  const ScoredMap* found;
  double score;              // what the maps are ranked by
  double residual;
  double orientation = 0;    // O(h)
  double unoriented = 0;     // score without the orientation term (alternatives' margin)
};

SparseMap MakeMap(const CorrespondenceScorer& scorer, const Ranked& r,
                  const std::vector<VertexId>& sp, const std::vector<VertexId>& tp,
                  double confidence_scale) {
  SparseMap out;
  const std::vector<int>& map = r.found->map;
  const double score = r.found->score;
  out.map = map;
  out.score = r.score;
  out.score_icd = score;
  out.residual = r.residual;
  out.orientation = r.orientation;
  const std::vector<double> delta = ChangeCosts(scorer, map, score);
  const double scale = confidence_scale * std::max(score, std::numeric_limits<double>::min());
  for (size_t i = 0; i < map.size(); ++i) {
    const double c = std::isinf(delta[i]) ? 1.0 : 1.0 - std::exp(-std::max(0.0, delta[i]) / scale);
    out.matches.push_back({sp[i], tp[map[i]], std::min(c, 1.0)});
  }
  return out;
}

}  // namespace

absl::StatusOr<SparseSearchMethod> ParseSparseSearchMethod(absl::string_view name) {
  if (name == "beam") return SparseSearchMethod::kBeam;
  if (name == "exact") return SparseSearchMethod::kExact;
  return absl::InvalidArgumentError(
      absl::StrCat("search = '", name, "' is not a sparse search method (beam, exact)"));
}

absl::string_view SparseSearchMethodName(SparseSearchMethod method) {
  return method == SparseSearchMethod::kBeam ? "beam" : "exact";
}

absl::StatusOr<FeatureCountRule> ParseFeatureCountRule(absl::string_view name) {
  if (name == "threshold") return FeatureCountRule::kThreshold;
  if (name == "gap") return FeatureCountRule::kLargestGap;
  return absl::InvalidArgumentError(
      absl::StrCat("count rule = '", name, "' is not a feature count rule (threshold, gap)"));
}

absl::string_view FeatureCountRuleName(FeatureCountRule rule) {
  return rule == FeatureCountRule::kThreshold ? "threshold" : "gap";
}

int ChooseFeatureCount(absl::Span<const double> p, const FeatureCountOptions& o) {
  const int n = static_cast<int>(p.size());
  if (n <= o.min_count) return n;
  const int hi = std::min(o.max_count, n);
  int k = o.min_count;
  if (o.rule == FeatureCountRule::kThreshold) {
    k = 0;
    while (k < n && p[k] >= o.min_relative_persistence) ++k;
  } else {
    // Gaps are defined between candidates, so k = n (all of them) is never chosen here: past
    // the last candidate the diagram may go on (the candidates are a prefix of the maxima).
    double best = -1;
    for (int c = o.min_count; c <= hi && c < n; ++c) {
      const double gap =
          p[c] > 0 ? p[c - 1] / p[c] : std::numeric_limits<double>::max();
      if (gap > best) {
        best = gap;
        k = c;
      }
    }
  }
  return std::clamp(k, o.min_count, hi);
}

std::string SparseMatchOptions::CacheKey() const {
  return absl::StrCat(
      "sm:count=", FeatureCountRuleName(count.rule), ",", count.min_count, ",", count.max_count,
      ",", count.min_relative_persistence, ",", count.min_feature_persistence,
      ":extra=", extra_source_features, ",",
      extra_target_features, ",", min_extra_target_features, ":ic=p", ic.p, ",w",
      static_cast<int>(ic.weighting), ",s", static_cast<int>(ic.sigma.kind), ",", ic.sigma.value,
      ",n", static_cast<int>(ic.normalization), ":hks=", hks_weight, ":dd=", distance_weight,
      ":search=", SparseSearchMethodName(search), ",", prune_from_level, ",", beam_width, ",",
      min_beam_width, ",", top_k, ":verify=", verify_candidates, ",", verify_margin, ",",
      residual_weight, ",", orientation_weight, ":reverse=", reverse_ratio, ",",
      reverse_distortion_ratio, ",", distortion_samples,
      ":outliers=", max_outliers, ",", outlier_gain, ",", outlier_candidates,
      ":out=", alternative_margin, ",", alternative_slack, ",", max_alternatives, ",", confidence_scale);
}

std::string SparseShapeOptions::CacheKey() const {
  return absl::StrCat(spectrum.CacheKey(), "|", distance.CacheKey(), "|", features.CacheKey());
}

namespace {

// What one pair's searches share: both point sets' intersection configurations and the HKS
// distances of every source candidate in use to every target point.
struct Problem {
  const SparseFeatures* source = nullptr;
  const SparseFeatures* target = nullptr;
  IntersectionConfiguration ic_source;  // the m source points
  IntersectionConfiguration ic_target;  // the m' target points
  Eigen::MatrixXd unary;                // m x m': lambda HKS + mu distance distribution
  TripleOrientations orient_source, orient_target;  // when orientation_weight > 0
  // The target's samples the residual checks maps against: its own, or when both meshes have
  // the same face list (a mesh against itself, a moved copy) an offset sample of the same
  // density, whose points differ from the source's (else the identity's samples coincide,
  // R = 0, and its mirror image, whose do not, is no longer an alternative;
  // sparse_verification.h).
  const FieldSample* onto = nullptr;
  FieldSample offset_target;  // that offset sample, when needed
};

// The source points [subset] of the problem's m as their own intersection configuration: the
// entries of the pairs among them (the same sigma; cosine normalisation is per entry).
IntersectionConfiguration SubsetIc(const IntersectionConfiguration& ic,
                                   const std::vector<int>& subset) {
  IntersectionConfiguration out = ic;
  const int k = static_cast<int>(subset.size());
  out.m = k;
  std::vector<int> pair(out.num_pairs());
  for (int i = 0; i < k; ++i) {
    for (int j = i; j < k; ++j) {
      pair[IntersectionConfiguration::PairIndex(i, j, k)] =
          IntersectionConfiguration::PairIndex(subset[i], subset[j], ic.m);
    }
  }
  out.matrix.resize(out.num_pairs(), out.num_pairs());
  for (int c = 0; c < out.num_pairs(); ++c) {
    for (int r = 0; r < out.num_pairs(); ++r) out.matrix(r, c) = ic.matrix(pair[r], pair[c]);
  }
  return out;
}

// The searches' result for one source subset: the distinct solutions ranked.
struct Solution {
  std::vector<int> subset;  // source candidate indices, in map order
  std::unique_ptr<CorrespondenceScorer> scorer;
  std::vector<ScoredMap> found;  // what the search returned (Ranked points into it)
  std::vector<Ranked> ranked;    // the distinct solutions, best first
  int64_t nodes = 0;
  // The best score of the search made comparable across subset sizes: the mean ICD + unary
  // term, score / k^4.
  double icd_normalized = 0;
  double search_seconds = 0, verify_seconds = 0;
};

absl::StatusOr<Solution> Solve(const Problem& p, std::vector<int> subset,
                               const SparseMatchOptions& options, bool verify_heads) {
  Solution sol;
  sol.subset = std::move(subset);
  const int m = static_cast<int>(sol.subset.size());
  const int mt = p.ic_target.m;
  const bool all = m == p.ic_source.m;
  absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> scorer =
      MakeIcdScorer(all ? p.ic_source : SubsetIc(p.ic_source, sol.subset), p.ic_target);
  if (!scorer.ok()) return scorer.status();
  if (options.hks_weight > 0 || options.distance_weight > 0) {
    Eigen::MatrixXd unary(m, mt);
    for (int i = 0; i < m; ++i) unary.row(i) = p.unary.row(sol.subset[i]);
    scorer =
        AddUnaryTerm(*std::move(scorer), std::move(unary), UnaryWeightPerIcdTerm(1.0, m), "unary");
    if (!scorer.ok()) return scorer.status();
  }
  sol.scorer = *std::move(scorer);

  auto t = Clock::now();
  if (absl::Status s = options.stop.Check(); !s.ok()) return s;
  if (options.search == SparseSearchMethod::kBeam) {
    BeamOptions bo;
    bo.prune_from_level = std::min(options.prune_from_level, m);
    bo.beam_width = options.beam_width;
    bo.min_beam_width = options.min_beam_width;
    bo.top_k = options.top_k;
    bo.stop = options.stop;
    absl::StatusOr<BeamResult> r = BeamSearch(*sol.scorer, bo);
    if (!r.ok()) return r.status();
    sol.found = std::move(r->top);
    sol.nodes = r->nodes;
  } else {
    RankOptions ro;
    ro.top_k = options.top_k;
    ro.stop = options.stop;
    absl::StatusOr<RankResult> r = RankPermutations(*sol.scorer, ro);
    if (!r.ok()) return r.status();
    sol.found = std::move(r->top);
    sol.nodes = r->nodes;
  }
  sol.search_seconds = Since(t);
  if (sol.found.empty()) return absl::InternalError("the search returned no map");

  // The distinct solutions ("heads", in search order: a map differing from every earlier head
  // in at least half of the points starts a new one; the others are its variations), each
  // represented by its best variation, then ranked with the distance-profile residual.
  t = Clock::now();
  const std::vector<ScoredMap>& found = sol.found;
  const int distinct = (m + 1) / 2;
  const int max_heads = std::max(options.verify_candidates, options.max_alternatives + 1);
  std::vector<const ScoredMap*> heads;
  // The margins are relative plus alternative_slack per term: a best score of 0 (a shape
  // matched onto itself) must still admit its mirror image, which is 0 only up to the mesh.
  const double m4 = static_cast<double>(m) * m * m * m;
  const double head_limit =
      found[0].score * (1.0 + std::max(options.verify_margin, options.alternative_margin)) +
      options.alternative_slack * m4;
  for (const ScoredMap& f : found) {
    if (static_cast<int>(heads.size()) >= max_heads || f.score > head_limit) break;
    bool is_new = true;
    for (const ScoredMap* h : heads) is_new &= Differences(f.map, h->map) >= distinct;
    if (is_new) heads.push_back(&f);
  }
  const bool verify = verify_heads && options.verify_candidates > 0 &&
                      p.source->samples.size() > 0 && p.target->samples.size() > 0;
  const double verify_limit =
      found[0].score * (1.0 + options.verify_margin) + options.alternative_slack * m4;
  for (size_t i = 0; i < heads.size(); ++i) {
    const ScoredMap* h = heads[i];
    if (verify && static_cast<int>(i) < options.verify_candidates && h->score <= verify_limit) {
      if (absl::Status s = options.stop.Check(); !s.ok()) return s;
      const double r = ProfileResidual(p.source->samples, sol.subset, *p.onto, h->map);
      const double unoriented = h->score / m4 + options.residual_weight * r;
      const double o = options.orientation_weight > 0
                           ? OrientationAgreement(p.orient_source, sol.subset, p.orient_target,
                                                  h->map)
                           : 0.0;
      sol.ranked.push_back(
          {h, unoriented + options.orientation_weight * (1.0 - std::abs(o)), r, o, unoriented});
    } else if (!verify) {
      sol.ranked.push_back({h, h->score / m4, 0.0, 0.0, h->score / m4});
    }
  }
  std::stable_sort(sol.ranked.begin(), sol.ranked.end(),
                   [](const Ranked& a, const Ranked& b) { return a.score < b.score; });
  sol.icd_normalized = found[0].score / m4;
  sol.verify_seconds = Since(t);
  return sol;
}

}  // namespace

namespace {

// One direction: m source points into m' target points (the file comment's steps 1-4).
absl::StatusOr<SparseCorrespondence> MatchOneWay(const MeshData& source, const SparseFeatures& fs,
                                                 const MeshData& target, const SparseFeatures& ft,
                                                 const SparseMatchOptions& options) {
  const auto start = Clock::now();
  if (fs.distances.fields.rows() != source.num_vertices() ||
      ft.distances.fields.rows() != target.num_vertices()) {
    return absl::InvalidArgumentError("the features were computed on another mesh");
  }
  if (fs.descriptors.cols() != ft.descriptors.cols()) {
    return absl::InvalidArgumentError(absl::StrCat(
        "the two meshes' HKS descriptors have ", fs.descriptors.cols(), " and ",
        ft.descriptors.cols(), " times: compute both with the same descriptor options"));
  }
  const int min_count = options.count.min_count;
  for (const auto& [f, side] :
       {std::pair<const SparseFeatures*, const char*>{&fs, "source"}, {&ft, "target"}}) {
    const int features = static_cast<int>(
        std::count_if(f->persistence.begin(), f->persistence.end(),
                      [&](double p) { return p >= options.count.min_feature_persistence; }));
    if (features < min_count) {
      return absl::FailedPreconditionError(absl::StrCat(
          "the ", side, " mesh has ", features, " feature point", features == 1 ? "" : "s",
          " (HKS maxima of relative persistence >= ", options.count.min_feature_persistence,
          ", of ", f->num_maxima, " maxima in all); matching needs at least ", min_count,
          " (count.min_count)"));
    }
  }
  // 1. The counts.
  SparseCorrespondence out;
  const int m =
      std::min({ChooseFeatureCount(fs.persistence, options.count) + options.extra_source_features,
                fs.size(), ft.size()});
  const int own_target = ChooseFeatureCount(ft.persistence, options.count);
  const int mt = std::min(
      std::max(own_target + options.extra_target_features, m + options.min_extra_target_features),
      ft.size());

  // 2. The intersection configurations and HKS distances.
  auto t = Clock::now();
  Problem p;
  p.source = &fs;
  p.target = &ft;
  p.onto = &ft.samples;
  if (ft.samples.size() > 0 && source.mesh.faces.rows() == target.mesh.faces.rows() &&
      source.mesh.faces == target.mesh.faces) {
    p.offset_target =
        SampleFields(target, ft.distances.fields, ft.samples.size(), /*offset=*/true);
    p.onto = &p.offset_target;
  }
  if (absl::Status s = options.stop.Check(); !s.ok()) return s;
  absl::StatusOr<IntersectionConfiguration> ic_s =
      ComputeIntersectionConfiguration(source, CandidateSubset(fs, m), options.ic);
  if (!ic_s.ok()) return ic_s.status();
  p.ic_source = *std::move(ic_s);
  if (absl::Status s = options.stop.Check(); !s.ok()) return s;
  absl::StatusOr<IntersectionConfiguration> ic_t =
      ComputeIntersectionConfiguration(target, CandidateSubset(ft, mt), options.ic);
  if (!ic_t.ok()) return ic_t.status();
  p.ic_target = *std::move(ic_t);
  p.unary = Eigen::MatrixXd::Zero(m, mt);
  if (options.hks_weight > 0) {
    p.unary += options.hks_weight *
               HksDescriptorDistances(fs.descriptors.topRows(m), ft.descriptors.topRows(mt));
  }
  if (options.distance_weight > 0) {
    if (fs.distance_quantiles.cols() != ft.distance_quantiles.cols() ||
        fs.distance_quantiles.rows() < m || ft.distance_quantiles.rows() < mt) {
      return absl::InvalidArgumentError(
          "distance_weight > 0 needs both meshes' distance_quantiles with the same levels");
    }
    // HksDescriptorDistances is the RMS row difference of any two descriptor matrices.
    p.unary += options.distance_weight * HksDescriptorDistances(fs.distance_quantiles.topRows(m),
                                                                ft.distance_quantiles.topRows(mt));
  }
  if (options.orientation_weight > 0) {
    p.orient_source = TripleOrientations(source, fs.distances.fields, m);
    p.orient_target = TripleOrientations(target, ft.distances.fields, mt);
  }
  out.timings.ic = Since(t);

  // 3. The search on all m points, then (outliers) without one of the least certain points at
  // a time: a source feature without a counterpart on the target distorts every term it is in,
  // so leaving it out lowers the mean term by much more than leaving out a point that fits.
  // The subsets are compared by the search's score alone; the chosen one is then verified.
  std::vector<int> all(m);
  for (int i = 0; i < m; ++i) all[i] = i;
  absl::StatusOr<Solution> best = Solve(p, all, options, /*verify_heads=*/true);
  if (!best.ok()) return best.status();
  out.search_nodes = best->nodes;
  out.timings.search += best->search_seconds;
  out.timings.verify += best->verify_seconds;
  for (int drop = 0; drop < options.max_outliers; ++drop) {
    const int k = static_cast<int>(best->subset.size());
    if (k <= min_count) break;
    // The candidates to leave out: the points whose match the score is least sure of.
    const std::vector<double> delta =
        ChangeCosts(*best->scorer, best->ranked[0].found->map, best->ranked[0].found->score);
    std::vector<int> order(k);
    std::iota(order.begin(), order.end(), 0);
    std::stable_sort(order.begin(), order.end(), [&](int x, int y) { return delta[x] < delta[y]; });
    order.resize(std::min(k, options.outlier_candidates));
    std::optional<Solution> better;
    for (int leave : order) {
      std::vector<int> subset;
      for (int i = 0; i < k; ++i) {
        if (i != leave) subset.push_back(best->subset[i]);
      }
      absl::StatusOr<Solution> s = Solve(p, std::move(subset), options, /*verify_heads=*/false);
      if (!s.ok()) return s.status();
      out.search_nodes += s->nodes;
      out.timings.search += s->search_seconds;
      if (s->icd_normalized < (1.0 - options.outlier_gain) * best->icd_normalized &&
          (!better.has_value() || s->icd_normalized < better->icd_normalized)) {
        better = *std::move(s);
      }
    }
    if (!better.has_value()) break;
    absl::StatusOr<Solution> verified = Solve(p, better->subset, options, /*verify_heads=*/true);
    if (!verified.ok()) return verified.status();
    out.search_nodes += verified->nodes;
    out.timings.search += verified->search_seconds;
    out.timings.verify += verified->verify_seconds;
    best = *std::move(verified);
  }

  // 4. Alternatives (the other distinct solutions within the margin) and confidences.
  t = Clock::now();
  if (absl::Status s = options.stop.Check(); !s.ok()) return s;
  const Solution& sol = *best;
  out.source_count = static_cast<int>(sol.subset.size());
  out.target_count = mt;
  out.source_candidates = sol.subset;
  for (int i : sol.subset) out.source_points.push_back(fs.vertices[i]);
  out.target_points.assign(ft.vertices.begin(), ft.vertices.begin() + mt);
  std::vector<const Ranked*> kept = {&sol.ranked[0]};
  // Alternatives are the maps the distances cannot tell apart from the best: the margin is on
  // the score without the orientation term (the list is what the distances leave open).
  const double limit =
      sol.ranked[0].unoriented * (1.0 + options.alternative_margin) + options.alternative_slack;
  for (size_t i = 1; i < sol.ranked.size(); ++i) {
    if (static_cast<int>(kept.size()) > options.max_alternatives) break;
    if (sol.ranked[i].unoriented > limit) continue;
    kept.push_back(&sol.ranked[i]);
  }
  out.best = MakeMap(*sol.scorer, *kept[0], out.source_points, out.target_points,
                     options.confidence_scale);
  for (size_t i = 1; i < kept.size(); ++i) {
    if (absl::Status s = options.stop.Check(); !s.ok()) return s;
    out.alternatives.push_back(MakeMap(*sol.scorer, *kept[i], out.source_points, out.target_points,
                                       options.confidence_scale));
  }
  out.timings.output = Since(t);
  out.timings.total = Since(start);
  return out;
}

// `r`, found from the target to the source, as a correspondence from the source to the target
// (SparseCorrespondence::reversed).
SparseCorrespondence Inverted(const SparseCorrespondence& r, const SparseFeatures& fs,
                              const SparseFeatures& ft) {
  SparseCorrespondence out;
  out.reversed = true;
  out.source_count = r.source_count;
  out.source_candidates = r.best.map;  // r's targets are the source's first candidates
  for (int i : out.source_candidates) out.source_points.push_back(fs.vertices[i]);
  out.target_count = 1 + *std::max_element(r.source_candidates.begin(), r.source_candidates.end());
  out.target_points.assign(ft.vertices.begin(), ft.vertices.begin() + out.target_count);
  auto invert = [&](const SparseMap& m) {
    SparseMap o = m;
    o.map = r.source_candidates;
    for (SparseMatch& match : o.matches) std::swap(match.source, match.target);
    return o;
  };
  out.best = invert(r.best);
  for (const SparseMap& alt : r.alternatives) out.alternatives.push_back(invert(alt));
  out.search_nodes = r.search_nodes;
  out.timings = r.timings;
  return out;
}

}  // namespace

absl::StatusOr<SparseDirections> MatchSparseBothWays(const MeshData& source,
                                                    const SparseFeatures& fs,
                                                    const MeshData& target,
                                                    const SparseFeatures& ft,
                                                    const SparseMatchOptions& options) {
  if (absl::Status s = ValidateOptions(options); !s.ok()) return s;
  SparseDirections out;
  absl::StatusOr<SparseCorrespondence> forward = MatchOneWay(source, fs, target, ft, options);
  if (!forward.ok()) return forward.status();
  out.forward = *std::move(forward);
  if (options.reverse_ratio == 0) return out;
  absl::StatusOr<SparseCorrespondence> reverse = MatchOneWay(target, ft, source, fs, options);
  if (!reverse.ok()) return reverse.status();
  out.reverse = Inverted(*reverse, fs, ft);
  return out;
}

bool ReverseScoresBetter(const SparseDirections& directions, double reverse_ratio) {
  return directions.reverse.has_value() &&
         directions.reverse->best.score < reverse_ratio * directions.forward.best.score;
}

SparseCorrespondence TakeDirection(SparseDirections directions, bool reversed) {
  if (!directions.reverse.has_value()) return std::move(directions.forward);
  SparseCorrespondence& taken = reversed ? *directions.reverse : directions.forward;
  const SparseCorrespondence& other = reversed ? directions.forward : *directions.reverse;
  taken.search_nodes += other.search_nodes;
  taken.timings.ic += other.timings.ic;
  taken.timings.search += other.timings.search;
  taken.timings.verify += other.timings.verify;
  taken.timings.output += other.timings.output;
  taken.timings.total += other.timings.total;
  return std::move(taken);
}

absl::StatusOr<SparseCorrespondence> MatchSparseFeatures(const MeshData& source,
                                                         const SparseFeatures& fs,
                                                         const MeshData& target,
                                                         const SparseFeatures& ft,
                                                         const SparseMatchOptions& options) {
  const auto start = Clock::now();
  absl::StatusOr<SparseDirections> both = MatchSparseBothWays(source, fs, target, ft, options);
  if (!both.ok()) return both.status();
  const bool reversed = ReverseScoresBetter(*both, options.reverse_ratio);
  SparseCorrespondence out = TakeDirection(*std::move(both), reversed);
  out.timings.total = Since(start);
  return out;
}

absl::Status PrepareSparseShape(const SparseShapeOptions& options, const StopCondition& stop,
                                SparseShape* shape, SparseTimings* timings, DerivedData* data) {
  if (shape->mesh == nullptr) return absl::InvalidArgumentError("the shape has no mesh");
  SparseTimings local;
  SparseTimings& tm = timings != nullptr ? *timings : local;
  InMemoryDerivedData own;  // when the caller has no memo: this shape's stages only
  DerivedData& memo = data != nullptr ? *data : own;
  if (shape->spectrum == nullptr) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    const auto t = Clock::now();
    absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
        memo.Spectrum(shape->mesh, options.spectrum, stop);
    if (!s.ok()) return s.status();
    shape->spectrum = *std::move(s);
    tm.spectrum += Since(t);
  }
  if (shape->solver == nullptr) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    const auto t = Clock::now();
    // The pipeline's solver stage (a spectral metric asks the memo for its own spectrum).
    absl::StatusOr<std::shared_ptr<const DistanceSolver>> s =
        memo.Solver(shape->mesh, options.distance, stop);
    if (!s.ok()) return s.status();
    shape->solver = *std::move(s);
    tm.solver += Since(t);
  }
  if (shape->features == nullptr) {
    const auto t = Clock::now();
    absl::StatusOr<SparseFeatures> f =
        ComputeSparseFeatures(*shape->spectrum, *shape->solver, options.features, stop);
    if (!f.ok()) return f.status();
    shape->features = std::make_shared<const SparseFeatures>(*std::move(f));
    tm.features += Since(t);
  }
  return absl::OkStatus();
}

absl::StatusOr<SparseCorrespondence> MatchShapesSparse(SparseShape source, SparseShape target,
                                                       const SparseShapeOptions& shape_options,
                                                       const SparseMatchOptions& options,
                                                       DerivedData* data) {
  const auto start = Clock::now();
  SparseTimings timings;
  for (auto& [shape, side] :
       {std::pair<SparseShape*, const char*>{&source, "source"}, {&target, "target"}}) {
    if (absl::Status s = PrepareSparseShape(shape_options, options.stop, shape, &timings, data);
        !s.ok()) {
      return absl::Status(s.code(), absl::StrCat(side, ": ", s.message()));
    }
  }
  absl::StatusOr<SparseCorrespondence> out =
      MatchSparseFeatures(*source.mesh, *source.features, *target.mesh, *target.features, options);
  if (!out.ok()) return out.status();
  timings.ic = out->timings.ic;
  timings.search = out->timings.search;
  timings.verify = out->timings.verify;
  timings.output = out->timings.output;
  timings.total = Since(start);
  out->timings = timings;
  return out;
}

}  // namespace fuzzygeo
