// Issue 4's real-data check, with the library defaults (k = 20, t = 1 / lambda_2, no
// separation): the m most persistent HKS maxima against the ground-truth extremities of the
// SHREC'07 meshes, a hit being a feature within 5% of the extremities' geodesic diameter.
// bench/features_shrec07 prints the per-mesh tables behind these counts.
#include <gtest/gtest.h>

#include "bench/feature_eval.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

// Meshes of `set` with at least `min_hits` extremities hit.
int MeshesWithHits(const bench::ExtremitySet& set, int min_hits) {
  int count = 0;
  for (int id : set.ids) {
    absl::StatusOr<bench::DetectionResult> r =
        bench::EvaluateDetection(testing::Shrec07Dir(), set, id, {}, {});
    EXPECT_TRUE(r.ok()) << id << ": " << r.status();
    if (r.ok() && r->hits >= min_hits) ++count;
  }
  return count;
}

bench::ExtremitySet Set(const std::string& name) {
  for (const bench::ExtremitySet& s : bench::ShrecExtremitySets()) {
    if (s.name == name) return s;
  }
  ADD_FAILURE() << name;
  return {};
}

TEST(FeaturesShrec07Test, OctopusArmTipsOnAtLeast17Of19Meshes) {
  FUZZYGEO_REQUIRE_SHREC07();
  const bench::ExtremitySet set = Set("Octopus");
  ASSERT_EQ(set.ids.size(), 19u);
  // Issue 4's goal: 7 of 8 tips on 17 of 19 meshes. Measured: 8 of 8 on all 19.
  EXPECT_GE(MeshesWithHits(set, 7), 17);
}

TEST(FeaturesShrec07Test, HumanExtremities) {
  FUZZYGEO_REQUIRE_SHREC07();
  // Measured: 4 of 5 on 18 of 20 (16 and 18, which the paper excludes, find 3; 1 and 17 miss
  // a middle finger by 0.1-0.3% of the diameter). Guard with one mesh of slack.
  EXPECT_GE(MeshesWithHits(Set("Human"), 4), 17);
}

TEST(FeaturesShrec07Test, AntExtremities) {
  FUZZYGEO_REQUIRE_SHREC07();
  // Measured: 9 of 9 on all 20.
  EXPECT_GE(MeshesWithHits(Set("Ant"), 9), 19);
}

}  // namespace
}  // namespace fuzzygeo
