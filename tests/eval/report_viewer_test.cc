// The eval report's index.html and viewer pages, on a benchmark folder made of generated meshes:
// one row per (scorer, pair) opening the view of that pair, whose matches are the manifest's
// landmarks (permutation manifests) or the best leaf's images (beam manifests).
#include "core/eval/report_viewer.h"

#include <filesystem>
#include <fstream>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"

namespace fuzzygeo {
namespace {

using ::testing::HasSubstr;

std::string TempDir(const std::string& name) {
  const std::string dir = absl::StrCat(::testing::TempDir(), "/report_viewer_", name, "_",
                                       ::testing::UnitTest::GetInstance()->random_seed());
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir;
}

nlohmann::json PageData(const std::string& page) {
  const std::string open = "<script id=\"fuzzygeo-data\" type=\"application/json\">";
  const size_t begin = page.find(open);
  EXPECT_NE(begin, std::string::npos);
  const size_t end = page.find("</script>", begin);
  return nlohmann::json::parse(page.substr(begin + open.size(), end - begin - open.size()));
}

// Meshes 1, 2, 3 (icospheres of 42 vertices), landmarks: vertex 10 * id + row for rows 0..3.
std::string MakeBenchmarkFolder() {
  const std::string dir = TempDir("shrec07");
  std::filesystem::create_directories(dir + "/meshes");
  std::filesystem::create_directories(dir + "/gt");
  for (int id = 1; id <= 3; ++id) {
    EXPECT_TRUE(WriteMeshFile(MakeIcosphere(1, id), absl::StrCat(dir, "/meshes/", id, ".off")).ok());
    std::ofstream vts(absl::StrCat(dir, "/gt/", id, ".vts"));
    for (int row = 0; row < 4; ++row) vts << id * 10 + row << " 0 0 0\n";
  }
  return dir;
}

Manifest MakeManifest(ManifestTask task) {
  Manifest m;
  m.name = task == ManifestTask::kBeam ? "spheres-beam" : "spheres";
  m.task = task;
  m.mesh_template = "meshes/{id}.off";
  m.landmarks_template = "gt/{id}.vts";
  m.ids = {1, 2, 3};
  m.points = {0, 1};
  if (task == ManifestTask::kBeam) m.target_points = {0, 1, 3};
  m.correct = {{0, 1}, {1, 0}};
  return m;
}

TEST(ReportViewerTest, IndexRowsOpenTheirPairsView) {
  const std::string shrec = MakeBenchmarkFolder();
  std::vector<ManifestResult> results(2);
  results[0].manifest = MakeManifest(ManifestTask::kPermutation);
  PermutationManifestResult perm;
  perm.scorer = "icd";
  perm.pairs = {{1, 2, 1, 2, 2, {1, 2}}, {1, 3, 3, 0, 4, {3, 4}}};
  results[0].permutation = {perm};
  results[1].manifest = MakeManifest(ManifestTask::kBeam);
  BeamManifestResult beam;
  beam.scorer = "gdd";
  BeamPairResult bp;
  bp.a = 2;
  bp.b = 3;
  bp.best_map = {2, 0};  // source point 0 -> target point 2 (row 3), point 1 -> row 0
  bp.points_correct = 1;
  bp.best_score = 0.25;
  beam.pairs = {bp};
  results[1].beam = {beam};
  const std::string out = TempDir("report");
  ASSERT_TRUE(WriteReportViewer(out, results, shrec).ok());

  const std::string index = *ReadFileBytes(out + "/index.html");
  EXPECT_THAT(index, HasSubstr("<a href=\"viewer/spheres.html#view=0\">spheres</a>"));
  EXPECT_THAT(index, HasSubstr("<a href=\"viewer/spheres.html#view=1\">spheres</a>"));
  EXPECT_THAT(index, HasSubstr("<a href=\"viewer/spheres-beam.html#view=0\">spheres-beam</a>"));
  EXPECT_THAT(index, HasSubstr("<td>1 -&gt; 3</td>"));
  EXPECT_EQ(index.find("http://"), std::string::npos);
  EXPECT_EQ(index.find("https://"), std::string::npos);

  const nlohmann::json perm_page = PageData(*ReadFileBytes(out + "/viewer/spheres.html"));
  ASSERT_EQ(perm_page["meshes"].size(), 3u);  // 1, 2, 3, each once
  ASSERT_EQ(perm_page["views"].size(), 2u);
  const nlohmann::json& v1 = perm_page["views"][1];
  EXPECT_EQ(v1["name"], "ICD: 1 -> 3");
  EXPECT_EQ(perm_page["meshes"][v1["source"].get<int>()]["name"], "1");
  EXPECT_EQ(perm_page["meshes"][v1["target"].get<int>()]["name"], "3");
  // Ground-truth points: landmark rows 0 and 1 on both.
  EXPECT_EQ(v1["matches"][0]["source"], 10);
  EXPECT_EQ(v1["matches"][0]["target"], 30);
  EXPECT_EQ(v1["matches"][1]["source"], 11);
  EXPECT_EQ(v1["matches"][1]["target"], 31);
  EXPECT_THAT(v1["caption"].get<std::string>(), HasSubstr("first correct map ranks 3"));

  const nlohmann::json beam_page = PageData(*ReadFileBytes(out + "/viewer/spheres-beam.html"));
  ASSERT_EQ(beam_page["meshes"].size(), 2u);  // only 2 and 3 are in a pair
  const nlohmann::json& bv = beam_page["views"][0];
  EXPECT_EQ(bv["name"], "GDD: 2 -> 3");
  EXPECT_EQ(bv["matches"][0]["source"], 20);
  EXPECT_EQ(bv["matches"][0]["target"], 33);  // target_points[2] = row 3 of mesh 3
  EXPECT_EQ(bv["matches"][1]["source"], 21);
  EXPECT_EQ(bv["matches"][1]["target"], 30);
  EXPECT_THAT(bv["caption"].get<std::string>(), HasSubstr("1 of 2 points correct"));
}

// eval --auto: a view per pair with MatchShapes' sparse matches, a failed pair with its reason.
TEST(ReportViewerTest, AutomaticResultsGetAViewPerPair) {
  const std::string shrec = MakeBenchmarkFolder();
  std::vector<ManifestResult> results(1);
  results[0].manifest = MakeManifest(ManifestTask::kPermutation);
  AutoManifestResult automatic;
  AutoPairResult ok;
  ok.a = 1;
  ok.b = 2;
  ok.sparse_matches = 2;
  ok.sparse_source = {5, 7};
  ok.sparse_target = {9, 3};
  ok.score.dense_symmetric = {0.1, 0.2};
  ok.score.dense_plain = {0.5, 0.7};
  AutoPairResult failed;
  failed.a = 2;
  failed.b = 3;
  failed.failure = "FAILED_PRECONDITION: the target mesh has 2 feature points";
  automatic.pairs = {ok, failed};
  results[0].automatic = automatic;
  const std::string out = TempDir("auto");
  ASSERT_TRUE(WriteReportViewer(out, results, shrec).ok());
  const std::string index = *ReadFileBytes(out + "/index.html");
  EXPECT_THAT(index, HasSubstr("<a href=\"viewer/spheres.html#view=1\">spheres</a>"));
  EXPECT_THAT(index, HasSubstr("<td>AUTO</td>"));
  const nlohmann::json page = PageData(*ReadFileBytes(out + "/viewer/spheres.html"));
  ASSERT_EQ(page["views"].size(), 2u);
  const nlohmann::json& v0 = page["views"][0];
  EXPECT_EQ(v0["name"], "AUTO: 1 -> 2");
  ASSERT_EQ(v0["matches"].size(), 2u);
  EXPECT_EQ(v0["matches"][0]["source"], 5);
  EXPECT_EQ(v0["matches"][0]["target"], 9);
  EXPECT_EQ(v0["matches"][1]["source"], 7);
  EXPECT_EQ(v0["matches"][1]["target"], 3);
  EXPECT_THAT(v0["caption"].get<std::string>(), HasSubstr("0.150 with the group, 0.600 plain"));
  const nlohmann::json& v1 = page["views"][1];
  EXPECT_EQ(v1["matches"].size(), 0u);
  EXPECT_THAT(v1["caption"].get<std::string>(), HasSubstr("failed: FAILED_PRECONDITION"));
}

TEST(ReportViewerTest, AMissingMeshIsAnError) {
  const std::string shrec = MakeBenchmarkFolder();
  std::filesystem::remove(shrec + "/meshes/3.off");
  std::vector<ManifestResult> results(1);
  results[0].manifest = MakeManifest(ManifestTask::kPermutation);
  PermutationManifestResult perm;
  perm.scorer = "icd";
  perm.pairs = {{1, 3, 1, 2, 2, {1, 2}}};
  results[0].permutation = {perm};
  const absl::Status s = WriteReportViewer(TempDir("missing"), results, shrec);
  EXPECT_FALSE(s.ok());
  EXPECT_THAT(s.message(), HasSubstr("3.off"));
}

}  // namespace
}  // namespace fuzzygeo
