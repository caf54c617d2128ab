// End-to-end tests: the real fuzzygeo-server on 127.0.0.1 port 0 and the real fuzzygeo CLI.
#include <cstdio>
#include <fstream>
#include <limits>
#include <map>
#include <regex>
#include <thread>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "core/io/field_io.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "tests/server/server_process.h"
#include "tests/test_data.h"

namespace fuzzygeo::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string WriteMesh(const Mesh& m, const std::string& name) {
  const std::string path = MakeTempDir("mesh") + "/" + name;
  EXPECT_TRUE(WriteMeshFile(m, path).ok());
  return path;
}

std::string WriteText(const std::string& text, const std::string& name) {
  const std::string path = MakeTempDir("mesh") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// The lines of a server log that contain `text`.
std::vector<std::string> LogLinesWith(const std::string& log, const std::string& text) {
  std::vector<std::string> out;
  for (absl::string_view line : absl::StrSplit(log, '\n')) {
    if (absl::StrContains(line, text)) out.emplace_back(line);
  }
  return out;
}

class IntegrationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    store_ = MakeTempDir("store");
    server_ = std::make_unique<ServerProcess>(std::vector<std::string>{"--store", store_});
    ASSERT_TRUE(server_->ok()) << "server did not start; log: " << server_->log_path();
  }
  CommandResult Cli(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_->address()});
    return RunCli(args);
  }
  std::string store_;
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(IntegrationTest, UploadIsIdempotentAndPersistsAcrossRestart) {
  const Mesh sphere = MakeIcosphere(3);
  const std::string path = WriteMesh(sphere, "sphere.off");
  const std::string id = MeshContentHash(*ReadMeshFromFile(path));
  CommandResult up = Cli({"--json", "upload", path});
  ASSERT_EQ(up.exit_code, 0) << up.err;
  EXPECT_THAT(up.out, HasSubstr("\"id\":\"" + id + "\""));
  EXPECT_THAT(up.out, HasSubstr("\"already_stored\":false"));
  CommandResult again = Cli({"--json", "upload", path});
  EXPECT_THAT(again.out, HasSubstr("\"already_stored\":true"));
  // Restart on the same store: the mesh is still there under the same id.
  ASSERT_EQ(server_->Stop(), 0);
  server_ = std::make_unique<ServerProcess>(std::vector<std::string>{"--store", store_});
  ASSERT_TRUE(server_->ok());
  CommandResult info = Cli({"--json", "info", id});
  ASSERT_EQ(info.exit_code, 0) << info.err;
  EXPECT_THAT(info.out, HasSubstr("\"vertices\":" + std::to_string(sphere.num_vertices())));
  CommandResult list = Cli({"list"});
  EXPECT_THAT(list.out, HasSubstr(id));
  EXPECT_THAT(list.out, HasSubstr("1 meshes"));
}

TEST_F(IntegrationTest, UploadsAMeshLargerThanFourMebibytesInChunks) {
  const std::string path = WriteMesh(MakeIcosphere(7), "big.off");  // 163842 vertices
  ASSERT_GT(ReadFileBytes(path)->size(), 4u << 20);
  CommandResult up = Cli({"--json", "upload", path});
  ASSERT_EQ(up.exit_code, 0) << up.err;
  EXPECT_THAT(up.out, HasSubstr("\"vertices\":163842"));
  EXPECT_THAT(up.out, HasSubstr(MeshContentHash(*ReadMeshFromFile(path))));
}

