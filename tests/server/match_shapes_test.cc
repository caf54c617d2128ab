// MatchShapes through a real server process and the real CLI (`fuzzygeo match`): a six-arm
// star against a rigidly moved, re-indexed copy of itself, whose correspondence is known
// exactly (vertex v is vertex perm[v] of the copy). Every server's exit status is checked by
// ServerProcess.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cstdint>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/io/field_io.h"
#include "core/io/vertex_painting.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "tests/eval/generated_benchmark.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

using ::testing::HasSubstr;

// The vertex colours of a PLY written by EncodeFieldPly (core/io/field_io.h): binary little
// endian, per vertex float x, y, z, double value, uchar red, green, blue.
struct PlyColors {
  int vertices = 0, faces = 0;
  std::vector<std::array<uint8_t, 3>> rgb;
};
PlyColors ReadPlyColors(const std::string& ply) {
  PlyColors out;
  const size_t header_end = ply.find("end_header\n");
  EXPECT_NE(header_end, std::string::npos);
  if (header_end == std::string::npos) return out;
  const std::string header = ply.substr(0, header_end);
  EXPECT_THAT(header, HasSubstr("format binary_little_endian 1.0"));
  EXPECT_THAT(header, HasSubstr("property double value\nproperty uchar red\nproperty uchar "
                                "green\nproperty uchar blue\nelement face"));
  out.vertices = std::stoi(header.substr(header.find("element vertex ") + 15));
  out.faces = std::stoi(header.substr(header.find("element face ") + 13));
  constexpr size_t kRecord = 3 * 4 + 8 + 3;
  const size_t body = header_end + 11;
  EXPECT_EQ(ply.size(), body + kRecord * out.vertices + 13 * static_cast<size_t>(out.faces));
  if (ply.size() < body + kRecord * out.vertices) return out;
  for (int v = 0; v < out.vertices; ++v) {
    const char* c = ply.data() + body + kRecord * v + 20;
    out.rgb.push_back({static_cast<uint8_t>(c[0]), static_cast<uint8_t>(c[1]),
                       static_cast<uint8_t>(c[2])});
  }
  return out;
}

std::string WriteMesh(const Mesh& m, const std::string& name) {
  const std::string path = MakeTempDir("mesh") + "/" + name;
  EXPECT_TRUE(WriteMeshFile(m, path).ok());
  return path;
}

