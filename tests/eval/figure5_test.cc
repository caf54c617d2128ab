#include <algorithm>
#include <random>

#include <gtest/gtest.h>

#include "core/eval/figure5.h"

namespace fuzzygeo {
namespace {

TEST(Figure5Test, PessimisticTiesPutCorrectMapsAfterTiedWrongOnes) {
  // Scores of all permutations: correct maps at 1.0 (alone), 3.0 (tied with two wrong maps).
  // Sorted with ties wrong-first: 1.0c, 2, 2, 3w, 3w, 3c, 5 -> positions 1 and 6.
  std::vector<CorrectMapRank> c = {{1.0, 0, 0}, {3.0, 3, 2}};
  PairStatistics s = Figure5Statistics(c);
  EXPECT_EQ(s.positions, (std::vector<int64_t>{1, 6}));
  EXPECT_EQ(s.first_correct, 1);
  EXPECT_EQ(s.correct_in_top_k, 1);
  EXPECT_EQ(s.all_correct, 6);
}

TEST(Figure5Test, CorrectMapsTiedWithEachOtherStayConsecutive) {
  // Two correct maps with the same score, tied with each other and one wrong map, after one
  // better map: order 0.5w, 2w, 2c, 2c.
  std::vector<CorrectMapRank> c = {{2.0, 1, 2}, {2.0, 1, 2}};
  PairStatistics s = Figure5Statistics(c);
  EXPECT_EQ(s.positions, (std::vector<int64_t>{3, 4}));
  EXPECT_EQ(s.correct_in_top_k, 0);
}

TEST(Figure5Test, MatchesABruteForceSortOnRandomScores) {
  std::mt19937 rng(11);
  for (int trial = 0; trial < 200; ++trial) {
    const int n = 30;
    std::vector<double> score(n);
    std::vector<bool> is_correct(n, false);
    for (double& x : score) x = static_cast<double>(rng() % 8);  // many ties
    std::vector<int> correct_ids;
    for (int i = 0; i < n; ++i) {
      if (rng() % 5 == 0) {
        is_correct[i] = true;
        correct_ids.push_back(i);
      }
    }
    if (correct_ids.empty()) continue;
    std::vector<CorrectMapRank> ranks;
    for (int c : correct_ids) {
      CorrectMapRank r{score[c], 0, 0};
      for (int i = 0; i < n; ++i) {
        if (i == c) continue;
        r.better += score[i] < score[c];
        r.tied += score[i] == score[c];
      }
      ranks.push_back(r);
    }
    // Brute force: sort by (score, correct after wrong, index).
    std::vector<int> order(n);
    for (int i = 0; i < n; ++i) order[i] = i;
    std::sort(order.begin(), order.end(), [&](int x, int y) {
      if (score[x] != score[y]) return score[x] < score[y];
      if (is_correct[x] != is_correct[y]) return !is_correct[x];
      return x < y;
    });
    std::vector<int64_t> expect;
    for (int c : correct_ids) {
      expect.push_back(std::find(order.begin(), order.end(), c) - order.begin() + 1);
    }
    const PairStatistics s = Figure5Statistics(ranks);
    EXPECT_EQ(s.positions, expect) << "trial " << trial;
  }
}

TEST(Figure5Test, SummaryAndHistogram) {
  std::vector<PairStatistics> pairs(4);
  pairs[0].first_correct = 1, pairs[0].correct_in_top_k = 2, pairs[0].all_correct = 2;
  pairs[1].first_correct = 1, pairs[1].correct_in_top_k = 1, pairs[1].all_correct = 7;
  pairs[2].first_correct = 2, pairs[2].correct_in_top_k = 1, pairs[2].all_correct = 3;
  pairs[3].first_correct = 9, pairs[3].correct_in_top_k = 0, pairs[3].all_correct = 40;
  const Figure5Summary s = Summarize(pairs, 2);
  EXPECT_DOUBLE_EQ(s.first_correct_is_1, 0.5);
  EXPECT_DOUBLE_EQ(s.first_correct_within_2, 0.75);
  EXPECT_DOUBLE_EQ(s.all_k_in_first_k, 0.25);
  EXPECT_DOUBLE_EQ(s.none_in_first_k, 0.25);
  EXPECT_EQ(s.median_all_correct, 3);
  EXPECT_EQ(s.max_all_correct, 40);
  const RankHistogram h = HistogramOfRanks({1, 1, 2, 3, 40});
  EXPECT_EQ(h.upper, (std::vector<int64_t>{1, 2, 4, 8, 16, 32, 64}));
  EXPECT_EQ(h.counts, (std::vector<int>{2, 1, 1, 0, 0, 0, 1}));
}

}  // namespace
}  // namespace fuzzygeo
