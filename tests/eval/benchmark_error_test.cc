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

TEST(BenchmarkErrorTest, FractionWithinCountsErrorsAtOrBelowEachThreshold) {
  const std::vector<double> e = {2.0, 0.25, 0.0, 0.3};
  EXPECT_EQ(FractionWithin(e, {0.05, 0.25, 1.0, 2.0}),
            (std::vector<double>{0.25, 0.5, 0.75, 1.0}));
  EXPECT_EQ(FractionWithin({}, {0.1}), (std::vector<double>{0.0}));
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
