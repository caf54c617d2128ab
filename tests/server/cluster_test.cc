// The cluster on loopback (scripts/cluster.sh: PostgreSQL, three replicas of the build's
// fuzzygeo-server sharing it, nginx routing on x-fuzzygeo-mesh), driven through the router with
// the client library, as a user would: what issue 14 asks the cluster to show.
//
// Meshes are noisy icospheres (642 vertices, an explicit seed each), so that a mesh's points
// have one best self-map, the identity, with ICD exactly 0. Rankings match a mesh with itself
// (source = target, the same points), so every derived computation of a request belongs to
// the mesh it is routed by; a pair of different meshes would also cache the target's data on
// the source's replica.
//
// ctest label "cluster"; skips (fails under CI=true) without PostgreSQL or nginx.
#include <atomic>
#include <chrono>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "tests/server/loopback_cluster.h"
#include "tests/test_data.h"

namespace fuzzygeo::testing {
namespace {

using client::FuzzyGeoClient;
using client::v1::RankPermutationsRequest;
using ::testing::HasSubstr;

constexpr int kReplicas = 3;
const std::vector<int32_t> kPoints = {0, 97, 211, 305, 420, 533};

struct TestMesh {
  std::string off;  // the bytes uploaded
  std::string id;   // their content hash, as the client computes it
};

TestMesh MakeTestMesh(int seed) {
  Mesh m = MakeIcosphere(3);
  std::mt19937 rng(static_cast<uint32_t>(seed));
  std::normal_distribution<double> noise(0.0, 0.02);
  for (int v = 0; v < m.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) m.vertices(v, c) *= 1.0 + noise(rng);
  }
  TestMesh t;
  t.off = EncodeMeshOff(m);
  absl::StatusOr<Mesh> parsed = ReadMeshFromBytes(t.off, MeshFormat::kOff);
  EXPECT_TRUE(parsed.ok()) << parsed.status();
  t.id = MeshContentHash(*parsed);
  return t;
}

RankPermutationsRequest SelfRanking(const std::string& id) {
  RankPermutationsRequest r;
  r.mutable_source()->set_mesh_id(id);
  r.mutable_target()->set_mesh_id(id);
  for (int32_t p : kPoints) {
    r.mutable_source()->add_vertex_ids(p);
    r.mutable_target()->add_vertex_ids(p);
  }
  r.set_top_k(3);
  return r;
}

client::ClientOptions Patient() {
  client::ClientOptions o;
  o.timeout = std::chrono::seconds(120);
  o.max_attempts = 12;  // 0.1 + 0.2 + ... + 2 s: longer than a replica's fail_timeout
  return o;
}

client::ClientOptions Impatient() {
  client::ClientOptions o;
  o.timeout = std::chrono::seconds(60);
  o.max_attempts = 1;
  return o;
}

// The best self-map of a mesh's points is the identity, with ICD exactly 0.
void ExpectIdentityFirst(const absl::StatusOr<client::v1::RankPermutationsResponse>& r,
                         const std::string& what) {
  ASSERT_TRUE(r.ok()) << what << ": " << r.status();
  ASSERT_GE(r->results_size(), 1) << what;
  const auto& best = r->results(0);
  std::vector<int32_t> map(best.map().target_positions().begin(), best.map().target_positions().end());
  std::vector<int32_t> identity(kPoints.size());
  for (size_t i = 0; i < identity.size(); ++i) identity[i] = static_cast<int32_t>(i);
  EXPECT_EQ(map, identity) << what;
  EXPECT_EQ(best.score(), 0.0) << what;
}

// Per-mesh counters of one replica: mesh id -> (computations, hits, entries).
struct MeshCounters {
  int64_t computations = 0, hits = 0, entries = 0;
};
std::map<std::string, MeshCounters> PerMesh(FuzzyGeoClient& replica) {
  std::map<std::string, MeshCounters> out;
  absl::StatusOr<client::v1::GetServerStatsResponse> s = replica.GetServerStats(true);
  EXPECT_TRUE(s.ok()) << s.status();
  if (!s.ok()) return out;
  for (const auto& m : s->meshes()) out[m.mesh_id()] = {m.computations(), m.hits(), m.entries()};
  return out;
}

class ClusterTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string why;
    if (!LoopbackCluster::PostgresInstalled()) why = "PostgreSQL is not installed";
    if (!LoopbackCluster::NginxInstalled()) why = "nginx is not installed";
    if (!why.empty()) {
      if (InCi()) FAIL() << why << " (CI=true: scripts/install-deps.sh must install it)";
      GTEST_SKIP() << why << " (scripts/install-deps.sh installs it)";
    }
    const ScriptResult up = cluster_.Up(
        kReplicas, {"--threads", "1", "--log-level", "warn", "--grace-seconds", "5"});
    ASSERT_EQ(up.exit_code, 0) << up.output;
    ASSERT_FALSE(cluster_.router().empty()) << up.output;
  }

  void TearDown() override {
    if (cluster_.store().empty()) return;
    const ScriptResult down = cluster_.Down();
    EXPECT_EQ(down.exit_code, 0) << "every replica exits 0 after SIGTERM: " << down.output;
  }

  std::vector<TestMesh> UploadThroughRouter(int n, int first_seed) {
    FuzzyGeoClient router(cluster_.router(), Patient());
    std::vector<TestMesh> meshes;
    for (int i = 0; i < n; ++i) {
      meshes.push_back(MakeTestMesh(first_seed + i));
      absl::StatusOr<client::v1::UploadMeshResponse> up =
          router.UploadBytes(meshes.back().off, MeshFormat::kOff, absl::StrCat("m", i));
      EXPECT_TRUE(up.ok()) << up.status();
      if (up.ok()) {
        EXPECT_EQ(up->mesh().mesh_id(), meshes.back().id);
      }
    }
    return meshes;
  }

  LoopbackCluster cluster_;
};

