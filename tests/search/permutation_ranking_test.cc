#include "core/search/permutation_ranking.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <functional>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/unary_term_scorer.h"
#include "tests/search/search_fixtures.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using testing::MakeStarPair;
using testing::RandomIc;
using testing::RandomInjectiveMap;
using testing::RandomPointSetDistances;

// Every injective map of m points into mt, in lexicographic order.
void ForEachMap(int m, int mt, const std::function<void(const std::vector<int>&)>& fn) {
  std::vector<int> map;
  std::vector<char> used(mt, 0);
  std::function<void()> rec = [&] {
    if (static_cast<int>(map.size()) == m) return fn(map);
    for (int t = 0; t < mt; ++t) {
      if (used[t]) continue;
      used[t] = 1;
      map.push_back(t);
      rec();
      map.pop_back();
      used[t] = 0;
    }
  };
  rec();
}

// Brute force: all maps scored from scratch and sorted.
std::vector<ScoredMap> SortedMaps(const CorrespondenceScorer& scorer) {
  std::vector<ScoredMap> all;
  ForEachMap(scorer.source_size(), scorer.target_size(),
             [&](const std::vector<int>& map) { all.push_back({map, scorer.Score(map)}); });
  std::sort(all.begin(), all.end(), [](const ScoredMap& a, const ScoredMap& b) {
    return ScoredBefore(a.score, a.map, b.score, b.map);
  });
  return all;
}

void ExpectSameResult(const RankResult& a, const RankResult& b, const std::string& what) {
  ASSERT_EQ(a.top.size(), b.top.size()) << what;
  for (size_t i = 0; i < a.top.size(); ++i) {
    EXPECT_EQ(a.top[i].map, b.top[i].map) << what << " position " << i;
    EXPECT_EQ(a.top[i].score, b.top[i].score) << what << " position " << i;  // bitwise
  }
  ASSERT_EQ(a.ranks.size(), b.ranks.size()) << what;
  for (size_t i = 0; i < a.ranks.size(); ++i) {
    EXPECT_EQ(a.ranks[i].score, b.ranks[i].score) << what;
    EXPECT_EQ(a.ranks[i].better, b.ranks[i].better) << what << " rank_of[" << i << "]";
    EXPECT_EQ(a.ranks[i].tied, b.ranks[i].tied) << what << " rank_of[" << i << "]";
  }
}

// Ranks the top 16 and the ranks of the truth and of one random map exhaustively into
// *exhaustive; returns the same options set to the exact search.
RankOptions ExhaustiveFirst(const CorrespondenceScorer& scorer, const std::vector<int>& truth,
                            std::mt19937& rng, RankResult* exhaustive) {
  RankOptions o;
  o.top_k = 16;
  o.rank_of = {truth, RandomInjectiveMap(scorer.source_size(), scorer.target_size(), rng)};
  o.method = RankMethod::kExhaustive;
  *exhaustive = *RankPermutations(scorer, o);
  o.method = RankMethod::kExact;
  return o;
}

TEST(RankPermutationsTest, ExhaustiveMatchesBruteForceTopAndRanks) {
  for (int mt : {5, 6}) {
    const IntersectionConfiguration s = RandomIc(5, 21), t = RandomIc(mt, 22);
    auto scorer = *MakeIcdScorer(s, t);
    const std::vector<ScoredMap> all = SortedMaps(*scorer);
    RankOptions o;
    o.method = RankMethod::kExhaustive;
    o.top_k = 16;
    o.rank_of = {all[0].map, all[37].map, all.back().map};
    const RankResult r = *RankPermutations(*scorer, o);
    ASSERT_EQ(r.top.size(), 16u);
    for (int i = 0; i < 16; ++i) {
      EXPECT_EQ(r.top[i].map, all[i].map);
      EXPECT_EQ(r.top[i].score, all[i].score);
    }
    // Random Gram matrices have no ties: the rank is the position in the sorted list.
    EXPECT_EQ(r.ranks[0].rank(), 1);
    EXPECT_EQ(r.ranks[1].rank(), 38);
    EXPECT_EQ(r.ranks[2].rank(), static_cast<int64_t>(all.size()));
    for (const MapRank& rank : r.ranks) EXPECT_EQ(rank.tied, 0);
    // Every node of the tree: sum over levels of mt! / (mt - L)!.
    int64_t nodes = 0, level_nodes = 1;
    for (int level = 0; level < 5; ++level) nodes += (level_nodes *= mt - level);
    EXPECT_EQ(r.nodes, nodes);
  }
}

