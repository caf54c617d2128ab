#include "core/search/beam_search.h"

#include <atomic>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/search/permutation_ranking.h"
#include "tests/search/search_fixtures.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using testing::MakeStarPair;
using testing::RandomIc;

TEST(BeamSearchTest, UnboundedBeamEqualsExhaustiveSearchOverInjectiveMaps) {
  for (auto [m, mt] : {std::pair{5, 7}, std::pair{6, 6}, std::pair{4, 9}}) {
    const testing::StarPair p = MakeStarPair(m, mt, 7 * m + mt);
    std::vector<std::unique_ptr<CorrespondenceScorer>> scorers;
    scorers.push_back(*MakeIcdScorer(p.ic_source, p.ic_target));
    scorers.push_back(*MakeGddScorer(p.source, p.target));
    for (const auto& scorer : scorers) {
      BeamOptions b;
      b.beam_width = kUnboundedBeam;
      b.top_k = 16;
      const BeamResult beam = *BeamSearch(*scorer, b);
      RankOptions r;
      r.method = RankMethod::kExhaustive;
      r.top_k = 16;
      const RankResult exhaustive = *RankPermutations(*scorer, r);
      const std::string what = absl::StrCat(scorer->name(), " ", m, " into ", mt);
      ASSERT_EQ(beam.top.size(), 16u) << what;
      for (int i = 0; i < 16; ++i) {
        EXPECT_EQ(beam.top[i].map, exhaustive.top[i].map) << what;
        EXPECT_EQ(beam.top[i].score, exhaustive.top[i].score) << what;
      }
      EXPECT_EQ(beam.nodes, exhaustive.nodes) << what;  // the same tree, every node
      EXPECT_EQ(beam.beam_width, kUnboundedBeam);
    }
  }
}

TEST(BeamSearchTest, PaperRuleKeepsOneInMPrimeOfTheFirstPrunedLevelFromThenOn) {
  auto scorer = *MakeIcdScorer(RandomIc(5, 1), RandomIc(8, 2));
  BeamOptions b;
  b.prune_from_level = 3;
  b.top_k = 4;
  const BeamResult r = *BeamSearch(*scorer, b);
  // Level 3 has 8 * 7 * 6 = 336 nodes: keep ceil(336 / 8) = 42 there and on level 4.
  EXPECT_EQ(r.beam_width, 42);
  EXPECT_EQ(r.nodes, 8 + 56 + 336 + 42 * 5 + 42 * 4);
  ASSERT_EQ(r.top.size(), 4u);
  for (size_t i = 0; i < r.top.size(); ++i) {
    EXPECT_EQ(r.top[i].score, scorer->Score(r.top[i].map));  // canonical
    if (i > 0) {
      EXPECT_TRUE(ScoredBefore(r.top[i - 1].score, r.top[i - 1].map, r.top[i].score,
                               r.top[i].map));
    }
  }
}

TEST(BeamSearchTest, AMinimumWidthWidensThePaperRuleButNeverNarrowsIt) {
  auto scorer = *MakeIcdScorer(RandomIc(5, 1), RandomIc(8, 2));
  BeamOptions b;
  b.prune_from_level = 3;
  b.top_k = 4;
  b.min_beam_width = 100;  // above the rule's 42 (the test above): 100 nodes on levels 3 and 4
  const BeamResult wide = *BeamSearch(*scorer, b);
  EXPECT_EQ(wide.beam_width, 100);
  EXPECT_EQ(wide.nodes, 8 + 56 + 336 + 100 * 5 + 100 * 4);
  b.min_beam_width = 10;  // below the rule: the rule's 42
  EXPECT_EQ(BeamSearch(*scorer, b)->beam_width, 42);
  // As wide as level 4 (8 * 7 * 6 * 5 nodes): nothing pruned, the exhaustive search's maps.
  b.min_beam_width = 8 * 7 * 6 * 5;
  const BeamResult all = *BeamSearch(*scorer, b);
  RankOptions r;
  r.method = RankMethod::kExhaustive;
  r.top_k = 4;
  const RankResult exhaustive = *RankPermutations(*scorer, r);
  ASSERT_EQ(all.top.size(), 4u);
  for (int i = 0; i < 4; ++i) {
    EXPECT_EQ(all.top[i].map, exhaustive.top[i].map);
    EXPECT_EQ(all.top[i].score, exhaustive.top[i].score);
  }
  // An explicit beam_width wins over the minimum.
  b.beam_width = 20;
  EXPECT_EQ(BeamSearch(*scorer, b)->beam_width, 20);
}

TEST(BeamSearchTest, ANarrowBeamFindsTheTruthOnAnEasyPair) {
  const testing::StarPair p = MakeStarPair(6, 10, 3);
  auto scorer = *MakeIcdScorer(p.ic_source, p.ic_target);
  BeamOptions b;
  b.prune_from_level = 2;
  b.beam_width = 200;
  b.top_k = 3;
  const BeamResult r = *BeamSearch(*scorer, b);
  EXPECT_EQ(r.beam_width, 200);
  ASSERT_EQ(r.top.size(), 3u);
  // The exact search over all 151200 injective maps agrees on the best.
  RankOptions o;
  o.top_k = 1;
  const RankResult exact = *RankPermutations(*scorer, o);
  EXPECT_EQ(r.top[0].map, exact.top[0].map);
}

TEST(BeamSearchTest, StoppedSearchReturnsTheRightStatus) {
  auto scorer = *MakeIcdScorer(RandomIc(8, 1), RandomIc(12, 2));
  BeamOptions b;
  b.stop.set_deadline(StopCondition::Clock::now());
  absl::Status s = BeamSearch(*scorer, b).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded);
  EXPECT_THAT(s.message(), HasSubstr("beam search stopped after"));
  std::atomic<bool> cancel{true};
  b = BeamOptions{};
  b.stop.set_cancel_flag(&cancel);
  EXPECT_EQ(BeamSearch(*scorer, b).status().code(), absl::StatusCode::kCancelled);
}

TEST(BeamSearchTest, RejectsBadOptionsAndRunawayLevels) {
  auto scorer = *MakeIcdScorer(RandomIc(6, 1), RandomIc(9, 2));
  BeamOptions b;
  b.prune_from_level = 0;
  EXPECT_THAT(BeamSearch(*scorer, b).status().message(), HasSubstr("prune_from_level = 0"));
  b = BeamOptions{};
  b.beam_width = -1;
  EXPECT_THAT(BeamSearch(*scorer, b).status().message(), HasSubstr("beam_width = -1"));
  b = BeamOptions{};
  b.min_beam_width = -1;
  EXPECT_THAT(BeamSearch(*scorer, b).status().message(), HasSubstr("min_beam_width = -1"));
  b = BeamOptions{};
  b.top_k = 0;
  EXPECT_THAT(BeamSearch(*scorer, b).status().message(), HasSubstr("top_k = 0"));
  b = BeamOptions{};
  b.max_nodes_per_level = 1000;
  const absl::Status s = BeamSearch(*scorer, b).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kResourceExhausted);
  EXPECT_THAT(s.message(), HasSubstr("max_nodes_per_level = 1000"));
}

}  // namespace
}  // namespace fuzzygeo