TEST_F(IntegrationTest, DistancesAndFuzzyGeodesicsEndToEnd) {
  const Mesh sphere = MakeIcosphere(3, 2.0);
  const std::string path = WriteMesh(sphere, "sphere.ply");
  const std::string dir = MakeTempDir("out");
  CommandResult d = Cli({"distances", path, "--from", "0,5", "--method", "dijkstra", "--out",
                         dir + "/d.npy"});
  ASSERT_EQ(d.exit_code, 0) << d.err;
  absl::StatusOr<Eigen::MatrixXd> fields = DecodeFieldsNpy(*ReadFileBytes(dir + "/d.npy"));
  ASSERT_TRUE(fields.ok());
  ASSERT_EQ(fields->rows(), sphere.num_vertices());
  ASSERT_EQ(fields->cols(), 2);
  EXPECT_EQ((*fields)(0, 0), 0.0);
  EXPECT_EQ((*fields)(5, 1), 0.0);
  EXPECT_NEAR((*fields)(5, 0), (*fields)(0, 1), 1e-12);
  // Antipodal-ish distances on a radius-2 sphere are below pi * 2 * 1.1 (Dijkstra overshoot).
  EXPECT_LT(fields->maxCoeff(), 2 * M_PI * 1.1);
  CommandResult csv = Cli({"distances", path, "--from", "3", "--out", dir + "/d.csv"});
  ASSERT_EQ(csv.exit_code, 0) << csv.err;
  EXPECT_EQ(ReadFileBytes(dir + "/d.csv")->substr(0, 4), "d_3\n");
  CommandResult f = Cli({"--json", "fuzzy", path, "--pair", "0,11", "--sigma-fraction", "0.1",
                         "--out", dir + "/f.ply"});
  ASSERT_EQ(f.exit_code, 0) << f.err;
  EXPECT_THAT(f.out, HasSubstr("\"sigma\":"));
  absl::StatusOr<Mesh> ply = ReadMeshFromFile(dir + "/f.ply");
  ASSERT_TRUE(ply.ok()) << ply.status();
  EXPECT_EQ(ply->num_faces(), sphere.num_faces());
  CommandResult sum = Cli({"fuzzy", path, "--sum", "--points", "0,3,7,11", "--out", dir + "/s.npy"});
  ASSERT_EQ(sum.exit_code, 0) << sum.err;
  // Each of the 6 pair fields is <= 1 and equals 1 at its own endpoints.
  const Eigen::MatrixXd s = *DecodeFieldsNpy(*ReadFileBytes(dir + "/s.npy"));
  EXPECT_LE(s.maxCoeff(), 6.0);
  EXPECT_GE(s(0, 0), 3.0 - 1e-6);
}

