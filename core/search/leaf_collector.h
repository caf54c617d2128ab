// Internal to core/search: what every search does with a complete map. It keeps the top K in
// the canonical order (score recomputed from scratch, ties by the map) and counts, for each map
// to rank, the maps scoring below it and those tied with it.
//
// Searches pass the score they summed incrementally; it differs from the canonical one by
// rounding only (relative ~1e-13: every term is non-negative), so the canonical score is
// recomputed only where that could change a decision: a map near the K-th score or near a
// ranked map's tie band. The result is therefore independent of the order maps are visited in.
#ifndef FUZZYGEO_CORE_SEARCH_LEAF_COLLECTOR_H_
#define FUZZYGEO_CORE_SEARCH_LEAF_COLLECTOR_H_

#include <cmath>
#include <limits>
#include <vector>

#include "absl/types/span.h"
#include "core/ic/correspondence_scorer.h"
#include "core/search/permutation_ranking.h"
#include "core/search/scored_map.h"

namespace fuzzygeo::search_internal {

// Relative margin between an incrementally summed score and the canonical one.
inline constexpr double kScoreGuard = 1e-10;
// Relative slack before a bound prunes: bounds are sums in yet another order, and a map whose
// bound ties the K-th score must survive.
inline constexpr double kPruneSlack = 1e-9;

inline double Widen(double x, double rel) { return std::isfinite(x) ? x + rel * std::abs(x) : x; }
inline double Narrow(double x, double rel) { return std::isfinite(x) ? x - rel * std::abs(x) : x; }

class LeafCollector {
 public:
  // rank_of must hold valid maps.
  LeafCollector(const CorrespondenceScorer& scorer, int top_k,
                const std::vector<std::vector<int>>& rank_of, double tie_tolerance);

  // A known upper bound on the K-th best canonical score (e.g. from K maps found by a beam).
  void set_upper_bound(double bound) { upper_bound_ = bound; }

  // Maps scoring above this cannot change the result: prune subtrees whose lower bound exceeds
  // Widen(threshold(), kPruneSlack).
  double threshold() const;

  // A complete map (source index space) and its incrementally summed score.
  void OnLeaf(double score, absl::Span<const int> map);

  std::vector<ScoredMap> TakeTop() { return top_.Take(); }
  std::vector<MapRank> ranks() const;

 private:
  double TopThreshold() const {
    return top_.capacity() > 0 ? std::min(top_.threshold(), upper_bound_)
                               : -std::numeric_limits<double>::infinity();
  }

  struct Ranked {
    std::vector<int> map;
    MapRank rank;
    double lo, hi;  // the tie band
  };
  const CorrespondenceScorer& scorer_;
  TopK top_;
  std::vector<Ranked> ranked_;
  double ranked_max_hi_ = -std::numeric_limits<double>::infinity();
  double upper_bound_ = std::numeric_limits<double>::infinity();
};

}  // namespace fuzzygeo::search_internal

#endif  // FUZZYGEO_CORE_SEARCH_LEAF_COLLECTOR_H_
