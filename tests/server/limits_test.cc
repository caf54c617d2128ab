// The server's limits, end to end: each refusal is RESOURCE_EXHAUSTED (over a limit) or
// INVALID_ARGUMENT (wrong whatever the limits) and names the limit's flag; requests without a
// deadline stop at --request-time-limit. The real fuzzygeo-server, started with small limits.
#include <grpcpp/grpcpp.h>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "core/mesh/generators.h"
#include "core/io/field_io.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "fuzzygeo/v1/service.grpc.pb.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::string WriteMesh(const Mesh& m, const std::string& name) {
  const std::string path = MakeTempDir("mesh") + "/" + name;
  EXPECT_TRUE(WriteMeshFile(m, path).ok());
  return path;
}

// The CLI's exit code for RESOURCE_EXHAUSTED and other server errors is 1, for
// INVALID_ARGUMENT 2 (client/main.cc).
void ExpectRefused(const CommandResult& r, const std::string& code, const std::string& flag) {
  EXPECT_NE(r.exit_code, 0) << r.out;
  EXPECT_THAT(r.err, AllOf(HasSubstr(code), HasSubstr(flag)));
}

class LimitsTest : public ::testing::Test {
 protected:
  void Start(std::vector<std::string> flags) {
    flags.insert(flags.begin(), {"--store", "memory"});
    server_ = std::make_unique<ServerProcess>(flags);
    ASSERT_TRUE(server_->ok()) << "server did not start; log: " << server_->log_path();
  }
  CommandResult Cli(std::vector<std::string> args) {
    args.insert(args.begin(), {"--server", server_->address()});
    return RunCli(args);
  }
  std::unique_ptr<ServerProcess> server_;
};

TEST_F(LimitsTest, MeshSize) {
  Start({"--max-mesh-bytes", "20000", "--max-mesh-vertices", "100", "--max-mesh-faces", "150"});
  const std::string big = WriteMesh(MakeIcosphere(3), "big.off");  // ~40 kB
  ExpectRefused(Cli({"upload", big}), "RESOURCE_EXHAUSTED", "--max-mesh-bytes");
  const std::string many = WriteMesh(MakeIcosphere(2), "many.off");  // 162 vertices, ~9 kB
  CommandResult v = Cli({"upload", many});
  ExpectRefused(v, "RESOURCE_EXHAUSTED", "--max-mesh-vertices");
  EXPECT_THAT(v.err, HasSubstr("declares 162 vertices, more than the limit of 100"));
  const std::string faces = WriteMesh(MakeGrid(10, 8, 1, 1), "grid.off");  // 99 v, 160 f
  CommandResult f = Cli({"upload", faces});
  ExpectRefused(f, "RESOURCE_EXHAUSTED", "--max-mesh-faces");
  EXPECT_THAT(f.err, HasSubstr("160 triangle faces, more than the limit of 150"));
  EXPECT_EQ(Cli({"upload", WriteMesh(MakeIcosphere(1), "ok.off")}).exit_code, 0);
}

