// ICD and GDD scorers against their definitions read literally, and the incremental evaluator
// against the scorer's own Score.
#include <algorithm>
#include <cmath>
#include <initializer_list>
#include <numeric>
#include <random>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/ic/correspondence_scorer.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/ic/unary_term_scorer.h"
#include "tests/search/search_fixtures.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;
using testing::RandomIc;
using testing::RandomInjectiveMap;
using testing::RandomPointSetDistances;

// Definition 4.3 over all ordered (i, j, k, l), restricted to the source points in `subset`
// (all of them for the full score).
double LiteralIcd(const IntersectionConfiguration& s, const IntersectionConfiguration& t,
                  const std::vector<int>& map, const std::vector<int>& subset,
                  const IcdOptions& o) {
  double sum = 0.0;
  for (int i : subset) {
    for (int j : subset) {
      for (int k : subset) {
        for (int l : subset) {
          if (!o.include_diagonal_pairs && (i == j || k == l)) continue;
          double w = 1.0;
          if (o.sum == IcdSum::kUnorderedPairs) {
            // Each {{i, j}, {k, l}} once: divide by how many ordered tuples name it.
            const int pair_ij = (i == j) ? 1 : 2, pair_kl = (k == l) ? 1 : 2;
            const bool same = std::minmax(i, j) == std::minmax(k, l);
            w = 1.0 / (pair_ij * pair_kl * (same ? 1 : 2));
          }
          sum += w * std::abs(s(i, j, k, l) - t(map[i], map[j], map[k], map[l]));
        }
      }
    }
  }
  return sum;
}

double LiteralGdd(const Eigen::MatrixXd& dx, const Eigen::MatrixXd& dy,
                  const std::vector<int>& map, const std::vector<int>& subset) {
  double sum = 0.0;
  for (int i : subset) {
    for (int j : subset) sum += std::abs(dx(i, j) - dy(map[i], map[j]));
  }
  return sum;
}

TEST(IcdScorerTest, ScoreIsDefinition43ReadLiterally) {
  std::mt19937 rng(11);
  const IntersectionConfiguration s = RandomIc(6, 1), t = RandomIc(8, 2);
  for (IcdSum sum : {IcdSum::kOrderedTuples, IcdSum::kUnorderedPairs}) {
    for (bool diagonal : {true, false}) {
      IcdOptions o;
      o.sum = sum;
      o.include_diagonal_pairs = diagonal;
      std::vector<int> all(6);
      std::iota(all.begin(), all.end(), 0);
      for (int trial = 0; trial < 5; ++trial) {
        const std::vector<int> map = RandomInjectiveMap(6, 8, rng);
        const double literal = LiteralIcd(s, t, map, all, o);
        EXPECT_NEAR(*IcdScore(s, t, map, o), literal, 1e-12 * literal);
      }
    }
  }
}

TEST(GddScorerTest, ScoreIsTheSumOverOrderedPairsRawOrNormalised) {
  std::mt19937 rng(5);
  const PointSetDistances s = RandomPointSetDistances(6, 3), t = RandomPointSetDistances(7, 4);
  std::vector<int> all(6);
  std::iota(all.begin(), all.end(), 0);
  const std::vector<int> map = RandomInjectiveMap(6, 7, rng);
  const double raw = LiteralGdd(s.pairwise, t.pairwise, map, all);
  EXPECT_NEAR(*GddScore(s, t, map), raw, 1e-12 * raw);
  GddOptions o;
  o.normalization = GddNormalization::kPointSetDiameter;
  const double normalised = LiteralGdd(s.pairwise / s.Diameter(), t.pairwise / t.Diameter(),
                                       map, all);
  EXPECT_NEAR(*GddScore(s, t, map, o), normalised, 1e-12 * normalised);
}

