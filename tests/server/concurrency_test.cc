// Many clients at once against the real fuzzygeo-server: calls beyond the compute threads wait
// for a slot instead of being refused.
#include <latch>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

// 64 searches released together on a server with one compute thread: the gate serialises
// them, so nearly all are in flight at once. Each must succeed; the old transport quota
// (16 threads on 2 cores) refused most with RESOURCE_EXHAUSTED "Server Threadpool Exhausted".
TEST(ConcurrencyTest, SixtyFourConcurrentSearchesAreServedNotRefused) {
  ServerProcess server({"--store", "memory", "--threads", "1", "--log-level", "warn"});
  ASSERT_TRUE(server.ok()) << server.log_path();
  const auto dirs = IcosahedronDirections();
  const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
  const StarShape a = MakeStar(arms, {1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4}, 0.5, 3);
  client::FuzzyGeoClient setup(server.address());
  absl::StatusOr<client::v1::UploadMeshResponse> up =
      setup.UploadBytes(EncodeMeshOff(a.mesh), MeshFormat::kOff, "star");
  ASSERT_TRUE(up.ok()) << up.status();
  client::v1::RankPermutationsRequest request;
  request.mutable_source()->set_mesh_id(up->mesh().mesh_id());
  request.mutable_target()->set_mesh_id(up->mesh().mesh_id());
  for (VertexId t : a.tips) {
    request.mutable_source()->add_vertex_ids(t);
    request.mutable_target()->add_vertex_ids(t);
  }
  request.set_search(client::v1::SEARCH_METHOD_EXHAUSTIVE);  // 8! maps each
  request.set_top_k(1);

  constexpr int kClients = 64;
  std::latch go(kClients);
  std::vector<absl::Status> results(kClients);
  std::vector<std::thread> threads;
  for (int i = 0; i < kClients; ++i) {
    threads.emplace_back([&, i] {
      client::FuzzyGeoClient c(server.address());
      (void)c.CheckHealth();  // connect first, so the searches start together
      go.arrive_and_wait();
      results[i] = c.RankPermutations(request).status();
    });
  }
  for (std::thread& t : threads) t.join();
  for (int i = 0; i < kClients; ++i) {
    EXPECT_TRUE(results[i].ok()) << "client " << i << ": " << results[i];
  }
}

}  // namespace
}  // namespace fuzzygeo::testing