TEST_F(ClusterTest, EachMeshIsComputedOnOneReplicaAndAKilledReplicaLosesNothing) {
  const std::vector<TestMesh> meshes = UploadThroughRouter(30, 1000);
  std::set<std::string> ids;
  for (const TestMesh& m : meshes) ids.insert(m.id);
  ASSERT_EQ(ids.size(), 30u);

  // Every replica, asked directly, lists all 30.
  for (int r = 1; r <= kReplicas; ++r) {
    FuzzyGeoClient replica(cluster_.replica(r), Impatient());
    absl::StatusOr<client::v1::ListMeshesResponse> list = replica.ListMeshes();
    ASSERT_TRUE(list.ok()) << list.status();
    std::set<std::string> listed;
    for (const auto& info : list->meshes()) listed.insert(info.mesh_id());
    EXPECT_EQ(listed, ids) << "replica " << r;
  }

  // Three rankings per mesh through the router: each mesh's computations on exactly one
  // replica, its later requests answered there from the cache.
  {
    FuzzyGeoClient router(cluster_.router(), Patient());
    for (int round = 0; round < 3; ++round) {
      for (const TestMesh& m : meshes) {
        ExpectIdentityFirst(router.RankPermutations(SelfRanking(m.id)), m.id);
      }
    }
  }
  std::map<std::string, int> owner;  // mesh id -> the replica that computed it
  std::vector<int> owned(kReplicas + 1, 0);
  std::vector<std::map<std::string, MeshCounters>> counters(kReplicas + 1);
  for (int r = 1; r <= kReplicas; ++r) {
    FuzzyGeoClient replica(cluster_.replica(r), Impatient());
    counters[r] = PerMesh(replica);
  }
  for (const std::string& id : ids) {
    std::vector<int> computed_on;
    for (int r = 1; r <= kReplicas; ++r) {
      if (counters[r][id].computations > 0) computed_on.push_back(r);
    }
    ASSERT_EQ(computed_on.size(), 1u) << "mesh " << id << " was computed on "
                                      << computed_on.size() << " replicas";
    owner[id] = computed_on[0];
    ++owned[computed_on[0]];
    EXPECT_GT(counters[computed_on[0]][id].hits, 0) << "repeated requests hit the cache";
  }
  for (int r = 1; r <= kReplicas; ++r) {
    EXPECT_GT(owned[r], 0) << "replica " << r << " computed no mesh: the router did not spread";
  }

  // A stream of rankings from four clients; replica 2 is SIGKILLed in the middle of it. Every
  // request must complete (the client retries UNAVAILABLE; nginx moves the dead replica's
  // meshes to the next replica on the ring).
  constexpr int kClients = 4, kPasses = 2;
  std::atomic<int> completed{0}, failed{0};
  std::vector<std::thread> clients;
  std::mutex mu;
  std::vector<std::string> failures;
  std::vector<int64_t> retries(kClients, 0);
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      FuzzyGeoClient router(cluster_.router(), Patient());
      for (int pass = 0; pass < kPasses; ++pass) {
        for (size_t i = 0; i < meshes.size(); ++i) {
          const TestMesh& m = meshes[(i + 7 * c) % meshes.size()];
          absl::StatusOr<client::v1::RankPermutationsResponse> r =
              router.RankPermutations(SelfRanking(m.id));
          if (r.ok()) {
            ++completed;
          } else {
            ++failed;
            std::lock_guard<std::mutex> lock(mu);
            failures.push_back(r.status().ToString());
          }
          ExpectIdentityFirst(r, m.id);
        }
      }
      retries[c] = router.retries();
    });
  }
  while (completed.load() + failed.load() < 30) std::this_thread::yield();
  const int at_kill = completed.load();
  const ScriptResult kill = cluster_.KillReplica(2);
  ASSERT_EQ(kill.exit_code, 0) << kill.output;
  for (auto& t : clients) t.join();
  EXPECT_EQ(failed.load(), 0) << (failures.empty() ? "" : failures.front());
  EXPECT_EQ(completed.load(), kClients * kPasses * 30);
  EXPECT_LT(at_kill, kClients * kPasses * 30) << "the kill came after the stream had ended";
  int64_t total_retries = 0;
  for (int64_t r : retries) total_retries += r;
  std::printf("stream: %d requests, replica 2 killed after %d, %lld client retries\n",
              completed.load(), at_kill, static_cast<long long>(total_retries));

  // No acknowledged mesh is lost; the restarted replica rejoins and computes its meshes again.
  const ScriptResult restart = cluster_.StartReplica(2);
  ASSERT_EQ(restart.exit_code, 0) << restart.output;
  FuzzyGeoClient replica2(cluster_.replica(2), Impatient());
  absl::StatusOr<client::v1::ListMeshesResponse> list = replica2.ListMeshes();
  ASSERT_TRUE(list.ok()) << list.status();
  EXPECT_EQ(list->meshes_size(), 30);
  // nginx skips a failed replica for its fail_timeout (2 s), then tries it again.
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  FuzzyGeoClient router(cluster_.router(), Patient());
  int64_t rejoined = 0;
  for (int pass = 0; pass < 10 && rejoined == 0; ++pass) {
    for (const TestMesh& m : meshes) {
      ExpectIdentityFirst(router.RankPermutations(SelfRanking(m.id)), m.id);
    }
    for (const auto& [id, c] : PerMesh(replica2)) {
      if (owner[id] == 2 && c.computations > 0) ++rejoined;
    }
    if (rejoined == 0) std::this_thread::sleep_for(std::chrono::milliseconds(500));
  }
  EXPECT_GT(rejoined, 0) << "the restarted replica got none of its meshes back";
  std::printf("restarted replica 2 computes %lld of its %d meshes again\n",
              static_cast<long long>(rejoined), owned[2]);
  for (const auto& [id, c] : PerMesh(replica2)) {
    EXPECT_EQ(owner[id], 2) << "replica 2 computed mesh " << id << ", replica " << owner[id]
                            << "'s, after it rejoined";
  }
}

