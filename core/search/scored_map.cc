#include "core/search/scored_map.h"

#include <algorithm>
#include <limits>

namespace fuzzygeo {

double TopK::threshold() const {
  if (k_ <= 0) return -std::numeric_limits<double>::infinity();
  return full() ? items_.back().score : std::numeric_limits<double>::infinity();
}

void TopK::Offer(double score, absl::Span<const int> map) {
  if (k_ <= 0) return;
  auto before = [&](const ScoredMap& item) {
    return ScoredBefore(item.score, item.map, score, map);
  };
  if (full() && before(items_.back())) return;
  // First item that does not sort before the new one.
  auto it = std::partition_point(items_.begin(), items_.end(), before);
  items_.insert(it, ScoredMap{std::vector<int>(map.begin(), map.end()), score});
  if (static_cast<int>(items_.size()) > k_) items_.pop_back();
}

}  // namespace fuzzygeo
