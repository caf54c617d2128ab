// Section 5.1 on the real SHREC'07 meshes with the BIM ground-truth landmarks: the ICD ranking of
// permutations puts the ground truth first, and exact search agrees with exhaustive search.
// Settings as in BASELINES.md: Dijkstra distances, sigma = 10% of the point set's diameter,
// area-weighted 1-norm, ICD over ordered tuples, ties ranked pessimistically.
#include <algorithm>
#include <cstdio>
#include <limits>
#include <memory>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/eval/landmarks.h"
#include "core/eval/manifest.h"
#include "core/mesh/mesh_io.h"
#include "core/pipeline/derived_data.h"
#include "core/pipeline/scorer_factory.h"
#include "core/search/permutation_ranking.h"
#include "core/util/file_util.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

struct Category {
  std::vector<int> ids;
  std::vector<std::vector<int>> correct;
  std::map<int, MeshPoints> meshes;  // the manifest's points on each mesh
  InMemoryDerivedData data;          // distances and ICs, computed once per setting

  std::unique_ptr<CorrespondenceScorer> Scorer(int a, int b, const ScoringOptions& o) {
    absl::StatusOr<std::unique_ptr<CorrespondenceScorer>> s =
        MakeScorer(data, meshes.at(a), meshes.at(b), o);
    EXPECT_TRUE(s.ok()) << s.status();
    return *std::move(s);
  }
};

// BASELINES.md's settings: Dijkstra distances, the IC options given (sigma 10%, area weights).
ScoringOptions Baseline(IcOptions ic = {}) {
  ScoringOptions o;
  o.distance.method = DistanceMethod::kDijkstra;
  o.ic = ic;
  return o;
}

// Loads every mesh of a manifest with its point set (landmark rows).
std::unique_ptr<Category> LoadCategory(const std::string& manifest_name) {
  const std::string dir = testing::Shrec07Dir();
  auto c = std::make_unique<Category>();
  const absl::StatusOr<Manifest> manifest =
      LoadManifest(dir + "/manifests/" + manifest_name + ".json");
  EXPECT_TRUE(manifest.ok()) << manifest.status();
  if (!manifest.ok()) return c;
  c->ids = manifest->ids;
  c->correct = manifest->correct;
  for (int id : c->ids) {
    const std::string name = absl::StrCat(id);
    absl::StatusOr<Mesh> mesh = ReadMeshFromFile(dir + "/meshes/" + name + ".off");
    EXPECT_TRUE(mesh.ok()) << mesh.status();
    const auto landmarks = ReadLandmarkVertexIds(dir + "/gt/" + name + ".vts");
    EXPECT_TRUE(landmarks.ok()) << landmarks.status();
    c->meshes[id] = {*PrepareMesh(*std::move(mesh)), *SelectLandmarks(*landmarks, manifest->points)};
  }
  return c;
}

// Figure 5's statistics over every pair a < b (mapping a to b), ties ranked pessimistically.
struct PairStats {
  int pairs = 0, first_correct = 0, all_in_k = 0, identity_in_16 = 0;
  int64_t worst_identity = 0, median_last = 0, max_last = 0, nodes = 0;
};

PairStats RankAllPairs(Category& c, const ScoringOptions& scoring, bool expect_identity_in_16) {
  PairStats st;
  std::vector<int64_t> last_correct;
  const int k = static_cast<int>(c.correct.size());
  for (size_t a = 0; a < c.ids.size(); ++a) {
    for (size_t b = a + 1; b < c.ids.size(); ++b) {
      const std::unique_ptr<CorrespondenceScorer> scorer = c.Scorer(c.ids[a], c.ids[b], scoring);
      RankOptions o;
      o.top_k = 16;
      o.rank_of = c.correct;
      const RankResult r = *RankPermutations(*scorer, o);
      st.nodes += r.nodes;
      const int64_t identity_rank = r.ranks[0].pessimistic_rank();  // correct[0] is the identity
      if (expect_identity_in_16) {
        EXPECT_LE(identity_rank, 16) << c.ids[a] << " -> " << c.ids[b];
      }
      st.identity_in_16 += identity_rank <= 16;
      st.worst_identity = std::max(st.worst_identity, identity_rank);
      int64_t last = 0;
      for (const MapRank& rank : r.ranks) last = std::max(last, rank.pessimistic_rank());
      last_correct.push_back(last);
      st.all_in_k += last <= k;
      st.first_correct +=
          std::find(c.correct.begin(), c.correct.end(), r.top[0].map) != c.correct.end();
      ++st.pairs;
    }
  }
  std::sort(last_correct.begin(), last_correct.end());
  st.median_last = last_correct[last_correct.size() / 2];
  st.max_last = last_correct.back();
  return st;
}

void Print(const char* what, const PairStats& st) {
  std::printf(
      "%s: %d pairs; identity in first 16 in %d (worst rank %lld); first correct %.3f; all 16 "
      "correct in first 16 %.3f; rank of last correct median %lld max %lld; exact-search nodes "
      "%.0f per pair (the full tree has 109600)\n",
      what, st.pairs, st.identity_in_16, static_cast<long long>(st.worst_identity),
      st.first_correct / double(st.pairs), st.all_in_k / double(st.pairs),
      static_cast<long long>(st.median_last), static_cast<long long>(st.max_last),
      st.nodes / double(st.pairs));
}

class Shrec07OctopusTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    if (testing::Shrec07Available()) category_ = LoadCategory("octopus-tips").release();
  }
  static void TearDownTestSuite() {
    delete category_;
    category_ = nullptr;
  }
  static Category* category_;
};
Category* Shrec07OctopusTest::category_ = nullptr;

