// Issue 4's real-data check, with the library defaults (k = 20, t = 1 / lambda_2, no
// separation): the m most persistent HKS maxima against the ground-truth extremities of the
// SHREC'07 meshes, a hit being a feature within 5% of the extremities' geodesic diameter.
// bench/features_shrec07 prints the per-mesh tables behind these counts.
#include <gtest/gtest.h>

#include "core/eval/feature_detection.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

// Meshes of `set` with at least `min_hits` extremities hit.
int MeshesWithHits(const Manifest& manifest, int min_hits) {
  int count = 0;
  for (int id : manifest.ids) {
    absl::StatusOr<DetectionResult> r =
        EvaluateDetection(testing::Shrec07Dir(), manifest, id, {}, {});
    EXPECT_TRUE(r.ok()) << id << ": " << r.status();
    if (r.ok() && r->hits >= min_hits) ++count;
  }
  return count;
}

Manifest Load(const std::string& name) {
  absl::StatusOr<Manifest> m = LoadExtremityManifest(testing::Shrec07Dir(), name);
  EXPECT_TRUE(m.ok()) << m.status();
  return m.ok() ? *m : Manifest{};
}

TEST(FeaturesShrec07Test, OctopusArmTipsOnAtLeast17Of19Meshes) {
  FUZZYGEO_REQUIRE_SHREC07();
  const Manifest octopus = Load("octopus-tips");
  ASSERT_EQ(octopus.ids.size(), 19u);
  ASSERT_EQ(octopus.m(), 8);
  // Issue 4's goal: 7 of 8 tips on 17 of 19 meshes. Measured: 8 of 8 on all 19.
  EXPECT_GE(MeshesWithHits(octopus, 7), 17);
}

TEST(FeaturesShrec07Test, HumanExtremities) {
  FUZZYGEO_REQUIRE_SHREC07();
  // Measured: 4 of 5 on 18 of 20 (16 and 18, which the paper excludes, find 3; 1 and 17 miss
  // a middle finger by 0.1-0.3% of the diameter). Guard with one mesh of slack.
  EXPECT_GE(MeshesWithHits(Load("human-extremities"), 4), 17);
}

TEST(FeaturesShrec07Test, AntExtremities) {
  FUZZYGEO_REQUIRE_SHREC07();
  // Measured: 9 of 9 on all 20.
  EXPECT_GE(MeshesWithHits(Load("ant-extremities"), 9), 19);
}

}  // namespace
}  // namespace fuzzygeo
