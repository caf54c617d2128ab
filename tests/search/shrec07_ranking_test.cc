// Section 5.1 on the real SHREC'07 meshes with the BIM ground-truth landmarks: the ICD ranking of
// permutations puts the ground truth first, and exact search agrees with exhaustive search.
// Settings as in BASELINES.md: Dijkstra distances, sigma = 10% of the point set's diameter,
// area-weighted 1-norm, ICD over ordered tuples, ties ranked pessimistically.
#include <algorithm>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "core/eval/landmarks.h"
#include "core/geodesic/distance_solver.h"
#include "core/ic/gdd_scorer.h"
#include "core/ic/icd_scorer.h"
#include "core/mesh/mesh_io.h"
#include "core/search/permutation_ranking.h"
#include "core/util/file_util.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

// Just enough JSON for the manifests (data/shrec07/manifests/README.md): the integers of the
// array after "key", split into its inner arrays if it has any. The evaluation code will read
// manifests properly.
std::vector<std::vector<int>> ManifestArrays(const std::string& json, const std::string& key) {
  std::vector<std::vector<int>> out;
  size_t pos = json.find("\"" + key + "\"");
  if (pos == std::string::npos) return out;
  pos = json.find('[', pos);
  int depth = 0;
  std::vector<int> current;
  std::string number;
  for (; pos < json.size(); ++pos) {
    const char c = json[pos];
    if ((c >= '0' && c <= '9') || c == '-') {
      number += c;
      continue;
    }
    if (!number.empty()) {
      int v = 0;
      if (absl::SimpleAtoi(number, &v)) current.push_back(v);
      number.clear();
    }
    if (c == '[') {
      ++depth;
    } else if (c == ']') {
      if (depth == 2 || (depth == 1 && !current.empty())) out.push_back(current);
      current.clear();
      if (--depth == 0) break;
    }
  }
  return out;
}

struct Category {
  std::vector<int> ids;
  std::vector<std::vector<int>> correct;
  std::map<int, PointSetDistances> distances;
  std::map<int, IntersectionConfiguration> ics;
};

// Loads every mesh of a manifest: landmarks -> point set -> Dijkstra distances -> IC.
Category LoadCategory(const std::string& manifest_name) {
  const std::string dir = testing::Shrec07Dir();
  Category c;
  const absl::StatusOr<std::string> json =
      ReadFileBytes(dir + "/manifests/" + manifest_name + ".json");
  EXPECT_TRUE(json.ok()) << json.status();
  if (!json.ok()) return c;
  c.ids = ManifestArrays(*json, "ids").at(0);
  const std::vector<int> rows = ManifestArrays(*json, "points").at(0);
  c.correct = ManifestArrays(*json, "correct");
  for (int id : c.ids) {
    const std::string name = absl::StrCat(id);
    absl::StatusOr<Mesh> mesh = ReadMeshFromFile(dir + "/meshes/" + name + ".off");
    EXPECT_TRUE(mesh.ok()) << mesh.status();
    auto data = *PrepareMesh(*std::move(mesh));
    const auto landmarks = ReadLandmarkVertexIds(dir + "/gt/" + name + ".vts");
    EXPECT_TRUE(landmarks.ok()) << landmarks.status();
    const std::vector<VertexId> points = *SelectLandmarks(*landmarks, rows);
    DistanceOptions o;
    o.method = DistanceMethod::kDijkstra;
    c.distances[id] = *ComputePointSetDistances(**CreateDistanceSolver(data, o), points);
    c.ics[id] = *ComputeIntersectionConfiguration(*data, c.distances[id]);
  }
  return c;
}

TEST(Shrec07RankingTest, OctopusTipsIdentityIsAmongTheFirst16) {
  FUZZYGEO_REQUIRE_SHREC07();
  const Category c = LoadCategory("octopus-tips");
  ASSERT_EQ(c.ids.size(), 19u);
  ASSERT_EQ(c.correct.size(), 16u);
  const std::vector<int>& identity = c.correct[0];
  ASSERT_EQ(identity, (std::vector<int>{0, 1, 2, 3, 4, 5, 6, 7}));
  int pairs = 0, first_correct = 0, all_in_16 = 0, identity_in_16 = 0;
  int64_t worst_identity = 0, nodes = 0;
  std::vector<int64_t> last_correct;
  for (size_t a = 0; a < c.ids.size(); ++a) {
    for (size_t b = a + 1; b < c.ids.size(); ++b) {
      auto scorer = *MakeIcdScorer(c.ics.at(c.ids[a]), c.ics.at(c.ids[b]));
      RankOptions o;
      o.top_k = 16;
      o.rank_of = c.correct;
      const RankResult r = *RankPermutations(*scorer, o);
      nodes += r.nodes;
      const int64_t identity_rank = r.ranks[0].pessimistic_rank();
      identity_in_16 += identity_rank <= 16;
      worst_identity = std::max(worst_identity, identity_rank);
      int64_t last = 0;
      for (const MapRank& rank : r.ranks) last = std::max(last, rank.pessimistic_rank());
      last_correct.push_back(last);
      all_in_16 += last <= 16;
      first_correct += std::find(c.correct.begin(), c.correct.end(), r.top[0].map) !=
                       c.correct.end();
      ++pairs;
    }
  }
  EXPECT_EQ(pairs, 171);
  std::sort(last_correct.begin(), last_correct.end());
  std::printf(
      "octopus-tips, ICD area p=1, Dijkstra: %d pairs; identity in first 16 in %d (worst rank "
      "%lld); first correct %.3f; all 16 correct in first 16 %.3f; rank of last correct median "
      "%lld max %lld; exact-search nodes %lld (%.0f per pair, vs 109600 for the full tree)\n",
      pairs, identity_in_16, static_cast<long long>(worst_identity), first_correct / double(pairs),
      all_in_16 / double(pairs), static_cast<long long>(last_correct[last_correct.size() / 2]),
      static_cast<long long>(last_correct.back()), static_cast<long long>(nodes),
      nodes / double(pairs));
  // BASELINES.md's independent reference with the same choices: 0.982 / 0.205 / 32 / 1385.
  EXPECT_EQ(first_correct, 168);                             // 0.982
  EXPECT_EQ(all_in_16, 35);                                  // 0.205
  EXPECT_EQ(last_correct[last_correct.size() / 2], 32);
  EXPECT_EQ(last_correct.back(), 1385);
  EXPECT_GE(identity_in_16, 146);
}

// Real point sets for m = 5 (human), 6 (hand), 8 (octopus), 9 (ant), both scorers.
TEST(Shrec07RankingTest, ExactEqualsExhaustiveOnRealPairs) {
  FUZZYGEO_REQUIRE_SHREC07();
  for (const char* manifest : {"human-extremities", "hand-tips", "octopus-tips",
                               "ant-extremities"}) {
    const Category c = LoadCategory(manifest);
    ASSERT_GE(c.ids.size(), 4u);
    for (size_t a = 0; a + 1 < 4; ++a) {
      const int ia = c.ids[a], ib = c.ids[a + 1];
      std::vector<std::unique_ptr<CorrespondenceScorer>> scorers;
      scorers.push_back(*MakeIcdScorer(c.ics.at(ia), c.ics.at(ib)));
      GddOptions g;
      g.normalization = GddNormalization::kPointSetDiameter;
      scorers.push_back(*MakeGddScorer(c.distances.at(ia), c.distances.at(ib), g));
      for (const auto& scorer : scorers) {
        RankOptions o;
        o.top_k = 16;
        o.rank_of = c.correct;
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
