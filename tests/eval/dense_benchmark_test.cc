#include "core/eval/dense_benchmark.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

namespace fuzzygeo {
namespace {

// Four landmarks on a path of 6 "vertices" 0..5 at unit spacing (d(u, v) = |u - v|): landmark
// rows 0..3 at vertices 0, 2, 3, 5. Rows 0 and 3 are a symmetric pair (the flip), 1 and 2 too.
BenchmarkMesh PathMesh(double area) {
  BenchmarkMesh m;
  m.landmarks = {0, 2, 3, 5};
  m.landmark_distances.resize(6, 4);
  for (int v = 0; v < 6; ++v) {
    for (int r = 0; r < 4; ++r) m.landmark_distances(v, r) = std::abs(v - m.landmarks[r]);
  }
  m.surface_area = area;
  return m;
}

Manifest TwoPointManifest() {
  Manifest m;
  m.name = "path";
  m.points = {0, 3};
  m.correct = {{1, 0}, {0, 1}};  // the swap listed first: the identity need not be first
  return m;
}

const std::vector<int> kFlip = {3, 2, 1, 0};

TEST(DenseBenchmarkTest, TheIdentityHasNoError) {
  const BenchmarkMesh a = PathMesh(4), b = PathMesh(4);
  PairCorrespondence c{{0, 1, 2, 3, 4, 5}, {0, 5}, {0, 5}, {}};
  absl::StatusOr<PairScore> s = ScorePair(TwoPointManifest(), kFlip, a, b, c);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->dense_plain, (std::vector<double>{0, 0}));
  EXPECT_EQ(s->dense_symmetric, (std::vector<double>{0, 0}));
  EXPECT_EQ(s->landmarks_plain, (std::vector<double>{0, 0, 0, 0}));
  EXPECT_FALSE(s->landmarks_flipped);
  EXPECT_EQ(s->sparse_plain, (std::vector<double>{0, 0}));
  EXPECT_EQ(s->dense_group_element, 1);
}

TEST(DenseBenchmarkTest, AMirroredMapIsRightOnlyWithItsSymmetry) {
  const BenchmarkMesh a = PathMesh(4), b = PathMesh(4);  // sqrt(area) = 2
  // The mirror v -> 5 - v, except vertex 3 (landmark 2) sent one step off its mirror image.
  PairCorrespondence c{{5, 4, 3, 3, 1, 0}, {0, 2}, {5, 4}, {}};
  absl::StatusOr<PairScore> s = ScorePair(TwoPointManifest(), kFlip, a, b, c);
  ASSERT_TRUE(s.ok()) << s.status();
  EXPECT_EQ(s->dense_plain, (std::vector<double>{2.5, 2.5}));
  EXPECT_EQ(s->dense_symmetric, (std::vector<double>{0, 0}));
  EXPECT_EQ(s->dense_group_element, 0);
  EXPECT_EQ(s->landmarks_plain, (std::vector<double>{2.5, 0.5, 0, 2.5}));
  EXPECT_TRUE(s->landmarks_flipped);
  EXPECT_EQ(s->landmarks_symmetric, (std::vector<double>{0, 0, 0.5, 0}));
  // Sparse: vertex 0 is nearest point 0 (row 0), vertex 2 nearest point 0 too (|2-0| < |2-5|).
  // Plain: images 5 and 4 against row 0 (vertex 0): 2.5, 2. Swap: against row 3: 0, 0.5.
  EXPECT_EQ(s->sparse_plain, (std::vector<double>{2.5, 2.0}));
  EXPECT_EQ(s->sparse_symmetric, (std::vector<double>{0.0, 0.5}));
}

TEST(DenseBenchmarkTest, RejectsMismatchedInput) {
  const BenchmarkMesh a = PathMesh(4), b = PathMesh(4);
  PairCorrespondence short_map{{0, 1, 2}, {}, {}, {}};
  EXPECT_THAT(std::string(ScorePair(TwoPointManifest(), kFlip, a, b, short_map).status().message()),
              ::testing::HasSubstr("3 entries for 6 vertices"));
  PairCorrespondence out_of_range{{0, 1, 2, 3, 4, 6}, {}, {}, {}};
  EXPECT_THAT(std::string(ScorePair(TwoPointManifest(), kFlip, a, b, out_of_range).status().message()),
              ::testing::HasSubstr("dense[5] = 6"));
  PairCorrespondence ok{{0, 1, 2, 3, 4, 5}, {}, {}, {}};
  EXPECT_FALSE(ScorePair(TwoPointManifest(), {0, 1}, a, b, ok).ok());
}

TEST(DenseBenchmarkTest, FailedPairsCountAsErrorOneAndAreListed) {
  DenseManifestSummary s;
  s.name = "path";
  const BenchmarkMesh a = PathMesh(4), b = PathMesh(4);
  PairCorrespondence c{{0, 1, 2, 3, 4, 5}, {0, 5}, {0, 5}, {}};
  s.Add(*ScorePair(TwoPointManifest(), kFlip, a, b, c));
  s.Add(FailedPairScore(TwoPointManifest(), 4));
  s.failed_pairs.push_back("1-2: too few features");
  const nlohmann::json j = nlohmann::json::parse(DenseManifestJson(s));
  EXPECT_EQ(j["name"], "path");
  EXPECT_EQ(j["mode"], "automatic");
  EXPECT_EQ(j["pairs"], 2);
  EXPECT_EQ(j["failed_pairs"][0], "1-2: too few features");
  EXPECT_EQ(j["thresholds"], nlohmann::json::parse("[0.05, 0.1, 0.25]"));
  for (const char* figure : {"dense", "dense_landmarks", "sparse"}) {
    EXPECT_EQ(j[figure]["within_plain"], nlohmann::json::parse("[0.5, 0.5, 0.5]")) << figure;
    EXPECT_EQ(j[figure]["within_symmetric"], nlohmann::json::parse("[0.5, 0.5, 0.5]")) << figure;
  }
  const std::string svg = DenseErrorCurvesSvg({s}, "test");
  EXPECT_THAT(svg, ::testing::HasSubstr("<svg"));
  EXPECT_THAT(svg, ::testing::HasSubstr("all landmarks"));
  EXPECT_EQ(s.confidence.Counted(), 0) << "no match carried a confidence";
}

// The calibration of the sparse confidences: on the path with sqrt(area) = 20, sources 0, 1
// and 2 all nearest point 0 (vertex 0), at offsets 0, 0.05 and 0.1; targets 0, 3 and 2 give
// errors 0, 0.15 and 0.1 (the identity is the group element with the smaller mean).
TEST(DenseBenchmarkTest, ConfidencesAreBinnedWithTheirMatchesErrors) {
  const BenchmarkMesh a = PathMesh(400), b = PathMesh(400);
  PairCorrespondence c{{0, 1, 2, 3, 4, 5}, {0, 1, 2}, {0, 3, 2}, {0.995, 0.2, 0.9999}};
  absl::StatusOr<PairScore> score = ScorePair(TwoPointManifest(), kFlip, a, b, c);
  ASSERT_TRUE(score.ok()) << score.status();
  EXPECT_THAT(score->sparse_source_offset,
              ::testing::Pointwise(::testing::DoubleNear(1e-12), {0.0, 0.05, 0.1}));
  EXPECT_THAT(score->sparse_symmetric,
              ::testing::Pointwise(::testing::DoubleNear(1e-12), {0.0, 0.15, 0.1}));
  DenseManifestSummary s;
  s.name = "path";
  s.Add(*score);
  s.Add(FailedPairScore(TwoPointManifest(), 4));  // no confidences: not counted
  // 0.995 (error 0) in [0.99, 0.999), 0.2 (error 0.15) in [0, 0.5); 0.9999 is 0.1 from the
  // manifest point, left out.
  EXPECT_EQ(s.confidence.matches, (std::vector<int>{1, 0, 0, 1, 0}));
  EXPECT_EQ(s.confidence.within, (std::vector<int>{0, 0, 0, 1, 0}));
  EXPECT_EQ(s.confidence.left_out, 1);
  EXPECT_EQ(s.confidence.Counted(), 3);
  EXPECT_DOUBLE_EQ(s.confidence.Fraction(3), 1.0);
  EXPECT_DOUBLE_EQ(s.confidence.Fraction(0), 0.0);
  EXPECT_DOUBLE_EQ(s.confidence.Fraction(1), 0.0);  // empty
}

}  // namespace
}  // namespace fuzzygeo
