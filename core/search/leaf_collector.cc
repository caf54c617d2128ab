#include "core/search/leaf_collector.h"

#include <algorithm>

namespace fuzzygeo::search_internal {

LeafCollector::LeafCollector(const CorrespondenceScorer& scorer, int top_k,
                             const std::vector<std::vector<int>>& rank_of, double tie_tolerance)
    : scorer_(scorer), top_(top_k) {
  for (const std::vector<int>& map : rank_of) {
    Ranked r;
    r.map = map;
    r.rank.score = scorer.Score(map);
    r.lo = Narrow(r.rank.score, tie_tolerance);
    r.hi = Widen(r.rank.score, tie_tolerance);
    ranked_max_hi_ = std::max(ranked_max_hi_, r.hi);
    ranked_.push_back(std::move(r));
  }
}

double LeafCollector::threshold() const { return std::max(TopThreshold(), ranked_max_hi_); }

void LeafCollector::OnLeaf(double score, absl::Span<const int> map) {
  double canonical = std::numeric_limits<double>::quiet_NaN();
  auto canonical_score = [&] {
    if (std::isnan(canonical)) canonical = scorer_.Score(map);
    return canonical;
  };
  if (score <= Widen(TopThreshold(), kScoreGuard)) top_.Offer(canonical_score(), map);
  for (Ranked& r : ranked_) {
    if (score < Narrow(r.lo, kScoreGuard)) {
      ++r.rank.better;
    } else if (score <= Widen(r.hi, kScoreGuard)) {
      const double c = canonical_score();
      if (c < r.lo) {
        ++r.rank.better;
      } else if (c <= r.hi && !std::equal(map.begin(), map.end(), r.map.begin())) {
        ++r.rank.tied;
      }
    }
  }
}

std::vector<MapRank> LeafCollector::ranks() const {
  std::vector<MapRank> out;
  for (const Ranked& r : ranked_) out.push_back(r.rank);
  return out;
}

}  // namespace fuzzygeo::search_internal
