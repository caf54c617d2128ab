// What the searches return, and how they order maps: by score, ties broken by the map itself
// (lexicographically), so every search reports the same maps in the same order.
#ifndef FUZZYGEO_CORE_SEARCH_SCORED_MAP_H_
#define FUZZYGEO_CORE_SEARCH_SCORED_MAP_H_

#include <vector>

#include "absl/types/span.h"

namespace fuzzygeo {

struct ScoredMap {
  std::vector<int> map;  // map[i] = target position of source point i
  double score = 0.0;    // CorrespondenceScorer::Score(map): summed from scratch, canonical
};

// (score, map) lexicographic: a strict total order on distinct maps.
inline bool ScoredBefore(double score_a, absl::Span<const int> a, double score_b,
                         absl::Span<const int> b) {
  if (score_a != score_b) return score_a < score_b;
  return a < b;
}

// The k first maps in that order among those offered. Offering a map twice is not detected.
class TopK {
 public:
  explicit TopK(int k) : k_(k) {}

  int capacity() const { return k_; }
  bool full() const { return static_cast<int>(items_.size()) >= k_; }
  // The largest score that could still enter: +infinity until full (-infinity if k = 0).
  double threshold() const;
  // Keeps (score, map) if it sorts before the current k-th.
  void Offer(double score, absl::Span<const int> map);
  const std::vector<ScoredMap>& items() const { return items_; }
  std::vector<ScoredMap> Take() { return std::move(items_); }

 private:
  int k_;
  std::vector<ScoredMap> items_;  // sorted, at most k
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_SEARCH_SCORED_MAP_H_
