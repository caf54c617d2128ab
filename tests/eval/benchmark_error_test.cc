#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/eval/benchmark_error.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

TEST(BenchmarkErrorTest, ParsesPairsOrbitsAndFixedPoints) {
  absl::StatusOr<std::vector<int>> flip = ParseSymmetryFlip("0 1\n2 3 4 5\n\n6\n", 8, "s");
  ASSERT_TRUE(flip.ok()) << flip.status();
  EXPECT_EQ(*flip, (std::vector<int>{1, 0, 5, 4, 3, 2, 6, 7}));
  EXPECT_THAT(std::string(ParseSymmetryFlip("0 9\n", 8, "s").status().message()),
              ::testing::HasSubstr("s: line 1: '9' is not a landmark index in 0..7"));
}

TEST(BenchmarkErrorTest, NearestLandmarkAndTheBetterLabellingPerPair) {
  // Two matches, three landmarks (0 and 1 a symmetric pair, 2 fixed).
  Eigen::MatrixXd da(2, 3), db(2, 3);
  da << 0.1, 2.0, 3.0,   // match 0 is nearest landmark 0 on A
      2.0, 3.0, 0.2;     // match 1 is nearest landmark 2
  db << 4.0, 0.0, 1.0,   // on B, match 0's image sits on landmark 1 (the flip of 0)
      3.0, 3.0, 0.5;
  const MatchErrors e = BenchmarkErrors(da, db, /*area_b=*/4.0, {1, 0, 2});
  EXPECT_EQ(e.plain, (std::vector<double>{2.0, 0.25}));
  EXPECT_EQ(e.symmetric, (std::vector<double>{0.0, 0.25}));
  EXPECT_EQ(FractionWithin(e.plain, {0.05, 0.25, 1.0}), (std::vector<double>{0.0, 0.5, 0.5}));
  EXPECT_EQ(FractionWithin(e.symmetric, {0.05, 0.25}), (std::vector<double>{0.5, 1.0}));
}

TEST(BenchmarkErrorTest, ReadsEveryShippedSymmetryFile) {
  FUZZYGEO_REQUIRE_SHREC07();
  for (auto [category, landmarks] : {std::pair{1, 36}, {5, 21}, {7, 18}, {10, 17}, {15, 28}, {20, 21}}) {
    absl::StatusOr<std::vector<int>> flip = ReadSymmetryFlip(
        testing::Shrec07Dir() + "/gt/" + std::to_string(category) + ".sym.info", landmarks);
    ASSERT_TRUE(flip.ok()) << flip.status();
    for (int k = 0; k < landmarks; ++k) EXPECT_EQ((*flip)[(*flip)[k]], k) << "an involution";
  }
}

}  // namespace
}  // namespace fuzzygeo