TEST_F(ClusterTest, DeletionReachesEveryReplicaAndTheDatabaseMayGoAway) {
  const std::vector<TestMesh> meshes = UploadThroughRouter(6, 2000);
  FuzzyGeoClient router(cluster_.router(), Patient());
  for (const TestMesh& m : meshes) {
    ExpectIdentityFirst(router.RankPermutations(SelfRanking(m.id)), m.id);
  }

  // The same new mesh uploaded through the three replicas at once: one row, one id for all.
  const TestMesh x = MakeTestMesh(3000);
  std::vector<absl::StatusOr<client::v1::UploadMeshResponse>> ups(kReplicas + 1);
  {
    std::vector<std::thread> threads;
    for (int r = 1; r <= kReplicas; ++r) {
      threads.emplace_back([&, r] {
        FuzzyGeoClient replica(cluster_.replica(r), Impatient());
        ups[r] = replica.UploadBytes(x.off, MeshFormat::kOff, absl::StrCat("x via ", r));
      });
    }
    for (auto& t : threads) t.join();
  }
  int stored = 0;
  for (int r = 1; r <= kReplicas; ++r) {
    ASSERT_TRUE(ups[r].ok()) << ups[r].status();
    EXPECT_EQ(ups[r]->mesh().mesh_id(), x.id);
    stored += ups[r]->already_stored() ? 0 : 1;
  }
  EXPECT_EQ(stored, 1) << "exactly one replica stored it";
  // Every replica computes on it, then replica 1 deletes it.
  std::vector<std::unique_ptr<FuzzyGeoClient>> direct(kReplicas + 1);
  for (int r = 1; r <= kReplicas; ++r) {
    direct[r] = std::make_unique<FuzzyGeoClient>(cluster_.replica(r), Impatient());
    ExpectIdentityFirst(direct[r]->RankPermutations(SelfRanking(x.id)), "x");
    EXPECT_GT(PerMesh(*direct[r])[x.id].entries, 0);
  }
  ASSERT_TRUE(direct[1]->DeleteMesh(x.id).ok());
  // Replica 2 is asked at once: gone (its per-request lookup), its derived data dropped.
  absl::StatusOr<client::v1::RankPermutationsResponse> gone =
      direct[2]->RankPermutations(SelfRanking(x.id));
  EXPECT_EQ(gone.status().code(), absl::StatusCode::kNotFound) << gone.status();
  EXPECT_EQ(PerMesh(*direct[2])[x.id].entries, 0);
  // Replica 3 is not asked: the deletion's notification drops its derived data by itself.
  int64_t left = -1;
  for (int i = 0; i < 200 && left != 0; ++i) {
    left = PerMesh(*direct[3])[x.id].entries;
    if (left != 0) std::this_thread::sleep_for(std::chrono::milliseconds(25));
  }
  EXPECT_EQ(left, 0) << "replica 3 kept derived data of a mesh deleted through replica 1";
  EXPECT_EQ(direct[3]->GetMesh(x.id).status().code(), absl::StatusCode::kNotFound);

  // PostgreSQL away for a few seconds: uploads and listings fail with UNAVAILABLE naming the
  // store, cached work still answers; afterwards everything works again by itself.
  ASSERT_EQ(cluster_.StopPostgres().exit_code, 0);
  const TestMesh y = MakeTestMesh(3001);
  FuzzyGeoClient once(cluster_.router(), Impatient());
  absl::StatusOr<client::v1::UploadMeshResponse> refused = once.UploadBytes(y.off, MeshFormat::kOff, "y");
  EXPECT_EQ(refused.status().code(), absl::StatusCode::kUnavailable) << refused.status();
  EXPECT_THAT(std::string(refused.status().message()), HasSubstr("mesh store postgresql://"));
  EXPECT_EQ(once.ListMeshes().status().code(), absl::StatusCode::kUnavailable);
  const auto away_until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  int cached_answers = 0;
  while (std::chrono::steady_clock::now() < away_until) {
    for (const TestMesh& m : meshes) {
      ExpectIdentityFirst(once.RankPermutations(SelfRanking(m.id)), "cached, database away");
      ++cached_answers;
    }
  }
  EXPECT_TRUE(once.GetServerStats().ok());
  ASSERT_EQ(cluster_.StartPostgres().exit_code, 0);
  absl::StatusOr<client::v1::UploadMeshResponse> back = router.UploadBytes(y.off, MeshFormat::kOff, "y");
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->mesh().mesh_id(), y.id);
  ExpectIdentityFirst(router.RankPermutations(SelfRanking(y.id)), "y");
  for (int r = 1; r <= kReplicas; ++r) {
    absl::StatusOr<client::v1::ListMeshesResponse> list = direct[r]->ListMeshes();
    for (int i = 0; i < 40 && !list.ok(); ++i) {  // a replica still in its backoff
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
      list = direct[r]->ListMeshes();
    }
    ASSERT_TRUE(list.ok()) << "replica " << r << ": " << list.status();
    EXPECT_EQ(list->meshes_size(), 7) << "replica " << r;
  }
  std::printf("database away 3 s: %d cached rankings answered\n", cached_answers);
}

}  // namespace
}  // namespace fuzzygeo::testing
