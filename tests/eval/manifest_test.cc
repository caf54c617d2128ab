#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/eval/manifest.h"
#include "tests/test_data.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

constexpr char kGood[] = R"({"name": "t", "task": "permutation", "category": "Toy",
  "mesh": "meshes/{id}.off", "landmarks": "gt/{id}.vts", "ids": [3, 1, 2],
  "points": [4, 5, 6], "correct": [[0, 1, 2], [2, 1, 0]], "pairs": "all-unordered"})";

std::string ErrorOf(const std::string& json) {
  absl::StatusOr<Manifest> m = ParseManifest(json, "x.json");
  EXPECT_FALSE(m.ok());
  return m.ok() ? "" : std::string(m.status().message());
}

TEST(ManifestTest, ParsesPairsAndPaths) {
  absl::StatusOr<Manifest> m = ParseManifest(kGood, "x.json");
  ASSERT_TRUE(m.ok()) << m.status();
  EXPECT_EQ(m->m(), 3);
  EXPECT_EQ(m->Pairs(), (std::vector<std::pair<int, int>>{{1, 2}, {1, 3}, {2, 3}}));
  EXPECT_EQ(m->MeshPath("/d", 12), "/d/meshes/12.off");
  EXPECT_EQ(m->LandmarksPath("/d", 12), "/d/gt/12.vts");
  EXPECT_EQ(m->correct.size(), 2u);
}

TEST(ManifestTest, ErrorsNameTheFieldAndValue) {
  EXPECT_THAT(ErrorOf("{"), HasSubstr("x.json: not valid JSON"));
  EXPECT_THAT(ErrorOf(R"({"name": "t"})"), HasSubstr("missing field 'task'"));
  std::string s = kGood;
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("\"permutation\""), 13, "\"sort\"")),
              HasSubstr("task = 'sort'"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("[3, 1, 2]"), 9, "[3, 1, 1]")),
              HasSubstr("ids[2] = 1 appears twice"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("[2, 1, 0]"), 9, "[2, 2, 0]")),
              HasSubstr("correct[1] maps two points to position 2"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("[2, 1, 0]"), 9, "[2, 1]")),
              HasSubstr("correct[1] must be an array of 3 positions"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("[0, 1, 2]"), 9, "[1, 0, 2]")),
              HasSubstr("the identity map must be one of the correct maps"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("[2, 1, 0]"), 9, "[2, 1, 7]")),
              HasSubstr("correct[1][2] = 7 is not a position in 0..2"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("[4, 5, 6]"), 9, "[4, \"5\", 6]")),
              HasSubstr("points[1] = \"5\" is not an integer"));
  EXPECT_THAT(ErrorOf(std::string(s).replace(s.find("\"permutation\""), 13, "\"beam\"")),
              HasSubstr("missing field 'target_points'"));
}

TEST(ManifestTest, LoadsEveryShippedManifest) {
  FUZZYGEO_REQUIRE_SHREC07();
  const std::string dir = testing::Shrec07Dir() + "/manifests/";
  struct Expect {
    const char* name;
    int pairs, m, k;
  };
  for (const Expect& e : {Expect{"octopus-tips", 171, 8, 16}, Expect{"human-extremities", 190, 5, 2},
                          Expect{"human-extremities-paper", 153, 5, 2},
                          Expect{"ant-extremities", 190, 9, 2}, Expect{"hand-tips", 190, 6, 1},
                          Expect{"armadillo-beam", 190, 10, 2}, Expect{"fourleg-beam", 190, 8, 2}}) {
    absl::StatusOr<Manifest> m = LoadManifest(dir + e.name + ".json");
    ASSERT_TRUE(m.ok()) << m.status();
    EXPECT_EQ(m->name, e.name);
    EXPECT_EQ(static_cast<int>(m->Pairs().size()), e.pairs) << e.name;
    EXPECT_EQ(m->m(), e.m) << e.name;
    EXPECT_EQ(static_cast<int>(m->correct.size()), e.k) << e.name;
  }
  EXPECT_EQ(LoadManifest(dir + "nope.json").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace fuzzygeo