// With p = infinity (the max norm of Definition 4.2), the identity is among the first 16
// permutations for every one of the 171 pairs (and all 16 correct ones are for 80% of pairs,
// the paper's "more than 70%").
TEST_F(Shrec07OctopusTest, IdentityIsAmongTheFirst16WithTheMaxNorm) {
  FUZZYGEO_REQUIRE_SHREC07();
  Category& c = *category_;
  ASSERT_EQ(c.ids.size(), 19u);
  ASSERT_EQ(c.correct.size(), 16u);
  ASSERT_EQ(c.correct[0], (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  IcOptions o;
  o.p = std::numeric_limits<double>::infinity();
  const PairStats st = RankAllPairs(c, Baseline(o), /*expect_identity_in_16=*/true);
  Print("octopus-tips, ICD area p=inf, Dijkstra", st);
  EXPECT_EQ(st.pairs, 171);
  EXPECT_EQ(st.identity_in_16, 171);
  EXPECT_EQ(st.first_correct, 171);
  EXPECT_GE(st.all_in_k, 137);  // 0.807
}

// With BASELINES.md's choices (p = 1) the figures equal its independent reference exactly
// (first correct 0.982, all 16 in the first 16 0.205, last correct median 32 / max 1385); the
// identity then falls below rank 16 in 25 of the 171 pairs (worst: 155).
TEST_F(Shrec07OctopusTest, OneNormReproducesTheBaseline) {
  FUZZYGEO_REQUIRE_SHREC07();
  Category& c = *category_;
  const PairStats st = RankAllPairs(c, Baseline(), /*expect_identity_in_16=*/false);
  Print("octopus-tips, ICD area p=1, Dijkstra", st);
  EXPECT_EQ(st.pairs, 171);
  EXPECT_EQ(st.first_correct, 168);  // 0.982
  EXPECT_EQ(st.all_in_k, 35);        // 0.205
  EXPECT_EQ(st.median_last, 32);
  EXPECT_EQ(st.max_last, 1385);
  EXPECT_EQ(st.identity_in_16, 146);
}

// The default ScoringOptions (what a request with no scoring options gets; chosen by
// bench/defaults_tuner) against ground truth: all 16 correct maps first in 136 of the 171 pairs
// (0.795, the README's "defaults" column), where the defaults before the cross-validation
// (heat, the paper's sigma 10% and p = 1, no normalisation) managed 43 (0.251).
TEST_F(Shrec07OctopusTest, TheDefaultScoringRanksAsTheReadmeSays) {
  FUZZYGEO_REQUIRE_SHREC07();
  Category& c = *category_;
  const ScoringOptions defaults;
  const PairStats st = RankAllPairs(c, defaults, /*expect_identity_in_16=*/true);
  Print("octopus-tips, ScoringOptions()", st);
  EXPECT_EQ(st.pairs, 171);
  EXPECT_EQ(st.first_correct, 171);
  EXPECT_EQ(st.all_in_k, 136);
  ScoringOptions before = defaults;
  before.ic = IcOptions();  // the paper's IC: sigma 10%, p = 1, area weights, no normalisation
  const PairStats old = RankAllPairs(c, before, /*expect_identity_in_16=*/false);
  Print("octopus-tips, heat with the paper's IC", old);
  EXPECT_EQ(old.all_in_k, 43);
}

// Real point sets for m = 5 (human), 6 (hand), 8 (octopus), 9 (ant): ICD with p = 1 and
// p = infinity, GDD normalised.
TEST(Shrec07RankingTest, ExactEqualsExhaustiveOnRealPairs) {
  FUZZYGEO_REQUIRE_SHREC07();
  for (const char* manifest : {"human-extremities", "hand-tips", "octopus-tips",
                               "ant-extremities"}) {
    const std::unique_ptr<Category> c = LoadCategory(manifest);
    ASSERT_GE(c->ids.size(), 4u);
    IcOptions max_norm;
    max_norm.p = std::numeric_limits<double>::infinity();
    ScoringOptions gdd = Baseline();
    gdd.scorer = ScorerKind::kGdd;
    gdd.gdd.normalization = GddNormalization::kPointSetDiameter;
    for (size_t a = 0; a + 1 < 4; ++a) {
      const int ia = c->ids[a], ib = c->ids[a + 1];
      std::vector<std::unique_ptr<CorrespondenceScorer>> scorers;
      for (const ScoringOptions& o : {Baseline(), Baseline(max_norm), gdd}) {
        scorers.push_back(c->Scorer(ia, ib, o));
      }
      for (const auto& scorer : scorers) {
        RankOptions o;
        o.top_k = 16;
        o.rank_of = c->correct;
        o.method = RankMethod::kExhaustive;
        const RankResult exhaustive = *RankPermutations(*scorer, o);
        o.method = RankMethod::kExact;
        const RankResult exact = *RankPermutations(*scorer, o);
        const std::string what = absl::StrCat(manifest, " ", ia, "->", ib, " ", scorer->name());
        ASSERT_EQ(exact.top.size(), exhaustive.top.size()) << what;
        for (size_t i = 0; i < exact.top.size(); ++i) {
          EXPECT_EQ(exact.top[i].map, exhaustive.top[i].map) << what;
          EXPECT_EQ(exact.top[i].score, exhaustive.top[i].score) << what;
        }
        for (size_t i = 0; i < exact.ranks.size(); ++i) {
          EXPECT_EQ(exact.ranks[i].better, exhaustive.ranks[i].better) << what;
          EXPECT_EQ(exact.ranks[i].tied, exhaustive.ranks[i].tied) << what;
        }
      }
    }
  }
}

}  // namespace
}  // namespace fuzzygeo