// --heat-boundary reaches the heat method: on a grid (which has a boundary) the two conditions
// give different fields, each cached under its own key, and a bad name is refused by the CLI.
TEST_F(IntegrationTest, HeatBoundaryConditionEndToEnd) {
  const std::string path = WriteMesh(MakeGrid(20, 20, 1.0, 1.0), "grid.off");
  const std::string dir = MakeTempDir("out");
  const VertexId source = 2 * 21 + 10;  // two rows in from an edge
  Eigen::MatrixXd field[2];
  const char* names[2] = {"averaged", "neumann"};
  for (int i = 0; i < 2; ++i) {
    const std::string out = absl::StrCat(dir, "/", names[i], ".npy");
    CommandResult r = Cli({"distances", path, "--from", std::to_string(source),
                           "--heat-boundary", names[i], "--out", out});
    ASSERT_EQ(r.exit_code, 0) << r.err;
    field[i] = *DecodeFieldsNpy(*ReadFileBytes(out));
    EXPECT_EQ(field[i](source, 0), 0.0);
  }
  EXPECT_GT((field[0] - field[1]).cwiseAbs().maxCoeff(), 1e-3);
  CommandResult bad = Cli({"distances", path, "--from", "0", "--heat-boundary", "dirichlet",
                           "--out", dir + "/x.npy"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, AllOf(HasSubstr("--heat-boundary: "), HasSubstr("'dirichlet'"),
                             HasSubstr("averaged or neumann")));
}

TEST_F(IntegrationTest, ErrorsHaveTheRightCodeAndSayWhy) {
  const std::string garbage = WriteText("this is not a mesh\n", "garbage.off");
  CommandResult g = Cli({"upload", garbage});
  EXPECT_EQ(g.exit_code, 2);
  EXPECT_THAT(g.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(g.err, HasSubstr("expected the OFF keyword"));
  // OFF text declared as STL (wrong format).
  const std::string wrong = WriteText(EncodeMeshOff(MakeIcosphere(1)), "sphere.stl");
  CommandResult w = Cli({"upload", wrong});
  EXPECT_EQ(w.exit_code, 2);
  EXPECT_THAT(w.err, HasSubstr("INVALID_ARGUMENT"));
  EXPECT_THAT(w.err, HasSubstr("STL"));
  CommandResult unknown = Cli({"info", std::string(64, 'a')});
  EXPECT_EQ(unknown.exit_code, 1);
  EXPECT_THAT(unknown.err, HasSubstr("NOT_FOUND"));
  CommandResult bad_id = Cli({"delete", "not-an-id"});
  EXPECT_THAT(bad_id.err, HasSubstr("not a mesh id"));
  const std::string sphere = WriteMesh(MakeIcosphere(2), "s.off");
  CommandResult range = Cli({"distances", sphere, "--from", "0,99999", "--out",
                             MakeTempDir("o") + "/d.csv"});
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_THAT(range.err, HasSubstr("source_vertex_ids[1] = 99999 is out of range"));
  // Points on different connected components.
  Mesh far = MakeIcosphere(1);
  far.vertices.col(0).array() += 5;
  const std::string two = WriteMesh(ConcatenateMeshes({MakeIcosphere(1), far}), "two.off");
  CommandResult comp = Cli({"fuzzy", two, "--pair", "0,50", "--out", MakeTempDir("o") + "/f.csv"});
  EXPECT_EQ(comp.exit_code, 1);
  EXPECT_THAT(comp.err, HasSubstr("FAILED_PRECONDITION"));
  EXPECT_THAT(comp.err, HasSubstr("different connected components"));
  CommandResult method = Cli({"distances", sphere, "--from", "1", "--method", "exact", "--out",
                              MakeTempDir("o") + "/d.csv"});
  EXPECT_EQ(method.exit_code, 2);
  EXPECT_THAT(method.err, HasSubstr("dijkstra, heat, diffusion or biharmonic"));
}

TEST_F(IntegrationTest, HealthAndStats) {
  CommandResult h = Cli({"health"});
  EXPECT_EQ(h.exit_code, 0) << h.err;
  EXPECT_THAT(h.out, HasSubstr("SERVING"));
  CommandResult s = Cli({"--json", "stats"});
  EXPECT_EQ(s.exit_code, 0) << s.err;
  EXPECT_THAT(s.out, HasSubstr("\"cache_budget_bytes\":"));
  EXPECT_THAT(s.out, HasSubstr("\"uptime_seconds\":"));
}

// Two 8-arm stars with the same arm directions and slightly different arm lengths: the
// identity map between their tips is the right correspondence.
struct StarPair {
  std::string a, b;
  std::string a_tips, b_tips;
};

StarPair MakeStarPair() {
  const auto dirs = IcosahedronDirections();
  const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
  const StarShape a = MakeStar(arms, {1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4, 2.6}, 0.45, 3);
  const StarShape b = MakeStar(arms, {1.3, 1.4, 1.7, 1.8, 1.9, 2.3, 2.4, 2.5}, 0.45, 3);
  auto join = [](const std::vector<VertexId>& v) {
    std::string s;
    for (size_t i = 0; i < v.size(); ++i) absl::StrAppend(&s, i ? "," : "", v[i]);
    return s;
  };
  return {WriteMesh(a.mesh, "star_a.off"), WriteMesh(b.mesh, "star_b.off"), join(a.tips),
          join(b.tips)};
}

// {"results": [{"map": [..], "score": x}, ...]} of `rank --json`: score by map ("0,1,2").
std::map<std::string, double> ScoresByMap(const std::string& json) {
  std::map<std::string, double> out;
  static const std::regex kResult("\\{\"map\":\\[([0-9,]*)\\],\"score\":([-+0-9.eE]+)\\}");
  for (auto it = std::sregex_iterator(json.begin(), json.end(), kResult);
       it != std::sregex_iterator(); ++it) {
    out[(*it)[1]] = std::stod((*it)[2]);
  }
  return out;
}

double BestScore(const std::string& json) {
  double best = std::numeric_limits<double>::infinity();
  for (const auto& [map, score] : ScoresByMap(json)) best = std::min(best, score);
  return best;
}

TEST_F(IntegrationTest, IcRankBeamAndFeaturesEndToEnd) {
  const StarPair s = MakeStarPair();
  CommandResult ic = Cli({"--json", "ic", s.a, "--points", s.a_tips});
  ASSERT_EQ(ic.exit_code, 0) << ic.err;
  EXPECT_THAT(ic.out, HasSubstr("\"m\":8,\"num_pairs\":36"));
  CommandResult exact = Cli({"--json", "rank", s.a, s.b, "--src-points", s.a_tips, "--dst-points",
                             s.b_tips, "--top", "5", "--search", "exact", "--rank-of",
                             "0,1,2,3,4,5,6,7"});
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  EXPECT_THAT(exact.out, HasSubstr("{\"results\":[{\"map\":[0,1,2,3,4,5,6,7],\"score\":"));
  EXPECT_THAT(exact.out, HasSubstr("\"ranks\":[{\"rank\":1,"));
  CommandResult exhaustive = Cli({"--json", "rank", s.a, s.b, "--src-points", s.a_tips,
                                  "--dst-points", s.b_tips, "--top", "5", "--search",
                                  "exhaustive", "--rank-of", "0,1,2,3,4,5,6,7"});
  ASSERT_EQ(exhaustive.exit_code, 0) << exhaustive.err;
  // Same maps and scores; only the node counts differ.
  EXPECT_EQ(exact.out.substr(0, exact.out.find("\"nodes\"")),
            exhaustive.out.substr(0, exhaustive.out.find("\"nodes\"")));
  CommandResult gdd = Cli({"--json", "rank", s.a, s.b, "--src-points", s.a_tips, "--dst-points",
                           s.b_tips, "--scorer", "gdd", "--top", "1"});
  ASSERT_EQ(gdd.exit_code, 0) << gdd.err;
  EXPECT_THAT(gdd.out, HasSubstr("\"map\":[0,1,2,3,4,5,6,7]"));
  // Beam search into the same 8 tips, pruned from level 3 to 500 nodes per level: it finds
  // the exact ranking's best map.
  CommandResult beam = Cli({"--json", "beam", s.a, s.b, "--src-points", s.a_tips, "--dst-points",
                            s.b_tips, "--top", "1", "--prune-from", "3", "--width", "500"});
  ASSERT_EQ(beam.exit_code, 0) << beam.err;
  EXPECT_THAT(beam.out, HasSubstr("\"map\":[0,1,2,3,4,5,6,7]"));
  // m < m': six of A's tips into all eight of B's, without pruning.
  std::vector<std::string> tips = absl::StrSplit(s.a_tips, ',');
  tips.resize(6);
  CommandResult partial = Cli({"--json", "beam", s.a, s.b, "--src-points", absl::StrJoin(tips, ","),
                               "--dst-points", s.b_tips, "--top", "2", "--prune-from", "6"});
  ASSERT_EQ(partial.exit_code, 0) << partial.err;
  // 8 * 7 * 6 * 5 * 4 * 3 = 20160 leaves, plus the inner levels.
  EXPECT_THAT(partial.out, ::testing::ContainsRegex("\"nodes\":2[0-9]{4}"));
  EXPECT_EQ(std::count(partial.out.begin(), partial.out.end(), '['), 3) << "two maps";
  CommandResult features = Cli({"--json", "features", s.a, "--count", "8"});
  ASSERT_EQ(features.exit_code, 0) << features.err;
  // The 8 most persistent HKS maxima are the arm tips.
  for (const std::string& tip : std::vector<std::string>(absl::StrSplit(s.a_tips, ','))) {
    EXPECT_THAT(features.out, HasSubstr("\"vertex\":" + tip + ","))
        << tip;
  }
  const std::string dir = MakeTempDir("out");
  CommandResult hks = Cli({"features", s.a, "--count", "3", "--out", dir + "/hks.ply"});
  ASSERT_EQ(hks.exit_code, 0) << hks.err;
  EXPECT_TRUE(ReadMeshFromFile(dir + "/hks.ply").ok());
}

// Beyond the paper: spectral distances and ICD + lambda * HKS through the service.
TEST_F(IntegrationTest, SpectralDistancesAndTheHksTermEndToEnd) {
  const Mesh sphere = MakeIcosphere(3, 2.0);
  const std::string path = WriteMesh(sphere, "sphere.ply");
  const std::string dir = MakeTempDir("out");
  for (const char* method : {"biharmonic", "diffusion"}) {
    CommandResult d = Cli({"distances", path, "--from", "0,5", "--method", method,
                           "--spectral-eigenpairs", "30", "--out", dir + "/d.npy"});
    ASSERT_EQ(d.exit_code, 0) << d.err;
    const Eigen::MatrixXd fields = *DecodeFieldsNpy(*ReadFileBytes(dir + "/d.npy"));
    EXPECT_EQ(fields(0, 0), 0.0) << method;
    EXPECT_EQ(fields(5, 0), fields(0, 1)) << method;  // symmetric, bitwise
    EXPECT_GT(fields.maxCoeff(), 0.0) << method;
  }
  CommandResult bad = Cli({"distances", path, "--from", "0", "--method", "biharmonic",
                           "--spectral-eigenpairs", "1", "--out", dir + "/d.npy"});
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_THAT(bad.err, HasSubstr("distance.spectral_eigenpairs = 1"));

  const StarPair s = MakeStarPair();
  std::vector<std::string> rank = {"--json", "rank", s.a, s.b, "--src-points", s.a_tips,
                                   "--dst-points", s.b_tips, "--top", "3"};
  std::vector<std::string> biharmonic = rank;
  for (const char* a : {"--method", "biharmonic", "--spectral-eigenpairs", "40",
                        "--sigma-fraction", "0.3"}) {
    biharmonic.push_back(a);
  }
  CommandResult b = Cli(biharmonic);
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_THAT(b.out, HasSubstr("\"results\":[{\"map\":["));
  std::vector<std::string> hks = rank;
  for (const char* a : {"--hks-weight", "0.1", "--hks-eigenpairs", "40"}) hks.push_back(a);
  CommandResult exact = Cli(hks);
  ASSERT_EQ(exact.exit_code, 0) << exact.err;
  hks.push_back("--search");
  hks.push_back("exhaustive");
  CommandResult exhaustive = Cli(hks);
  ASSERT_EQ(exhaustive.exit_code, 0) << exhaustive.err;
  EXPECT_EQ(exact.out.substr(0, exact.out.find("\"nodes\"")),
            exhaustive.out.substr(0, exhaustive.out.find("\"nodes\"")));
  // The HKS term adds lambda m^3 sum_i d_HKS(s_i, h(s_i)) >= 0 to each map's ICD, and is
  // positive between two different meshes: every map scores above its plain ICD, so the best
  // score is above plain ICD's best, and the identity (the right map) stays first.
  CommandResult plain = Cli(rank);
  ASSERT_EQ(plain.exit_code, 0) << plain.err;
  const std::map<std::string, double> plain_scores = ScoresByMap(plain.out);
  const std::map<std::string, double> hks_scores = ScoresByMap(exact.out);
  ASSERT_EQ(plain_scores.size(), 3u) << plain.out;
  ASSERT_EQ(hks_scores.size(), 3u) << exact.out;
  EXPECT_THAT(plain.out, HasSubstr("{\"results\":[{\"map\":[0,1,2,3,4,5,6,7],"));
  EXPECT_THAT(exact.out, HasSubstr("{\"results\":[{\"map\":[0,1,2,3,4,5,6,7],"));
  EXPECT_GT(BestScore(exact.out), BestScore(plain.out));
  for (const auto& [map, score] : hks_scores) {
    if (plain_scores.count(map)) {
      EXPECT_GT(score, plain_scores.at(map)) << map;
    }
  }
  std::vector<std::string> gdd = rank;
  for (const char* a : {"--scorer", "gdd", "--hks-weight", "0.1"}) gdd.push_back(a);
  CommandResult refused = Cli(gdd);
  EXPECT_EQ(refused.exit_code, 2);
  EXPECT_THAT(refused.err, HasSubstr("ICD only"));
  CommandResult stats = Cli({"stats"});
  ASSERT_EQ(stats.exit_code, 0) << stats.err;
  EXPECT_THAT(stats.out, HasSubstr("spectrum"));
}

TEST_F(IntegrationTest, SearchLimitsAndDeadlines) {
  const Mesh sphere = MakeIcosphere(3);
  const std::string path = WriteMesh(sphere, "sphere.off");
  const std::string twelve = "0,1,2,3,4,5,6,7,8,9,10,11";
  CommandResult big = Cli({"rank", path, path, "--src-points", twelve, "--dst-points", twelve,
                           "--search", "exhaustive"});
  EXPECT_EQ(big.exit_code, 1);
  EXPECT_THAT(big.err, HasSubstr("RESOURCE_EXHAUSTED"));
  EXPECT_THAT(big.err, HasSubstr("exceeds the server's limit of 11 (--max-exhaustive-points)"));
  CommandResult sizes = Cli({"rank", path, path, "--src-points", "0,1,2", "--dst-points", "0,1"});
  EXPECT_EQ(sizes.exit_code, 2);
  EXPECT_THAT(sizes.err, HasSubstr("target.vertex_ids has 2 points but source.vertex_ids has 3"));
  CommandResult range = Cli({"rank", path, path, "--src-points", "0,1,99999", "--dst-points",
                             "0,1,2"});
  EXPECT_EQ(range.exit_code, 2);
  EXPECT_THAT(range.err, HasSubstr("99999 is out of range"));
  // 11! = 39.9 million permutations take far longer than the 1.5 s deadline. The client gives
  // up at its deadline whatever the server does; what matters is that the server's search
  // stops too, which its request log line says when the call returns (CANCELLED: gRPC cancels
  // the call when the client's deadline passes).
  const std::string eleven = "0,1,2,3,4,5,6,7,8,9,10";
  CommandResult slow = Cli({"--timeout", "1.5", "rank", path, path, "--src-points", eleven,
                            "--dst-points", eleven, "--search", "exhaustive", "--top", "3"});
  EXPECT_EQ(slow.exit_code, 1);
  EXPECT_THAT(slow.err, HasSubstr("DEADLINE_EXCEEDED"));
  EXPECT_TRUE(server_->WaitForLog("exhaustive search stopped after"))
      << "the server's search did not stop at the deadline; log:\n"
      << server_->LogTail();
  EXPECT_THAT(
      LogLinesWith(server_->Log(), "exhaustive search stopped after"),
      ::testing::ElementsAre(::testing::AllOf(
          HasSubstr("RankPermutations mesh="),
          ::testing::AnyOf(HasSubstr(" ms CANCELLED: "), HasSubstr(" ms DEADLINE_EXCEEDED: ")))));
  // The server is still responsive after the stopped search.
  EXPECT_EQ(Cli({"health"}).exit_code, 0);
}

TEST_F(IntegrationTest, SixteenClientsAskingForOneIcComputeItOnce) {
  const StarPair s = MakeStarPair();
  ASSERT_EQ(Cli({"upload", s.a}).exit_code, 0);
  std::vector<std::thread> clients;
  std::vector<int> codes(16, -1);
  for (int i = 0; i < 16; ++i) {
    clients.emplace_back([&, i] {
      codes[i] = Cli({"ic", s.a, "--points", s.a_tips, "--method", "dijkstra"}).exit_code;
    });
  }
  for (auto& t : clients) t.join();
  for (int c : codes) EXPECT_EQ(c, 0);
  CommandResult stats = Cli({"--json", "stats"});
  EXPECT_THAT(stats.out, HasSubstr("{\"kind\":\"ic\",\"entries\":1,"));
  EXPECT_THAT(stats.out, ::testing::ContainsRegex("\"kind\":\"ic\",\"entries\":1,\"bytes\":[0-9]+,"
                                                  "\"hits\":[0-9]+,\"misses\":1,"));
}

TEST_F(IntegrationTest, EvalRunsAManifestThroughTheServer) {
  FUZZYGEO_REQUIRE_SHREC07();
  const std::string report = MakeTempDir("report");
  CommandResult e = Cli({"--json", "eval", "human-extremities-paper", "--data", DataRoot(),
                         "--max-pairs", "6", "--scorer", "icd,gdd", "--preset", "paper",
                         "--report", report});
  ASSERT_EQ(e.exit_code, 0) << e.err;
  EXPECT_THAT(e.out, HasSubstr("\"manifests\":[{\"name\":\"human-extremities-paper\",\"scorer\":\"icd\""));
  EXPECT_THAT(e.out, ::testing::ContainsRegex("\"pairs\":\\[\\{\"a\":1,\"b\":2,\"first_correct\":[0-9]+,"
                                              "\"correct_in_top_k\":[0-2],\"all_correct\":[0-9]+\\}"));
  EXPECT_THAT(e.out, HasSubstr("\"summary\":{\"pairs\":6,\"k\":2,"));
  EXPECT_TRUE(ReadFileBytes(report + "/summary.md").ok());
  EXPECT_TRUE(ReadFileBytes(report + "/human-extremities-paper-icd.json").ok());
  EXPECT_THAT(*ReadFileBytes(report + "/human-extremities-paper-figure5.svg"), HasSubstr("<svg"));
  // The automatic mode on real meshes: MatchShapes per pair, the benchmark protocol's figures
  // (tests/server/match_shapes_test.cc checks their values on generated meshes).
  CommandResult automatic = Cli({"--json", "eval", "human-extremities-paper", "--data",
                                 DataRoot(), "--max-pairs", "2", "--auto"});
  ASSERT_EQ(automatic.exit_code, 0) << automatic.err;
  EXPECT_THAT(automatic.out, HasSubstr("{\"name\":\"human-extremities-paper\",\"mode\":"
                                       "\"automatic\",\"pairs\":2,\"failed_pairs\":["));
  EXPECT_THAT(automatic.out, HasSubstr("\"thresholds\":[0.05,0.1,0.25],\"dense\":{"
                                       "\"within_plain\":["));
  CommandResult missing = Cli({"eval", "no-such-manifest", "--data", DataRoot()});
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_THAT(missing.err, HasSubstr("no-such-manifest.json"));
}

// The time of a server log line ("2024-05-01T12:00:00.123 info ..."), in seconds of the day.
double LogLineSeconds(const std::string& line) {
  int h = 0, m = 0;
  double sec = 0;
  EXPECT_EQ(std::sscanf(line.c_str(), "%*d-%*d-%*dT%d:%d:%lf", &h, &m, &sec), 3) << line;
  return h * 3600.0 + m * 60.0 + sec;
}

// Seconds from log line `a` to log line `b` (across midnight too).
double LogSecondsBetween(const std::string& a, const std::string& b) {
  const double d = LogLineSeconds(b) - LogLineSeconds(a);
  return d < 0 ? d + 86400 : d;
}

// SIGTERM while an exhaustive search runs: the server lets the call run for the grace period,
// then cancels it; the search notices and the server exits cleanly (ServerProcess::Stop checks
// the exit code). Ordered by events, not by sleeps: the search is running once its IC is in
// the cache (it starts right after), and the server's log must show the call cancelled at least
// the grace period after the shutdown began, and before the server stopped.
TEST(IntegrationShutdownTest, SigtermCancelsInFlightSearchesAfterTheGracePeriod) {
  ServerProcess server({"--store", "memory", "--grace-seconds", "1"});
  ASSERT_TRUE(server.ok());
  const std::string path = WriteMesh(MakeIcosphere(3), "sphere.off");
  const std::string eleven = "0,1,2,3,4,5,6,7,8,9,10";
  CommandResult slow;
  std::thread client([&] {
    slow = RunCli({"--server", server.address(), "rank", path, path, "--src-points", eleven,
                   "--dst-points", eleven, "--search", "exhaustive"});
  });
  bool searching = false;
  for (const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(120);
       !searching && std::chrono::steady_clock::now() < until;) {
    const CommandResult stats = RunCli({"--server", server.address(), "--json", "stats"});
    searching = absl::StrContains(stats.out, "{\"kind\":\"ic\",\"entries\":1,");
    if (!searching) std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  EXPECT_TRUE(searching) << "the search never got past its IC; log:\n" << server.LogTail();
  const int status = server.Stop();
  client.join();
  EXPECT_EQ(status, 0) << "a clean exit after SIGTERM";
  EXPECT_NE(slow.exit_code, 0);
  EXPECT_THAT(slow.err, ::testing::AnyOf(HasSubstr("CANCELLED"), HasSubstr("UNAVAILABLE")));
  const std::string log = server.Log();
  const std::vector<std::string> shutdown = LogLinesWith(log, "shutting down (grace 1 s)");
  const std::vector<std::string> search = LogLinesWith(log, "RankPermutations mesh=");
  const std::vector<std::string> stopped = LogLinesWith(log, "fuzzygeo-server stopped");
  ASSERT_EQ(shutdown.size(), 1u) << log;
  ASSERT_EQ(search.size(), 1u) << log;
  ASSERT_EQ(stopped.size(), 1u) << log;
  EXPECT_THAT(search[0], HasSubstr(" ms CANCELLED")) << "the search was cancelled, not finished";
  EXPECT_LT(log.find(shutdown[0]), log.find(search[0]));
  EXPECT_LT(log.find(search[0]), log.find(stopped[0]));
  // A lower bound, which no slowness can break: the call ran for the whole grace period.
  EXPECT_GE(LogSecondsBetween(shutdown[0], search[0]), 1.0 - 1e-3) << log;
}

TEST(IntegrationCacheTest, CacheStaysWithinItsBudgetAcrossManyMeshes) {
  const int64_t budget = 3 << 19;  // 1.5 MiB: about 6 meshes with their solvers
  ServerProcess server({"--store", "memory", "--cache-bytes", std::to_string(budget)});
  ASSERT_TRUE(server.ok());
  for (int i = 0; i < 12; ++i) {
    Mesh m = MakeIcosphere(3, 1.0 + i);  // distinct meshes, ~650 vertices each
    const std::string path = WriteMesh(m, absl::StrCat("m", i, ".off"));
    CommandResult d = RunCli({"--server", server.address(), "distances", path, "--from", "0",
                              "--out", MakeTempDir("o") + "/d.csv"});
    ASSERT_EQ(d.exit_code, 0) << d.err;
    CommandResult s = RunCli({"--server", server.address(), "--json", "stats"});
    const size_t at = s.out.find("\"cache_bytes\":");
    ASSERT_NE(at, std::string::npos);
    EXPECT_LE(std::stoll(s.out.substr(at + 14)), budget) << s.out;
  }
  CommandResult s = RunCli({"--server", server.address(), "--json", "stats"});
  EXPECT_THAT(s.out, ::testing::ContainsRegex("\"evictions\":[1-9]"));
}

}  // namespace
}  // namespace fuzzygeo::testing