TEST_F(LimitsTest, PointsPerSearchMethod) {
  Start({"--max-exhaustive-points", "5", "--max-exact-points", "6", "--max-ic-points", "7",
         "--max-beam-target-points", "9", "--max-beam-width", "100", "--max-top-k", "3",
         "--max-beam-level-nodes", "50"});
  const std::string s = WriteMesh(MakeIcosphere(2), "s.off");
  auto ids = [](int n) {
    std::string out;
    for (int i = 0; i < n; ++i) absl::StrAppend(&out, i ? "," : "", i);
    return out;
  };
  ExpectRefused(Cli({"rank", s, s, "--src-points", ids(6), "--dst-points", ids(6), "--search",
                     "exhaustive"}),
                "RESOURCE_EXHAUSTED", "exceeds the server's limit of 5 (--max-exhaustive-points)");
  EXPECT_EQ(Cli({"rank", s, s, "--src-points", ids(5), "--dst-points", ids(5), "--search",
                 "exhaustive", "--top", "3"})
                .exit_code,
            0);
  ExpectRefused(Cli({"rank", s, s, "--src-points", ids(7), "--dst-points", ids(7)}),
                "RESOURCE_EXHAUSTED", "m = 7 exceeds the server's limit of 6 (--max-exact-points)");
  ExpectRefused(Cli({"rank", s, s, "--src-points", ids(4), "--dst-points", ids(4), "--top", "4"}),
                "RESOURCE_EXHAUSTED", "top_k = 4 exceeds the server's limit of 3 (--max-top-k)");
  ExpectRefused(Cli({"rank", s, s, "--src-points", ids(4), "--dst-points", ids(4), "--top", "-1"}),
                "INVALID_ARGUMENT", "top_k = -1 must be >= 1");
  ExpectRefused(Cli({"ic", s, "--points", ids(8)}), "RESOURCE_EXHAUSTED",
                "m = 8 exceeds the server's limit of 7 (--max-ic-points)");
  // ICD needs the target's tensor too; GDD does not.
  ExpectRefused(Cli({"beam", s, s, "--src-points", ids(3), "--dst-points", ids(8), "--top", "1"}),
                "RESOURCE_EXHAUSTED", "target.vertex_ids with scorer = ICD: m = 8");
  ExpectRefused(Cli({"beam", s, s, "--scorer", "gdd", "--src-points", ids(3), "--dst-points",
                     ids(10), "--top", "1"}),
                "RESOURCE_EXHAUSTED", "m' = 10 exceeds the server's limit of 9 "
                                      "(--max-beam-target-points)");
  ExpectRefused(Cli({"beam", s, s, "--scorer", "gdd", "--src-points", ids(3), "--dst-points",
                     ids(9), "--top", "1", "--width", "101"}),
                "RESOURCE_EXHAUSTED", "beam_width = 101 exceeds the server's limit of 100 "
                                      "(--max-beam-width)");
  // 9 * 8 = 72 nodes on level 2, unpruned: more than 50.
  ExpectRefused(Cli({"beam", s, s, "--scorer", "gdd", "--src-points", ids(3), "--dst-points",
                     ids(9), "--top", "1", "--prune-from", "3"}),
                "RESOURCE_EXHAUSTED", "(--max-beam-level-nodes)");
  EXPECT_EQ(Cli({"beam", s, s, "--scorer", "gdd", "--src-points", ids(2), "--dst-points",
                 ids(5), "--top", "1"})
                .exit_code,
            0);
}

TEST_F(LimitsTest, SourcesFeaturesAndEigenpairs) {
  Start({"--max-distance-sources", "2", "--max-feature-count", "4", "--max-eigenpairs", "10"});
  const std::string s = WriteMesh(MakeIcosphere(2), "s.off");
  const std::string out = MakeTempDir("o") + "/d.csv";
  ExpectRefused(Cli({"distances", s, "--from", "0,1,2", "--out", out}), "RESOURCE_EXHAUSTED",
                "the number of sources = 3 exceeds the server's limit of 2 "
                "(--max-distance-sources)");
  EXPECT_EQ(Cli({"distances", s, "--from", "0,1", "--out", out}).exit_code, 0);
  ExpectRefused(Cli({"features", s, "--count", "5"}), "RESOURCE_EXHAUSTED",
                "count = 5 exceeds the server's limit of 4 (--max-feature-count)");
  ExpectRefused(Cli({"features", s, "--count", "2", "--eigenpairs", "11"}), "RESOURCE_EXHAUSTED",
                "num_eigenpairs = 11 exceeds the server's limit of 10 (--max-eigenpairs)");
  // --count 0 means the default (8), so the server's check is reached with a negative count.
  ExpectRefused(Cli({"features", s, "--count", "-1"}), "INVALID_ARGUMENT", "count = -1 must be >= 1");
}

// Per-vertex arrays larger than a message arrive in chunks that fit the server's message limit:
// with --max-message-bytes 300000, a 40962-vertex mesh's distance field (328 kB), fuzzy geodesic
// and geometry (1.5 MB) all come through (the upload goes in chunks too).
TEST_F(LimitsTest, ArraysLargerThanAMessageArriveInChunks) {
  Start({"--max-message-bytes", "300000"});
  const Mesh mesh = MakeIcosphere(6);
  const std::string s = WriteMesh(mesh, "s.off");
  const std::string out = MakeTempDir("o");
  ASSERT_EQ(Cli({"distances", s, "--from", "0,5", "--out", out + "/d.npy"}).exit_code, 0);
  absl::StatusOr<std::string> npy = ReadFileBytes(out + "/d.npy");
  ASSERT_TRUE(npy.ok());
  const Eigen::MatrixXd d = *DecodeFieldsNpy(*npy);
  EXPECT_EQ(d.rows(), mesh.num_vertices());
  EXPECT_EQ(d.cols(), 2);
  EXPECT_EQ(d(0, 0), 0.0);
  EXPECT_EQ(d(5, 1), 0.0);
  EXPECT_GT(d(5, 0), 0.0);
  ASSERT_EQ(Cli({"fuzzy", s, "--pair", "0,7", "--out", out + "/f.npy"}).exit_code, 0);
  const Eigen::MatrixXd f = *DecodeFieldsNpy(*ReadFileBytes(out + "/f.npy"));
  EXPECT_EQ(f.rows(), mesh.num_vertices());
  EXPECT_GT(f(0, 0), 0.999);  // an endpoint lies on its own geodesic
  EXPECT_LE(f.maxCoeff(), 1.0);
  // The geometry, downloaded for a picture of the mesh by id, equals the file's.
  CommandResult up = Cli({"upload", s});
  ASSERT_EQ(up.exit_code, 0);
  const std::string id = up.out.substr(0, 64);
  ASSERT_EQ(Cli({"distances", id, "--from", "3", "--out", out + "/d.ply"}).exit_code, 0);
  absl::StatusOr<Mesh> back = ReadMeshFromFile(out + "/d.ply");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->num_vertices(), mesh.num_vertices());
  EXPECT_EQ(back->faces, mesh.faces);
}