// Extension costs equal the growth of the literal partial score, for the next point and for
// points further down the order, whatever the order.
template <typename PartialScore>
void CheckEvaluator(const CorrespondenceScorer& scorer, PartialScore partial, std::mt19937& rng) {
  const int m = scorer.source_size(), mt = scorer.target_size();
  for (int trial = 0; trial < 4; ++trial) {
    std::vector<int> order(m);
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    const std::vector<int> map = RandomInjectiveMap(m, mt, rng);
    std::unique_ptr<PartialMapEvaluator> eval = scorer.NewEvaluator(order);
    std::vector<int> assigned;
    double total = 0.0;
    for (int level = 0; level < m; ++level) {
      const double before = partial(map, assigned);
      auto with = [&](std::initializer_list<int> positions) {
        std::vector<int> subset = assigned;
        for (int q : positions) subset.push_back(order[q]);
        return partial(map, subset);
      };
      const double tol = 1e-11 * std::max(1.0, partial(map, order));
      for (int q = level; q < m; ++q) {
        EXPECT_NEAR(eval->ExtensionCost(q, map[order[q]]), with({q}) - before, tol)
            << "level " << level << " q " << q;
        for (int r = level; r < m; ++r) {
          if (r == q) continue;
          // Inclusion-exclusion: the terms containing both q and r.
          EXPECT_NEAR(eval->PairCost(q, map[order[q]], r, map[order[r]]),
                      with({q, r}) - with({q}) - with({r}) + before, tol)
              << "level " << level << " q " << q << " r " << r;
        }
      }
      total += eval->ExtensionCost(level, map[order[level]]);
      // Each increase after a Push is the difference of the costs around it.
      std::vector<double> cost_before, pair_before;
      for (int q = level + 1; q < m; ++q) {
        cost_before.push_back(eval->ExtensionCost(q, map[order[q]]));
        for (int r = level + 1; r < m; ++r) {
          pair_before.push_back(q == r ? 0.0 : eval->PairCost(q, map[order[q]], r, map[order[r]]));
        }
      }
      eval->Push(map[order[level]]);
      assigned.push_back(order[level]);
      std::vector<int> all_targets(mt);
      std::iota(all_targets.begin(), all_targets.end(), 0);
      std::vector<double> batch(mt);
      for (int q = level + 1, i = 0; q < m; ++q) {
        const double after = eval->ExtensionCost(q, map[order[q]]);
        EXPECT_NEAR(eval->ExtensionCostIncrease(q, map[order[q]]),
                    after - cost_before[q - level - 1], tol)
            << "level " << level << " q " << q;
        for (int r = level + 1; r < m; ++r, ++i) {
          if (q == r) continue;
          const double increase = eval->PairCostIncrease(q, map[order[q]], r, map[order[r]]);
          EXPECT_NEAR(increase,
                      eval->PairCost(q, map[order[q]], r, map[order[r]]) - pair_before[i], tol)
              << "level " << level << " q " << q << " r " << r;
          // The batch form agrees for every target of r (the used ones are not asked).
          eval->PairCostIncreases(q, map[order[q]], r, all_targets, batch.data());
          EXPECT_NEAR(batch[map[order[r]]], increase, tol);
        }
      }
    }
    EXPECT_NEAR(total, scorer.Score(map), 1e-12 * scorer.Score(map));
    // Popping back restores the state: the same costs again.
    eval->Pop();
    eval->Pop();
    EXPECT_EQ(eval->level(), m - 2);
    EXPECT_NEAR(eval->ExtensionCost(m - 2, map[order[m - 2]]),
                partial(map, std::vector<int>(assigned.begin(), assigned.end() - 1)) -
                    partial(map, std::vector<int>(assigned.begin(), assigned.end() - 2)),
                1e-11 * scorer.Score(map));
  }
}

TEST(IcdScorerTest, IncrementalCostsMatchTheLiteralPartialSums) {
  std::mt19937 rng(3);
  const IntersectionConfiguration s = RandomIc(7, 5), t = RandomIc(9, 6);
  for (bool diagonal : {true, false}) {
    IcdOptions o;
    o.include_diagonal_pairs = diagonal;
    auto scorer = *MakeIcdScorer(s, t, o);
    CheckEvaluator(
        *scorer,
        [&](const std::vector<int>& map, const std::vector<int>& subset) {
          return LiteralIcd(s, t, map, subset, o);
        },
        rng);
  }
}