// The main contract: exact returns what exhaustive returns, bit for bit, on real-mesh point sets
// (deformed stars) and both scorers, for m = 5..9, whatever bound is used.
TEST(RankPermutationsTest, ExactEqualsExhaustiveOnMeshPointSets) {
  std::mt19937 rng(1);
  int cases = 0;
  for (int m = 5; m <= 9; ++m) {
    for (unsigned seed = 0; seed < (m <= 7 ? 4u : 2u); ++seed) {
      const testing::StarPair p = MakeStarPair(m, m, 100 * m + seed);
      std::vector<std::unique_ptr<CorrespondenceScorer>> scorers;
      scorers.push_back(*MakeIcdScorer(p.ic_source, p.ic_target));
      scorers.push_back(*MakeGddScorer(p.source, p.target));
      GddOptions normalised;
      normalised.normalization = GddNormalization::kPointSetDiameter;
      scorers.push_back(*MakeGddScorer(p.source, p.target, normalised));
      for (const auto& scorer : scorers) {
        RankResult exhaustive;
        RankOptions o = ExhaustiveFirst(*scorer, p.truth, rng, &exhaustive);
        for (ExactBound bound : {ExactBound::kPrefix, ExactBound::kMinima, ExactBound::kAssignment,
                                 ExactBound::kGilmoreLawler}) {
          o.bound = bound;
          for (int beam : {0, 32}) {
            o.initial_beam_width = beam;
            const RankResult exact = *RankPermutations(*scorer, o);
            ExpectSameResult(exhaustive, exact,
                             absl::StrCat(scorer->name(), " m=", m, " seed=", seed,
                                          " bound=", static_cast<int>(bound), " beam=", beam));
            EXPECT_LE(exact.nodes - exact.initial_bound_nodes, exhaustive.nodes);
            if (m >= 8 && bound != ExactBound::kPrefix) {
              EXPECT_LT(exact.nodes, exhaustive.nodes);
            }
          }
        }
        ++cases;
      }
    }
  }
  EXPECT_EQ(cases, 3 * (4 * 3 + 2 * 2));
}

// ICD + lambda * unary: the bounds stay lower bounds, so exact still returns exhaustive's
// result bit for bit, with every bound, for permutations and injective maps; and the unary
// term can move the truth up (a unary term that is 0 on the truth and 1 elsewhere).
TEST(RankPermutationsTest, ExactEqualsExhaustiveWithAUnaryTerm) {
  std::mt19937 rng(5);
  for (int m = 5; m <= 8; ++m) {
    for (int extra : {0, 1}) {
      const int mt = m + extra;
      const testing::StarPair p = MakeStarPair(m, mt, 300 + m);
      std::uniform_real_distribution<double> u(0.0, 1.0);
      Eigen::MatrixXd unary(m, mt);
      for (Eigen::Index i = 0; i < unary.size(); ++i) unary.data()[i] = u(rng);
      for (double lambda : {0.01, 0.3}) {
        auto scorer = *AddUnaryTerm(*MakeIcdScorer(p.ic_source, p.ic_target), unary,
                                    UnaryWeightPerIcdTerm(lambda, m), "random");
        RankResult exhaustive;
        RankOptions o = ExhaustiveFirst(*scorer, p.truth, rng, &exhaustive);
        for (ExactBound bound : {ExactBound::kMinima, ExactBound::kAssignment,
                                 ExactBound::kGilmoreLawler}) {
          o.bound = bound;
          ExpectSameResult(exhaustive, *RankPermutations(*scorer, o),
                           absl::StrCat("m=", m, " m'=", mt, " lambda=", lambda,
                                        " bound=", static_cast<int>(bound)));
        }
      }
    }
  }
  const testing::StarPair p = MakeStarPair(7, 7, 42);
  Eigen::MatrixXd hint = Eigen::MatrixXd::Ones(7, 7);
  for (int i = 0; i < 7; ++i) hint(i, p.truth[i]) = 0.0;
  auto scorer = *AddUnaryTerm(*MakeIcdScorer(p.ic_source, p.ic_target), hint, 1e6);
  EXPECT_EQ(RankPermutations(*scorer)->top[0].map, p.truth);
}

TEST(RankPermutationsTest, ExactEqualsExhaustiveOnRandomMatricesAndInjectiveMaps) {
  std::mt19937 rng(2);
  for (int m = 5; m <= 8; ++m) {
    for (int extra : {0, 2}) {
      for (unsigned seed = 0; seed < 3; ++seed) {
        const int mt = m + extra;
        auto icd = *MakeIcdScorer(RandomIc(m, seed), RandomIc(mt, seed + 50));
        auto gdd = *MakeGddScorer(RandomPointSetDistances(m, seed),
                                  RandomPointSetDistances(mt, seed + 50));
        for (const CorrespondenceScorer* scorer : {icd.get(), gdd.get()}) {
          if (m + extra > 9) continue;  // keep exhaustive quick
          RankOptions o;
          o.top_k = 16;
          o.rank_of = {RandomInjectiveMap(m, mt, rng)};
          o.method = RankMethod::kExhaustive;
          const RankResult exhaustive = *RankPermutations(*scorer, o);
          o.method = RankMethod::kExact;
          ExpectSameResult(exhaustive, *RankPermutations(*scorer, o),
                           absl::StrCat(scorer->name(), " m=", m, " m'=", mt, " seed=", seed));
        }
      }
    }
  }
}