TEST_F(LimitsTest, RequestsWithoutADeadlineStopAtTheServersTimeLimit) {
  Start({"--request-time-limit", "1"});
  const std::string s = WriteMesh(MakeIcosphere(3), "s.off");
  ASSERT_EQ(Cli({"upload", s}).exit_code, 0);
  const std::string eleven = "0,1,2,3,4,5,6,7,8,9,10";
  // 11! permutations take far longer than a second; the CLI sets no deadline by default.
  CommandResult slow = Cli({"rank", s, s, "--src-points", eleven, "--dst-points", eleven,
                            "--search", "exhaustive", "--top", "3"});
  EXPECT_EQ(slow.exit_code, 1);
  EXPECT_THAT(slow.err, AllOf(HasSubstr("DEADLINE_EXCEEDED"),
                              HasSubstr("the server's time limit of 1 s per request "
                                        "(--request-time-limit)")));
  // A shorter client deadline is named as such.
  CommandResult client = Cli({"--timeout", "0.5", "rank", s, s, "--src-points", eleven,
                              "--dst-points", eleven, "--search", "exhaustive", "--top", "3"});
  EXPECT_THAT(client.err, HasSubstr("DEADLINE_EXCEEDED"));
  EXPECT_THAT(client.err, ::testing::Not(HasSubstr("--request-time-limit")));
  EXPECT_EQ(Cli({"health"}).exit_code, 0);
}

TEST_F(LimitsTest, AnUploadThatStopsSendingIsCancelledAtTheTimeLimit) {
  Start({"--request-time-limit", "1"});
  auto channel = grpc::CreateChannel(server_->address(), grpc::InsecureChannelCredentials());
  auto stub = v1::FuzzyGeo::NewStub(channel);
  grpc::ClientContext ctx;  // no deadline
  v1::UploadMeshResponse response;
  auto writer = stub->UploadMesh(&ctx, &response);
  v1::UploadMeshRequest header;
  header.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
  ASSERT_TRUE(writer->Write(header));
  v1::UploadMeshRequest chunk;
  chunk.set_chunk("OFF\n3 1 0\n");
  ASSERT_TRUE(writer->Write(chunk));
  // ... and nothing more. Without the watchdog the server thread would wait for ever; it
  // cancels the call a second after the limit, and logs it. Finish only after that line (it
  // would otherwise end the stream and get INVALID_ARGUMENT for the partial mesh).
  const bool cancelled = server_->WaitForLog("cancelled a call still running past its time limit");
  EXPECT_TRUE(cancelled) << "the watchdog did not cancel the call; log:\n" << server_->LogTail();
  if (!cancelled) ctx.TryCancel();  // rather than wait for ever in Finish
  const grpc::Status status = writer->Finish();
  EXPECT_EQ(status.error_code(), grpc::StatusCode::CANCELLED) << status.error_message();
  EXPECT_EQ(Cli({"health"}).exit_code, 0);
  EXPECT_THAT(server_->Log(), HasSubstr("(--request-time-limit)"));
}

// A limit below its minimum stops the server at startup with exit code 2, naming the flag.
TEST(LimitFlagsTest, AnInvalidLimitStopsTheServerAtStartup) {
  ServerProcess server({"--store", "memory", "--max-top-k", "0"});
  server.ExpectExitCode(2);  // checked when `server` goes out of scope
  EXPECT_FALSE(server.ok());
  EXPECT_THAT(server.Log(), HasSubstr("invalid option: --max-top-k = 0 must be >= 1"));
}

}  // namespace
}  // namespace fuzzygeo::testing