TEST(GddScorerTest, IncrementalCostsMatchTheLiteralPartialSums) {
  std::mt19937 rng(4);
  const PointSetDistances s = RandomPointSetDistances(7, 7), t = RandomPointSetDistances(9, 8);
  auto scorer = *MakeGddScorer(s, t);
  CheckEvaluator(
      *scorer,
      [&](const std::vector<int>& map, const std::vector<int>& subset) {
        return LiteralGdd(s.pairwise, t.pairwise, map, subset);
      },
      rng);
}

TEST(CorrespondenceScorerTest, MapsAreValidatedWithClearMessages) {
  EXPECT_THAT(ValidateMap({0, 1}, 3, 3, "map").message(), HasSubstr("has 2 entries"));
  EXPECT_THAT(ValidateMap({0, 5, 1}, 3, 4, "rank_of[2]").message(),
              HasSubstr("rank_of[2][1] = 5 is out of range: the target has 4 points"));
  EXPECT_THAT(ValidateMap({2, 0, 2}, 3, 3, "map").message(),
              HasSubstr("map[0] and map[2] both map to 2"));
  EXPECT_TRUE(ValidateMap({2, 0, 1}, 3, 3, "map").ok());
  const IntersectionConfiguration s = RandomIc(4, 1), t = RandomIc(4, 2);
  EXPECT_EQ(IcdScore(s, t, {0, 1, 1, 2}).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(CorrespondenceScorerTest, FactoriesRejectIncompatibleInputs) {
  const IntersectionConfiguration small = RandomIc(4, 1), large = RandomIc(6, 2);
  EXPECT_THAT(MakeIcdScorer(large, small).status().message(),
              HasSubstr("at least as many target points"));
  IntersectionConfiguration other_p = RandomIc(6, 3);
  other_p.p = 2.0;
  EXPECT_THAT(MakeIcdScorer(small, other_p).status().message(), HasSubstr("p = 1 vs 2"));
  IntersectionConfiguration broken = RandomIc(5, 4);
  broken.matrix.resize(3, 3);
  EXPECT_THAT(MakeIcdScorer(broken, large).status().message(), HasSubstr("needs 15 x 15"));
  PointSetDistances zero = RandomPointSetDistances(3, 1);
  zero.pairwise.setZero();
  GddOptions o;
  o.normalization = GddNormalization::kPointSetDiameter;
  EXPECT_THAT(MakeGddScorer(zero, RandomPointSetDistances(3, 2), o).status().message(),
              HasSubstr("diameter"));
  EXPECT_TRUE(MakeGddScorer(zero, RandomPointSetDistances(3, 2)).ok());
}

Eigen::MatrixXd RandomUnary(int m, int mt, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  Eigen::MatrixXd a(m, mt);
  for (Eigen::Index i = 0; i < a.size(); ++i) a.data()[i] = u(rng);
  return a;
}

double LiteralUnary(const Eigen::MatrixXd& u, double w, const std::vector<int>& map,
                    const std::vector<int>& subset) {
  double sum = 0.0;
  for (int i : subset) sum += w * u(i, map[i]);
  return sum;
}

// ICD + w U: the incremental costs still equal the growth of the literal partial sum (the
// unary terms appear in ExtensionCost only), for ICD and GDD underneath.
TEST(UnaryTermScorerTest, IncrementalCostsMatchTheLiteralPartialSums) {
  std::mt19937 rng(9);
  const IntersectionConfiguration s = RandomIc(7, 5), t = RandomIc(9, 6);
  const Eigen::MatrixXd u = RandomUnary(7, 9, 11);
  const double w = 3.5;
  auto scorer = *AddUnaryTerm(*MakeIcdScorer(s, t), u, w, "hks");
  EXPECT_EQ(scorer->name(), "icd+hks");
  CheckEvaluator(
      *scorer,
      [&](const std::vector<int>& map, const std::vector<int>& subset) {
        return LiteralIcd(s, t, map, subset, {}) + LiteralUnary(u, w, map, subset);
      },
      rng);
  const PointSetDistances ds = RandomPointSetDistances(7, 7), dt = RandomPointSetDistances(9, 8);
  auto gdd = *AddUnaryTerm(*MakeGddScorer(ds, dt), u, w);
  CheckEvaluator(
      *gdd,
      [&](const std::vector<int>& map, const std::vector<int>& subset) {
        return LiteralGdd(ds.pairwise, dt.pairwise, map, subset) + LiteralUnary(u, w, map, subset);
      },
      rng);
}

// Relabelling the source points (IC rows and unary rows alike) relabels the maps and leaves
// every score unchanged; likewise the target points.
TEST(UnaryTermScorerTest, ScoresAreInvariantToRelabelling) {
  std::mt19937 rng(10);
  const int m = 6, mt = 8;
  const IntersectionConfiguration s = RandomIc(m, 1), t = RandomIc(mt, 2);
  const Eigen::MatrixXd u = RandomUnary(m, mt, 3);
  std::vector<int> ps(m), pt(mt);  // new label i is old label ps[i]
  std::iota(ps.begin(), ps.end(), 0);
  std::iota(pt.begin(), pt.end(), 0);
  std::shuffle(ps.begin(), ps.end(), rng);
  std::shuffle(pt.begin(), pt.end(), rng);
  auto relabel = [](const IntersectionConfiguration& ic, const std::vector<int>& p) {
    IntersectionConfiguration r = ic;
    for (int i = 0; i < ic.m; ++i) {
      for (int j = i; j < ic.m; ++j) {
        for (int k = 0; k < ic.m; ++k) {
          for (int l = k; l < ic.m; ++l) {
            r.matrix(IntersectionConfiguration::PairIndex(i, j, ic.m),
                     IntersectionConfiguration::PairIndex(k, l, ic.m)) = ic(p[i], p[j], p[k], p[l]);
          }
        }
      }
    }
    return r;
  };
  std::vector<int> inverse_pt(mt);
  for (int i = 0; i < mt; ++i) inverse_pt[pt[i]] = i;
  Eigen::MatrixXd u2(m, mt);
  for (int i = 0; i < m; ++i) {
    for (int j = 0; j < mt; ++j) u2(i, j) = u(ps[i], pt[j]);
  }
  auto a = *AddUnaryTerm(*MakeIcdScorer(s, t), u, 2.0);
  auto b = *AddUnaryTerm(*MakeIcdScorer(relabel(s, ps), relabel(t, pt)), u2, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    const std::vector<int> h = RandomInjectiveMap(m, mt, rng);
    std::vector<int> h2(m);  // new source i = old ps[i] -> old h[ps[i]] = new inverse_pt[..]
    for (int i = 0; i < m; ++i) h2[i] = inverse_pt[h[ps[i]]];
    EXPECT_NEAR(a->Score(h), b->Score(h2), 1e-12 * a->Score(h));
  }
}

TEST(UnaryTermScorerTest, RejectsBadInputs) {
  const IntersectionConfiguration s = RandomIc(4, 1), t = RandomIc(5, 2);
  EXPECT_THAT(AddUnaryTerm(*MakeIcdScorer(s, t), RandomUnary(4, 4, 1), 1.0).status().message(),
              HasSubstr("is 4 x 4 but the scorer maps 4 points into 5"));
  EXPECT_THAT(AddUnaryTerm(*MakeIcdScorer(s, t), RandomUnary(4, 5, 1), -1.0).status().message(),
              HasSubstr("weight = -1"));
  Eigen::MatrixXd negative = RandomUnary(4, 5, 1);
  negative(2, 3) = -0.5;
  EXPECT_THAT(AddUnaryTerm(*MakeIcdScorer(s, t), negative, 1.0).status().message(),
              HasSubstr("unary(2, 3) = -0.5"));
  EXPECT_DOUBLE_EQ(UnaryWeightPerIcdTerm(0.5, 4), 32.0);
}

}  // namespace
}  // namespace fuzzygeo