TEST(MatchShapesServerTest, TheCliRecoversARigidlyMovedReindexedStar) {
  const StarShape star = MakeTestStar();
  std::vector<VertexId> perm;
  const std::string a = WriteMesh(star.mesh, "star.off");
  const std::string b = WriteMesh(MovedAndReindexed(star.mesh, &perm), "moved.off");
  const std::string out = MakeTempDir("out") + "/dense.npy";

  ServerProcess server({"--store", MakeTempDir("store")});
  ASSERT_TRUE(server.ok()) << "server did not start; log: " << server.log_path();
  const CommandResult r =
      RunCli({"--server", server.address(), "--json", "match", a, b, "--dense", out});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  // The six tips are the most persistent features (the default HKS scale adds maxima on the
  // bare body between the arms), and every feature goes to its own image.
  ASSERT_GE(j["matches"].size(), 6u) << r.out;
  ASSERT_EQ(j["matches"].size(), j["source_features"].get<size_t>()) << r.out;
  std::vector<VertexId> sources;
  for (const auto& m : j["matches"]) {
    const int s = m["source"], t = m["target"];
    sources.push_back(s);
    EXPECT_EQ(t, perm[s]) << "source " << s;
    EXPECT_GE(m["confidence"].get<double>(), 0.0);
    EXPECT_LE(m["confidence"].get<double>(), 1.0);  // 1 when the score is 0 (a rigid copy)
  }
  sources.resize(6);
  EXPECT_THAT(sources, ::testing::UnorderedElementsAreArray(star.tips));
  EXPECT_GT(j["timings"]["total"].get<double>(), 0.0);
  EXPECT_GT(j["cache"]["misses"].get<int>(), 0);  // nothing was cached before

  // The dense map is the permutation.
  absl::StatusOr<std::string> bytes = ReadFileBytes(out);
  ASSERT_TRUE(bytes.ok()) << bytes.status();
  absl::StatusOr<Eigen::MatrixXd> dense = DecodeFieldsNpy(*bytes);
  ASSERT_TRUE(dense.ok()) << dense.status();
  ASSERT_EQ(dense->rows(), star.mesh.num_vertices());
  ASSERT_EQ(dense->cols(), 2);
  int exact = 0;
  for (int v = 0; v < star.mesh.num_vertices(); ++v) exact += (*dense)(v, 0) == perm[v];
  EXPECT_GE(exact, 0.99 * star.mesh.num_vertices());

  // Again: every per-mesh stage now comes from the server's cache, with the same answer.
  const CommandResult again = RunCli({"--server", server.address(), "--json", "match", a, b});
  ASSERT_EQ(again.exit_code, 0) << again.err;
  const nlohmann::json k = nlohmann::json::parse(again.out);
  EXPECT_EQ(k["cache"]["misses"].get<int>(), 0) << again.out;
  EXPECT_EQ(k["matches"], j["matches"]);
  // The text form names the stages.
  const CommandResult text = RunCli({"--server", server.address(), "match", a, b});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out,
              HasSubstr(absl::StrCat(j["matches"].size(), " source features")));
  EXPECT_THAT(text.out, HasSubstr("seconds: spectrum"));

  // The viewer page: its embedded data holds the matches, each feature to its image, and
  // the dense map (base64 int32 per source vertex).
  const std::string page_path = MakeTempDir("page") + "/match.html";
  const CommandResult html =
      RunCli({"--server", server.address(), "match", a, b, "--html", page_path});
  ASSERT_EQ(html.exit_code, 0) << html.err;
  EXPECT_THAT(html.out, HasSubstr("wrote " + page_path));
  absl::StatusOr<std::string> page = ReadFileBytes(page_path);
  ASSERT_TRUE(page.ok()) << page.status();
  const std::string open = R"(type="application/json">)";
  const size_t begin = page->find(open);
  ASSERT_NE(begin, std::string::npos);
  const size_t end = page->find("</script>", begin);
  const nlohmann::json data =
      nlohmann::json::parse(page->substr(begin + open.size(), end - begin - open.size()));
  ASSERT_EQ(data["views"].size(), 1u);
  const nlohmann::json& view = data["views"][0];
  ASSERT_EQ(view["matches"].size(), j["matches"].size());
  for (const auto& m : view["matches"]) {
    const int s = m["source"], t = m["target"];
    EXPECT_EQ(t, perm[s]) << "source " << s;
  }
  // 4 base64 characters per 3 bytes, 4 bytes per source vertex.
  EXPECT_EQ(view["dense"].get<std::string>().size(),
            4 * ((4 * static_cast<size_t>(star.mesh.num_vertices()) + 2) / 3));

  // The picture: both meshes in one PLY (the source's vertices, then the target's), each match
  // painted in its palette colour on both sides, and the rest of the target coloured by the
  // source's colours carried over by the dense map (the permutation).
  const std::string ply_path = MakeTempDir("picture") + "/match.ply";
  const CommandResult pic =
      RunCli({"--server", server.address(), "--json", "match", a, b, "--picture", ply_path});
  ASSERT_EQ(pic.exit_code, 0) << pic.err;
  const nlohmann::json p = nlohmann::json::parse(pic.out);
  EXPECT_EQ(p["picture"], ply_path);
  ASSERT_EQ(p["matches"], j["matches"]);
  absl::StatusOr<std::string> ply = ReadFileBytes(ply_path);
  ASSERT_TRUE(ply.ok()) << ply.status();
  const PlyColors colors = ReadPlyColors(*ply);
  const int n = star.mesh.num_vertices();
  ASSERT_EQ(colors.vertices, 2 * n);
  ASSERT_EQ(colors.faces, 2 * star.mesh.num_faces());
  std::set<std::array<uint8_t, 3>> marks;
  for (size_t i = 0; i < j["matches"].size(); ++i) {
    const int s = j["matches"][i]["source"], t = j["matches"][i]["target"];
    const Eigen::Matrix<uint8_t, 1, 3> c = PaletteColor(static_cast<int>(i));
    const std::array<uint8_t, 3> mark = {c[0], c[1], c[2]};
    marks.insert(mark);
    EXPECT_EQ(colors.rgb[s], mark) << "match " << i << " on the source";
    EXPECT_EQ(colors.rgb[n + t], mark) << "match " << i << " on the target";
  }
  // Away from the marks each target vertex wears the colour of its preimage.
  int carried = 0, unmarked = 0;
  for (int v = 0; v < n; ++v) {
    if (marks.count(colors.rgb[v]) > 0 || marks.count(colors.rgb[n + perm[v]]) > 0) continue;
    ++unmarked;
    carried += colors.rgb[n + perm[v]] == colors.rgb[v];
  }
  EXPECT_GT(unmarked, n / 2);
  EXPECT_GE(carried, 0.99 * unmarked);
}

