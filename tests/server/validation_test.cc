// Bad input is refused before any computation (issue 16 item 5), end to end on the real
// server: duplicate point ids, a sigma that is not positive, an upload whose header.total_bytes
// disagrees with the bytes sent. Each answer is INVALID_ARGUMENT naming the proto field path
// and the value; the server's statistics show that nothing was computed for it.
#include <grpcpp/grpcpp.h>

#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "client/client.h"
#include "core/mesh/generators.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

using ::testing::HasSubstr;
using client::FuzzyGeoClient;
namespace v1 = client::v1;

// Computations started (cache misses) of every kind but the mesh itself.
int64_t Computations(FuzzyGeoClient& c) {
  absl::StatusOr<v1::GetServerStatsResponse> s = c.GetServerStats();
  EXPECT_TRUE(s.ok()) << s.status();
  int64_t n = 0;
  if (s.ok()) {
    for (const v1::CacheKindStats& k : s->cache()) {
      if (k.kind() != "mesh") n += k.misses();
    }
  }
  return n;
}

class ValidationTest : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(server_.ok()) << server_.log_path();
    absl::StatusOr<v1::UploadMeshResponse> a = client_.UploadMesh(MakeIcosphere(2), "a");
    absl::StatusOr<v1::UploadMeshResponse> b = client_.UploadMesh(MakeTorus(1, 0.4, 16, 12), "b");
    ASSERT_TRUE(a.ok() && b.ok());
    a_ = a->mesh().mesh_id();
    b_ = b->mesh().mesh_id();
  }
  void TearDown() override { EXPECT_EQ(server_.Stop(), 0); }

  void ExpectRefusedAtOnce(const absl::Status& s, const std::string& message) {
    EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;
    EXPECT_THAT(std::string(s.message()), HasSubstr(message));
    EXPECT_EQ(Computations(client_), 0) << "refused after computing: " << s;
  }

  ServerProcess server_{{"--store", "memory"}};
  FuzzyGeoClient client_{server_.address()};
  std::string a_, b_;
};

TEST_F(ValidationTest, DuplicatePointIdsNameBothPositions) {
  v1::RankPermutationsRequest rank;
  rank.mutable_source()->set_mesh_id(a_);
  rank.mutable_target()->set_mesh_id(b_);
  for (int v : {1, 5, 1}) rank.mutable_source()->add_vertex_ids(v);
  for (int v : {1, 5, 9}) rank.mutable_target()->add_vertex_ids(v);
  ExpectRefusedAtOnce(client_.RankPermutations(rank).status(),
                      "source.vertex_ids[2] = 1 repeats source.vertex_ids[0]");

  v1::BeamSearchRequest beam;
  *beam.mutable_source() = rank.target();
  beam.mutable_target()->set_mesh_id(b_);
  for (int v : {3, 4, 7, 4}) beam.mutable_target()->add_vertex_ids(v);  // 192 vertices
  ExpectRefusedAtOnce(client_.BeamSearch(beam).status(),
                      "target.vertex_ids[3] = 4 repeats target.vertex_ids[1]");

  v1::GetIntersectionConfigurationRequest ic;
  ic.set_mesh_id(a_);
  for (int v : {8, 2, 8}) ic.add_vertex_ids(v);
  ExpectRefusedAtOnce(client_.GetIntersectionConfiguration(ic).status(),
                      "vertex_ids[2] = 8 repeats vertex_ids[0]");

  v1::GetFuzzyGeodesicRequest g;
  g.set_mesh_id(a_);
  g.set_sum_all_pairs(true);
  for (int v : {0, 6, 6}) g.add_vertex_ids(v);
  ExpectRefusedAtOnce(client_.GetFuzzyGeodesic(g).status(),
                      "vertex_ids[2] = 6 repeats vertex_ids[1]");
}

TEST_F(ValidationTest, ASigmaThatIsNotPositiveIsNamedByItsProtoPath) {
  v1::GetFuzzyGeodesicRequest g;
  g.set_mesh_id(a_);
  g.add_vertex_ids(0);
  g.add_vertex_ids(7);
  g.mutable_sigma()->set_fraction_of_diameter(-0.25);
  ExpectRefusedAtOnce(client_.GetFuzzyGeodesic(g).status(),
                      "sigma.fraction_of_diameter = -0.25 must be a positive finite number");
  g.mutable_sigma()->set_absolute(0);
  ExpectRefusedAtOnce(client_.GetFuzzyGeodesic(g).status(), "sigma.absolute = 0 must be");

  v1::RankPermutationsRequest rank;
  rank.mutable_source()->set_mesh_id(a_);
  rank.mutable_target()->set_mesh_id(b_);
  for (int v : {1, 5, 9}) {
    rank.mutable_source()->add_vertex_ids(v);
    rank.mutable_target()->add_vertex_ids(v);
  }
  rank.mutable_scoring()->mutable_ic()->mutable_sigma()->set_fraction_of_diameter(0);
  ExpectRefusedAtOnce(client_.RankPermutations(rank).status(),
                      "scoring.ic.sigma.fraction_of_diameter = 0 must be");
}

TEST_F(ValidationTest, AnUploadShorterOrLongerThanItsHeaderSaysIsRefused) {
  auto stub = v1::FuzzyGeo::NewStub(
      grpc::CreateChannel(server_.address(), grpc::InsecureChannelCredentials()));
  const std::string off = "OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n";
  for (const int64_t declared : {int64_t(off.size()) + 7, int64_t(off.size()) - 7}) {
    grpc::ClientContext ctx;
    v1::UploadMeshResponse response;
    auto writer = stub->UploadMesh(&ctx, &response);
    v1::UploadMeshRequest header;
    header.mutable_header()->set_format(v1::MESH_FORMAT_OFF);
    header.mutable_header()->set_name("short");
    header.mutable_header()->set_total_bytes(declared);
    v1::UploadMeshRequest chunk;
    chunk.set_chunk(off);
    ASSERT_TRUE(writer->Write(header));
    writer->Write(chunk);
    writer->WritesDone();
    const grpc::Status s = writer->Finish();
    EXPECT_EQ(s.error_code(), grpc::StatusCode::INVALID_ARGUMENT) << s.error_message();
    EXPECT_THAT(s.error_message(), HasSubstr(absl::StrCat("header.total_bytes = ", declared)));
  }
  absl::StatusOr<v1::ListMeshesResponse> list = client_.ListMeshes();
  ASSERT_TRUE(list.ok());
  EXPECT_EQ(list->meshes_size(), 2) << "nothing stored from the refused uploads";
}

}  // namespace
}  // namespace fuzzygeo::testing
