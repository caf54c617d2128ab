#include "core/eval/figure5.h"

#include <algorithm>
#include <cmath>
#include <numeric>

namespace fuzzygeo {
namespace {

bool Tied(double a, double b, double rel) {
  return std::abs(a - b) <= rel * std::max({std::abs(a), std::abs(b), 1e-300});
}

}  // namespace

PairStatistics Figure5Statistics(const std::vector<CorrectMapRank>& correct, double tie_relative) {
  PairStatistics s;
  const int n = static_cast<int>(correct.size());
  s.positions.assign(n, 0);
  // Within a group of correct maps tied with each other, positions are consecutive after all
  // the wrong maps of the tie; the group's order among itself is its input order.
  std::vector<int> order(n);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(),
                   [&](int x, int y) { return correct[x].score < correct[y].score; });
  for (int gi = 0; gi < n;) {
    int gj = gi + 1;
    while (gj < n && Tied(correct[order[gj]].score, correct[order[gi]].score, tie_relative)) ++gj;
    const int group = gj - gi;
    for (int t = gi; t < gj; ++t) {
      const CorrectMapRank& c = correct[order[t]];
      const int64_t wrong_tied = std::max<int64_t>(0, c.tied - (group - 1));
      s.positions[order[t]] = c.better + wrong_tied + (t - gi) + 1;
    }
    gi = gj;
  }
  s.first_correct = n ? *std::min_element(s.positions.begin(), s.positions.end()) : 0;
  s.all_correct = n ? *std::max_element(s.positions.begin(), s.positions.end()) : 0;
  s.correct_in_top_k = static_cast<int>(
      std::count_if(s.positions.begin(), s.positions.end(), [&](int64_t p) { return p <= n; }));
  return s;
}

Figure5Summary Summarize(const std::vector<PairStatistics>& pairs, int k) {
  Figure5Summary s;
  s.pairs = static_cast<int>(pairs.size());
  s.k = k;
  if (pairs.empty()) return s;
  std::vector<int64_t> last;
  for (const PairStatistics& p : pairs) {
    s.first_correct_is_1 += p.first_correct == 1;
    s.first_correct_within_2 += p.first_correct <= 2;
    s.all_k_in_first_k += p.correct_in_top_k == k;
    s.none_in_first_k += p.correct_in_top_k == 0;
    s.mean_correct_in_top_k += p.correct_in_top_k;
    last.push_back(p.all_correct);
  }
  const double n = static_cast<double>(pairs.size());
  s.first_correct_is_1 /= n;
  s.first_correct_within_2 /= n;
  s.all_k_in_first_k /= n;
  s.none_in_first_k /= n;
  s.mean_correct_in_top_k /= n;
  std::sort(last.begin(), last.end());
  // Lower median, as an integer rank.
  s.median_all_correct = last[(last.size() - 1) / 2];
  s.max_all_correct = last.back();
  return s;
}

RankHistogram HistogramOfRanks(const std::vector<int64_t>& ranks) {
  RankHistogram h;
  int64_t max_rank = 1;
  for (int64_t r : ranks) max_rank = std::max(max_rank, r);
  for (int64_t upper = 1;; upper *= 2) {
    h.upper.push_back(upper);
    if (upper >= max_rank) break;
  }
  h.counts.assign(h.upper.size(), 0);
  for (int64_t r : ranks) {
    size_t bin = 0;
    while (h.upper[bin] < r) ++bin;
    ++h.counts[bin];
  }
  return h;
}

}  // namespace fuzzygeo