// The sparse proxy on request (--sparse-proxy-above / --sparse-proxy-vertices, proto
// sparse_proxy_*): the star matched on proxies of a quarter of its vertices, the matches lifted
// back to full vertices each within a proxy cell of the exact image; bad sizes are refused
// before anything is computed, naming the field.
TEST(MatchShapesServerTest, TheSparseStageRunsOnAProxyOnRequest) {
  const StarShape star = MakeTestStar();
  std::vector<VertexId> perm;
  const Mesh moved = MovedAndReindexed(star.mesh, &perm);
  const std::string a = WriteMesh(star.mesh, "star.off");
  const std::string b = WriteMesh(moved, "moved.off");
  const int n = star.mesh.num_vertices();
  const std::string above = std::to_string(n / 2), proxy = std::to_string(std::max(1000, n / 4));
  ASSERT_LT(std::max(1000, n / 4), n / 2) << "the star is too small for this test";
  ServerProcess server({"--store", MakeTempDir("store")});
  ASSERT_TRUE(server.ok()) << server.log_path();
  const CommandResult r = RunCli({"--server", server.address(), "--json", "match", a, b,
                                  "--sparse-proxy-above", above, "--sparse-proxy-vertices", proxy});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  EXPECT_GT(j["timings"]["proxy"].get<double>(), 0.0) << r.out;
  ASSERT_GE(j["matches"].size(), 6u) << r.out;  // the tips and maxima on the bare body
  for (const auto& m : j["matches"]) {
    const int s = m["source"], t = m["target"];
    ASSERT_GE(t, 0);
    ASSERT_LT(t, moved.num_vertices());
    EXPECT_LT((moved.vertices.row(t) - moved.vertices.row(perm[s])).norm(), 0.25)
        << "source " << s << " -> " << t << ", exactly " << perm[s];
  }
  // Unchanged by default: this star is far below 60000 vertices, matched in full.
  const CommandResult full = RunCli({"--server", server.address(), "--json", "match", a, b});
  ASSERT_EQ(full.exit_code, 0) << full.err;
  EXPECT_EQ(nlohmann::json::parse(full.out)["timings"]["proxy"].get<double>(), 0.0);

  const CommandResult bad = RunCli({"--server", server.address(), "match", a, b,
                                    "--sparse-proxy-above", "3000", "--sparse-proxy-vertices",
                                    "5000"});
  EXPECT_NE(bad.exit_code, 0);
  EXPECT_THAT(bad.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(bad.err,
              HasSubstr("sparse_proxy_vertices = 5000 must be below sparse_proxy_above_vertices = "
                        "3000"));
  const CommandResult tiny = RunCli({"--server", server.address(), "match", a, b,
                                     "--sparse-proxy-vertices", "10"});
  EXPECT_THAT(tiny.err, HasSubstr("sparse_proxy_vertices = 10 must be >= 1000"));
}

TEST(MatchShapesServerTest, TooFewFeaturesIsAFailedPreconditionWithTheCount) {
  const std::string a = WriteMesh(MakeEllipsoid(3, 3.0, 1.0, 0.8), "ellipsoid.off");
  ServerProcess server({"--store", MakeTempDir("store")});
  ASSERT_TRUE(server.ok());
  const CommandResult r = RunCli({"--server", server.address(), "match", a, a});
  EXPECT_NE(r.exit_code, 0);
  EXPECT_THAT(r.err, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(r.err, HasSubstr("2 feature points"));
}

// `fuzzygeo eval --auto` through the server on a generated manifest (tests/eval/
// generated_benchmark.h): pair 1-2 (the star and its moved, re-indexed copy) scores 0, pairs
// 1-3 and 2-3 (an ellipsoid, too few features) fail, count with error 1 and are listed.
TEST(MatchShapesServerTest, EvalAutoScoresEveryPairOfAGeneratedManifest) {
  absl::StatusOr<GeneratedBenchmark> g = WriteGeneratedBenchmark(MakeTempDir("bench"));
  ASSERT_TRUE(g.ok()) << g.status();
  ServerProcess server({"--store", "memory"});
  ASSERT_TRUE(server.ok()) << "server did not start; log: " << server.log_path();
  const std::string report = MakeTempDir("report");
  const CommandResult r = RunCli({"--server", server.address(), "--json", "eval", g->manifest,
                                  "--data", g->root, "--auto", "--jobs", "2", "--report", report});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const nlohmann::json j = nlohmann::json::parse(r.out);
  ASSERT_EQ(j["manifests"].size(), 1u) << r.out;
  const nlohmann::json& m = j["manifests"][0];
  EXPECT_EQ(m["name"], "stars");
  EXPECT_EQ(m["mode"], "automatic");
  EXPECT_EQ(m["pairs"], 3);
  ASSERT_EQ(m["failed_pairs"].size(), 2u) << r.out;
  EXPECT_THAT(m["failed_pairs"][0].get<std::string>(),
              ::testing::StartsWith("1-3: FAILED_PRECONDITION: "));
  EXPECT_THAT(m["failed_pairs"][1].get<std::string>(),
              ::testing::StartsWith("2-3: FAILED_PRECONDITION: "));
  // The dense map of 1 -> 2 is exact: one pair of three within every threshold.
  for (const char* figure : {"dense", "dense_landmarks"}) {
    for (const char* kind : {"within_plain", "within_symmetric"}) {
      ASSERT_EQ(m[figure][kind].size(), 3u) << r.out;
      for (double f : m[figure][kind]) EXPECT_DOUBLE_EQ(f, 1.0 / 3) << figure << " " << kind;
    }
  }
  // The sparse figure pools the matches: 1 -> 2's k (its six tips, exact, and the maxima on
  // the bare body, which are no landmark and score the distance to the nearest one's image)
  // and six at error 1 for each failed pair.
  const nlohmann::json per_pair =
      nlohmann::json::parse(*ReadFileBytes(report + "/stars-auto.json"));
  const int k = per_pair["pairs"][0]["sparse_matches"];
  ASSERT_GE(k, 6);
  for (const char* kind : {"within_plain", "within_symmetric"}) {
    ASSERT_EQ(m["sparse"][kind].size(), 3u) << r.out;
    for (double f : m["sparse"][kind]) EXPECT_DOUBLE_EQ(f, 6.0 / (k + 12)) << kind;
  }
  EXPECT_GT(m["seconds_per_pair"].get<double>(), 0.0);
  EXPECT_THAT(*ReadFileBytes(report + "/auto-error-curves.svg"), HasSubstr("<svg"));
  EXPECT_THAT(*ReadFileBytes(report + "/summary.md"), HasSubstr("| stars | 3 | 2 |"));

  // The table, answered from the server's cache.
  const CommandResult text = RunCli({"--server", server.address(), "eval", g->manifest,
                                     "--data", g->root, "--auto"});
  ASSERT_EQ(text.exit_code, 0) << text.err;
  EXPECT_THAT(text.out, HasSubstr("0.333 / 0.333 / 0.333"));
  EXPECT_THAT(text.out, HasSubstr("failed: stars 1-3: FAILED_PRECONDITION"));
}

}  // namespace
}  // namespace fuzzygeo::testing
