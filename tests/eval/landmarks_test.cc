#include "core/eval/landmarks.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

using ::testing::ElementsAre;
using ::testing::HasSubstr;

TEST(LandmarksTest, ParsesVertexIdsAndSkipsBlankLines) {
  const auto ids = ParseLandmarkVertexIds("  1836  0.17 0.11 -0.97\n\n12\t1 2 3\r\n0 0 0 0\n", "x");
  ASSERT_TRUE(ids.ok()) << ids.status();
  EXPECT_THAT(*ids, ElementsAre(1836, 12, 0));
}

TEST(LandmarksTest, NamesTheFileAndLineOfABadLine) {
  EXPECT_THAT(ParseLandmarkVertexIds("1 0 0 0\n2 0 0\n", "a.vts").status().message(),
              HasSubstr("a.vts:2: \"2 0 0\" has 3 fields"));
  EXPECT_THAT(ParseLandmarkVertexIds("-1 0 0 0\n", "a.vts").status().message(),
              HasSubstr("non-negative integer vertex id"));
  EXPECT_THAT(ParseLandmarkVertexIds("1 0 nan 0\n", "a.vts").status().message(),
              HasSubstr("not a finite number: nan"));
  EXPECT_EQ(ReadLandmarkVertexIds("/nonexistent/x.vts").status().code(),
            absl::StatusCode::kNotFound);
}

TEST(LandmarksTest, SelectsManifestRows) {
  EXPECT_THAT(*SelectLandmarks({10, 11, 12, 13}, {3, 0}), ElementsAre(13, 10));
  EXPECT_THAT(SelectLandmarks({10, 11}, {1, 2}).status().message(),
              HasSubstr("rows[1] = 2 is out of range: there are 2 landmarks"));
}

TEST(LandmarksTest, ReadsTheShrecGroundTruth) {
  FUZZYGEO_REQUIRE_SHREC07();
  const auto ids = ReadLandmarkVertexIds(testing::Shrec07Dir() + "/gt/1.vts");
  ASSERT_TRUE(ids.ok()) << ids.status();
  ASSERT_EQ(ids->size(), 36u);  // Human: 36 points per mesh
  EXPECT_EQ((*ids)[0], 1836);
}

}  // namespace
}  // namespace fuzzygeo