TEST(RankPermutationsTest, ExactEqualsExhaustiveOnTinyPointSets) {
  for (auto [m, mt] : {std::pair{1, 1}, std::pair{1, 4}, std::pair{2, 2}, std::pair{2, 5},
                       std::pair{3, 3}, std::pair{3, 4}}) {
    auto scorer = *MakeIcdScorer(RandomIc(m, m), RandomIc(mt, 10 + mt));
    RankOptions o;
    o.top_k = 16;
    o.rank_of = {std::vector<int>(m)};
    std::iota(o.rank_of[0].begin(), o.rank_of[0].end(), 0);
    o.method = RankMethod::kExhaustive;
    const RankResult exhaustive = *RankPermutations(*scorer, o);
    o.method = RankMethod::kExact;
    ExpectSameResult(exhaustive, *RankPermutations(*scorer, o), absl::StrCat(m, " into ", mt));
    int64_t maps = 1;
    for (int i = 0; i < m; ++i) maps *= mt - i;
    EXPECT_EQ(static_cast<int64_t>(exhaustive.top.size()), std::min<int64_t>(16, maps));
  }
}

// The cycle graph C8: d(i, j) = min(|i - j|, 8 - |i - j|), integers, so GDD has exact ties: the
// 16 symmetries of the octagon (dihedral group D8) all score 0, and many wrong maps tie too.
TEST(RankPermutationsTest, ExactTiesAreBrokenByTheMapAndCountedAsTies) {
  PointSetDistances cycle;
  cycle.pairwise.resize(8, 8);
  for (int i = 0; i < 8; ++i) {
    for (int j = 0; j < 8; ++j) cycle.pairwise(i, j) = std::min(std::abs(i - j), 8 - std::abs(i - j));
  }
  auto scorer = *MakeGddScorer(cycle, cycle);
  const std::vector<ScoredMap> all = SortedMaps(*scorer);
  RankOptions o;
  o.top_k = 20;
  o.rank_of = {{0, 1, 2, 3, 4, 5, 6, 7}, all[16].map};
  o.method = RankMethod::kExhaustive;
  const RankResult exhaustive = *RankPermutations(*scorer, o);
  o.method = RankMethod::kExact;
  const RankResult exact = *RankPermutations(*scorer, o);
  ExpectSameResult(exhaustive, exact, "cycle");
  for (int i = 0; i < 20; ++i) EXPECT_EQ(exact.top[i].map, all[i].map);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(exact.top[i].score, 0.0);
  EXPECT_GT(exact.top[16].score, 0.0);
  const MapRank& identity = exact.ranks[0];
  EXPECT_EQ(identity.better, 0);
  EXPECT_EQ(identity.tied, 15);
  EXPECT_EQ(identity.rank(), 1);
  EXPECT_EQ(identity.pessimistic_rank(), 16);
  // The 17th map ties with others of the same score: its rank counts all 16 zero maps.
  const double s17 = all[16].score;
  const int64_t same = std::count_if(all.begin(), all.end(),
                                     [&](const ScoredMap& x) { return x.score == s17; });
  EXPECT_GT(same, 1);
  EXPECT_EQ(exact.ranks[1].better, 16);
  EXPECT_EQ(exact.ranks[1].tied, same - 1);
}

// Near-ties from rounding: an icosahedron vertex of an icosphere, its five neighbours and its
// antipode have the symmetries of a pentagonal antiprism (D5, 10 maps), kept when the target
// sphere is stretched along that vertex's axis, so ICD and GDD of symmetric maps tie up to the
// last bits (and are not 0, so a relative tolerance applies).
TEST(RankPermutationsTest, ExactEqualsExhaustiveUnderSymmetry) {
  const Mesh sphere = MakeIcosphere(3);
  std::vector<VertexId> points = {0};
  std::vector<std::pair<double, VertexId>> by_angle;
  for (VertexId v = 1; v < 12; ++v) {  // the 12 icosahedron vertices come first
    by_angle.push_back({sphere.vertices.row(0).dot(sphere.vertices.row(v)), v});
  }
  std::sort(by_angle.rbegin(), by_angle.rend());
  for (int i = 0; i < 5; ++i) points.push_back(by_angle[i].second);  // the five neighbours
  points.push_back(by_angle.back().second);                           // the antipode
  Mesh stretched = sphere;
  const Eigen::RowVector3d axis = sphere.vertices.row(0).normalized();
  for (int v = 0; v < stretched.num_vertices(); ++v) {
    stretched.vertices.row(v) += 0.4 * stretched.vertices.row(v).dot(axis) * axis;
  }
  DistanceOptions d;
  d.method = DistanceMethod::kDijkstra;
  auto prepare = [&](const Mesh& mesh) {
    auto data = *PrepareMesh(mesh);
    PointSetDistances dist = *ComputePointSetDistances(**CreateDistanceSolver(data, d), points);
    IntersectionConfiguration ic = *ComputeIntersectionConfiguration(*data, dist);
    return std::pair{dist, ic};
  };
  const auto [dist_s, ic_s] = prepare(sphere);
  const auto [dist_t, ic_t] = prepare(stretched);
  auto icd = *MakeIcdScorer(ic_s, ic_t);
  auto gdd = *MakeGddScorer(dist_s, dist_t);
  for (const CorrespondenceScorer* scorer : {icd.get(), gdd.get()}) {
    RankOptions o;
    o.top_k = 16;
    o.rank_of = {{0, 1, 2, 3, 4, 5, 6}};
    o.method = RankMethod::kExhaustive;
    const RankResult exhaustive = *RankPermutations(*scorer, o);
    o.method = RankMethod::kExact;
    ExpectSameResult(exhaustive, *RankPermutations(*scorer, o), std::string(scorer->name()));
    // The other 9 symmetries tie with the identity, within rounding.
    EXPECT_GT(exhaustive.ranks[0].score, 0.0);
    EXPECT_GE(exhaustive.ranks[0].tied, 9) << scorer->name();
    EXPECT_EQ(exhaustive.ranks[0].better, 0) << scorer->name();
  }
}

TEST(RankPermutationsTest, RefusesExhaustiveAboveElevenPoints) {
  auto scorer = *MakeIcdScorer(RandomIc(12, 1), RandomIc(12, 2));
  RankOptions o;
  o.method = RankMethod::kExhaustive;
  const absl::Status s = RankPermutations(*scorer, o).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(s.message(), HasSubstr("limit of 11! = 39916800 maps"));
  EXPECT_THAT(s.message(), HasSubstr("use method = exact"));
  // Injective maps count too: 8 points into 20 is 5.1e9 maps.
  auto wide = *MakeIcdScorer(RandomIc(8, 1), RandomIc(20, 2));
  EXPECT_THAT(RankPermutations(*wide, o).status().message(), HasSubstr("8 points into 20"));
}

TEST(RankPermutationsTest, RejectsBadOptions) {
  auto scorer = *MakeIcdScorer(RandomIc(5, 1), RandomIc(5, 2));
  RankOptions o;
  o.top_k = -1;
  EXPECT_THAT(RankPermutations(*scorer, o).status().message(), HasSubstr("top_k = -1"));
  o = RankOptions{};
  o.rank_of = {{0, 1, 2, 3, 4}, {0, 1, 2, 3}};
  EXPECT_THAT(RankPermutations(*scorer, o).status().message(), HasSubstr("rank_of[1] has 4"));
  o = RankOptions{};
  o.tie_tolerance = -1;
  EXPECT_THAT(RankPermutations(*scorer, o).status().message(), HasSubstr("tie_tolerance"));
  o = RankOptions{};
  o.initial_beam_width = -3;
  EXPECT_THAT(RankPermutations(*scorer, o).status().message(), HasSubstr("initial_beam_width"));
  EXPECT_EQ(*ParseRankMethod("exact"), RankMethod::kExact);
  EXPECT_THAT(ParseRankMethod("greedy").status().message(), HasSubstr("\"greedy\""));
}

TEST(RankPermutationsTest, StoppedSearchesReturnTheRightStatus) {
  auto scorer = *MakeIcdScorer(RandomIc(10, 1), RandomIc(10, 2));
  for (RankMethod method : {RankMethod::kExhaustive, RankMethod::kExact}) {
    RankOptions o;
    o.method = method;
    o.initial_beam_width = 0;
    o.stop.set_deadline(StopCondition::Clock::now());
    absl::Status s = RankPermutations(*scorer, o).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kDeadlineExceeded) << s;
    EXPECT_THAT(s.message(), HasSubstr("stopped after"));
    std::atomic<bool> cancel{true};
    o = RankOptions{};
    o.method = method;
    o.stop.set_cancel_flag(&cancel);
    s = RankPermutations(*scorer, o).status();
    EXPECT_EQ(s.code(), absl::StatusCode::kCancelled) << s;
  }
  // A generous deadline does not get in the way.
  auto small = *MakeIcdScorer(RandomIc(6, 1), RandomIc(6, 2));
  RankOptions o;
  o.stop.set_timeout(std::chrono::minutes(5));
  EXPECT_TRUE(RankPermutations(*small, o).ok());
}

}  // namespace
}  // namespace fuzzygeo
