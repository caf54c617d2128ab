// The mesh store contract, run against every backend (file, memory, PostgreSQL), and what is
// particular to each: the file store's recovery and corruption checks, the PostgreSQL store's
// behaviour across replicas, with the database away, and with a replica killed mid-upload.
//
// PostgreSQL runs on loopback from scripts/cluster.sh (initdb into a temporary folder); each
// test gets a database of its own. Without PostgreSQL installed those tests skip with a
// message (and fail when CI=true).
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <memory>
#include <mutex>
#include <set>
#include <thread>

#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <libpq-fe.h>

#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "server/mesh_store.h"
#include "server/postgres_mesh_store.h"
#include "tests/server/loopback_cluster.h"
#include "tests/server/server_process.h"
#include "tests/test_data.h"

namespace fuzzygeo::server {
namespace {

using ::fuzzygeo::testing::LoopbackCluster;
using ::testing::HasSubstr;

StoredMeshInfo InfoFor(const MeshData& d, const std::string& name) {
  StoredMeshInfo info;
  info.id = d.id;
  info.name = name;
  info.stats = d.stats;
  return info;
}

std::shared_ptr<const MeshData> Prepared(Mesh mesh) {
  absl::StatusOr<std::shared_ptr<const MeshData>> d = PrepareMesh(std::move(mesh));
  EXPECT_TRUE(d.ok()) << d.status();
  return *d;
}

// A database of its own for the running test.
std::string FreshDatabase(LoopbackCluster* pg) {
  static int counter = 0;
  const std::string name = absl::StrCat("store_test_", ::getpid(), "_", counter++);
  return testing::CreateDatabase(*pg, name);
}

#define REQUIRE_POSTGRES(pg)                                                          \
  std::string why_##pg;                                                               \
  LoopbackCluster* pg = LoopbackCluster::SharedPostgres(&why_##pg);                   \
  if (pg == nullptr) {                                                                \
    if (::fuzzygeo::testing::InCi()) FAIL() << why_##pg << " (CI=true: required)";    \
    GTEST_SKIP() << why_##pg;                                                         \
  }

PostgresMeshStore::Options FastOptions() {
  PostgresMeshStore::Options o;
  o.chunk_bytes = 1000;  // many chunks, none a multiple of 8 bytes (a double)
  o.min_backoff = std::chrono::milliseconds(20);
  o.max_backoff = std::chrono::milliseconds(200);
  o.startup_wait = std::chrono::milliseconds(10000);
  return o;
}

enum class Backend { kFile, kMemory, kPostgres };

std::string BackendName(const ::testing::TestParamInfo<Backend>& info) {
  switch (info.param) {
    case Backend::kFile: return "File";
    case Backend::kMemory: return "Memory";
    case Backend::kPostgres: return "Postgres";
  }
  return "Unknown";
}

class MeshStoreContractTest : public ::testing::TestWithParam<Backend> {
 protected:
  void SetUp() override {
    if (GetParam() == Backend::kFile) dir_ = testing::MakeTempDir("store");
    if (GetParam() == Backend::kMemory) memory_ = std::make_shared<MemoryMeshStore>();
    if (GetParam() == Backend::kPostgres) {
      REQUIRE_POSTGRES(pg);
      uri_ = FreshDatabase(pg);
      ASSERT_FALSE(uri_.empty()) << "CREATE DATABASE failed";
    }
  }

  // A store on the same storage. For PostgreSQL each call is a new store object with its own
  // connections (another replica); the file store is one process's (a second object on the
  // same folder would keep its own index) and the memory store is one object, so those two
  // give the same object each time.
  std::shared_ptr<MeshStore> Open() {
    switch (GetParam()) {
      case Backend::kFile:
        if (file_ == nullptr) {
          absl::StatusOr<std::unique_ptr<FileMeshStore>> s = FileMeshStore::Open(dir_);
          EXPECT_TRUE(s.ok()) << s.status();
          file_ = std::shared_ptr<MeshStore>(*std::move(s));
        }
        return file_;
      case Backend::kMemory: return memory_;
      case Backend::kPostgres: {
        absl::StatusOr<std::unique_ptr<PostgresMeshStore>> s =
            PostgresMeshStore::Open(uri_, FastOptions());
        EXPECT_TRUE(s.ok()) << s.status();
        if (!s.ok()) return nullptr;
        return std::shared_ptr<MeshStore>(*std::move(s));
      }
    }
    return nullptr;
  }

  std::string dir_, uri_;
  std::shared_ptr<MeshStore> file_, memory_;
};

TEST_P(MeshStoreContractTest, PutGetListDeleteAndIdempotentReupload) {
  std::shared_ptr<MeshStore> store = Open();
  ASSERT_NE(store, nullptr);
  auto a = Prepared(MakeIcosphere(2));
  auto b = Prepared(MakeTorus(2, 0.5, 12, 8));
  EXPECT_TRUE(*store->Put(InfoFor(*a, "sphere \"a\"\nnewline"), a->mesh));
  EXPECT_FALSE(*store->Put(InfoFor(*a, "again"), a->mesh)) << "the same mesh is stored once";
  EXPECT_TRUE(*store->Put(InfoFor(*b, "torus"), b->mesh));
  EXPECT_EQ(store->num_meshes(), 2);
  EXPECT_GT(store->total_bytes(), 0);
  absl::StatusOr<StoredMesh> got = store->Get(a->id);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(got->info.name, "sphere \"a\"\nnewline") << "the first upload's name stays";
  EXPECT_EQ(got->mesh.faces, a->mesh.faces);
  EXPECT_EQ(MeshContentHash(got->mesh), a->id);
  EXPECT_EQ(got->info.stats.num_vertices, a->stats.num_vertices);
  EXPECT_EQ(got->info.stats.genus, a->stats.genus);
  EXPECT_DOUBLE_EQ(got->info.stats.surface_area, a->stats.surface_area);
  EXPECT_GT(got->info.created_unix_ms, 0);
  absl::StatusOr<StoredMeshInfo> info = store->GetInfo(b->id);
  ASSERT_TRUE(info.ok()) << info.status();
  EXPECT_EQ(info->name, "torus");
  EXPECT_EQ(info->stats.num_faces, b->stats.num_faces);
  EXPECT_TRUE(*store->Contains(a->id));
  EXPECT_TRUE(store->Delete(a->id).ok());
  EXPECT_FALSE(*store->Contains(a->id));
  EXPECT_EQ(store->Get(a->id).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->GetInfo(a->id).status().code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->Delete(a->id).code(), absl::StatusCode::kNotFound);
  EXPECT_EQ(store->num_meshes(), 1);
  EXPECT_TRUE(*store->Put(InfoFor(*a, "back"), a->mesh)) << "a deleted mesh can come back";
}

TEST_P(MeshStoreContractTest, ListIsSortedByIdAndSeenByEveryReplica) {
  std::shared_ptr<MeshStore> writer = Open(), reader = Open();
  std::set<std::string> ids;
  for (int i = 0; i < 8; ++i) {
    auto m = Prepared(MakeIcosphere(1, 1.0 + 0.25 * i));
    ids.insert(m->id);
    ASSERT_TRUE(writer->Put(InfoFor(*m, absl::StrCat("m", i)), m->mesh).ok());
  }
  absl::StatusOr<std::vector<StoredMeshInfo>> list = reader->List();
  ASSERT_TRUE(list.ok()) << list.status();
  ASSERT_EQ(list->size(), ids.size());
  auto it = ids.begin();  // std::set iterates in byte order, like the ids' hex digits
  for (const StoredMeshInfo& info : *list) EXPECT_EQ(info.id, *it++);
  EXPECT_EQ(reader->num_meshes(), 8);
}

TEST_P(MeshStoreContractTest, GeometryRoundTripsBitForBitWithSignedZeros) {
  std::shared_ptr<MeshStore> store = Open();
  // ~10k vertices (a 250 KB encoding: hundreds of PostgreSQL chunks of 1000 bytes), with
  // coordinates that are -0.0, which the canonical encoding writes as +0.0.
  Mesh mesh = MakeGrid(100, 100, 2.0, 1.0);
  for (int v = 0; v < mesh.num_vertices(); v += 7) mesh.vertices(v, 2) = -0.0;
  mesh.vertices(0, 0) = -0.0;
  auto data = Prepared(mesh);
  ASSERT_TRUE(*store->Put(InfoFor(*data, "grid"), data->mesh));
  absl::StatusOr<StoredMesh> got = Open()->Get(data->id);
  ASSERT_TRUE(got.ok()) << got.status();
  ASSERT_EQ(got->mesh.vertices.rows(), mesh.vertices.rows());
  EXPECT_EQ(EncodeCanonicalMesh(got->mesh), EncodeCanonicalMesh(mesh));
  for (int v = 0; v < mesh.num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) {
      const double want = mesh.vertices(v, c) == 0.0 ? 0.0 : mesh.vertices(v, c);
      ASSERT_EQ(std::memcmp(&got->mesh.vertices(v, c), &want, sizeof(double)), 0)
          << "vertex " << v << " coordinate " << c;
    }
  }
  EXPECT_EQ(got->mesh.faces, mesh.faces);
}

TEST_P(MeshStoreContractTest, ConcurrentUploadsOfOneMeshFromSeveralReplicasStoreItOnce) {
  auto m = Prepared(MakeIcosphere(4));  // 2.5k vertices, a 60 KB encoding
  constexpr int kReplicas = 6;
  std::vector<std::shared_ptr<MeshStore>> replicas;
  for (int i = 0; i < kReplicas; ++i) replicas.push_back(Open());
  std::atomic<int> stored{0}, already{0}, failed{0};
  std::vector<std::thread> threads;
  for (int i = 0; i < kReplicas; ++i) {
    threads.emplace_back([&, i] {
      absl::StatusOr<bool> added = replicas[i]->Put(InfoFor(*m, absl::StrCat("r", i)), m->mesh);
      if (!added.ok()) {
        ADD_FAILURE() << added.status();
        ++failed;
      } else {
        ++(*added ? stored : already);
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(failed.load(), 0);
  EXPECT_EQ(stored.load(), 1) << "exactly one upload stores the mesh";
  EXPECT_EQ(already.load(), kReplicas - 1);
  absl::StatusOr<std::vector<StoredMeshInfo>> list = Open()->List();
  ASSERT_TRUE(list.ok());
  ASSERT_EQ(list->size(), 1u);
  EXPECT_EQ((*list)[0].id, m->id);
  absl::StatusOr<StoredMesh> got = Open()->Get(m->id);
  ASSERT_TRUE(got.ok()) << got.status();
  EXPECT_EQ(MeshContentHash(got->mesh), m->id);
}

INSTANTIATE_TEST_SUITE_P(Backends, MeshStoreContractTest,
                         ::testing::Values(Backend::kFile, Backend::kMemory, Backend::kPostgres),
                         BackendName);

// ------------------------------------------------------------------------------ file store

TEST(FileMeshStoreTest, SurvivesReopenRemovesTemporaryFilesAndDetectsCorruption) {
  const std::string dir = testing::MakeTempDir("store");
  auto a = Prepared(MakeIcosphere(1));
  {
    auto store = *FileMeshStore::Open(dir);
    ASSERT_TRUE(store->Put(InfoFor(*a, "a"), a->mesh).ok());
    // A write interrupted by a crash leaves a temporary file next to the objects.
    std::ofstream(store->ObjectPath(a->id) + ".tmp.123.0") << "partial";
    std::ofstream(dir + "/objects/" + a->id.substr(0, 2) + "/" + std::string(64, 'f') +
                  ".mesh.tmp.9.9")
        << "partial";
  }
  auto store = *FileMeshStore::Open(dir);
  EXPECT_EQ(store->removed_temporary_files(), 2);
  EXPECT_EQ(store->num_meshes(), 1);
  ASSERT_TRUE(store->Get(a->id).ok());
  // Flip one byte of the stored geometry: the read must fail verification, not return it.
  const std::string path = store->ObjectPath(a->id);
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekg(-5, std::ios::end);
    char c;
    f.read(&c, 1);
    f.seekp(-5, std::ios::end);
    c ^= 0x40;
    f.write(&c, 1);
  }
  absl::StatusOr<StoredMesh> bad = store->Get(a->id);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("does not match its id"));
  // Truncated object.
  ASSERT_EQ(::truncate(path.c_str(), 40), 0);
  EXPECT_EQ(store->Get(a->id).status().code(), absl::StatusCode::kDataLoss);
}

// ------------------------------------------------------------------------------ PostgreSQL

TEST(PostgresMeshStoreTest, CorruptOrMissingChunksAreDataLoss) {
  REQUIRE_POSTGRES(pg);
  const std::string uri = FreshDatabase(pg);
  auto store = *PostgresMeshStore::Open(uri, FastOptions());
  auto a = Prepared(MakeIcosphere(3));
  ASSERT_TRUE(*store->Put(InfoFor(*a, "a"), a->mesh));
  ASSERT_TRUE(store->Get(a->id).ok());
  // Flip one bit of one coordinate byte in the third chunk.
  ASSERT_EQ(testing::QuerySql(uri, "UPDATE fuzzygeo_mesh_chunks SET data = set_byte(data, 500, "
                                   "get_byte(data, 500) # 16) WHERE seq = 2"),
            "");
  absl::StatusOr<StoredMesh> bad = store->Get(a->id);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("does not match its id"));
  ASSERT_EQ(testing::QuerySql(uri, "DELETE FROM fuzzygeo_mesh_chunks WHERE seq = 3"), "");
  bad = store->Get(a->id);
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kDataLoss);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("chunk 3 is missing"));
}

TEST(PostgresMeshStoreTest, DeletionThroughOneReplicaReachesTheOthers) {
  REQUIRE_POSTGRES(pg);
  const std::string uri = FreshDatabase(pg);
  auto a_store = *PostgresMeshStore::Open(uri, FastOptions());
  auto b_store = *PostgresMeshStore::Open(uri, FastOptions());
  std::mutex mu;
  std::condition_variable cv;
  std::vector<std::string> heard;
  b_store->SetDeletionListener([&](const std::string& id) {
    std::lock_guard<std::mutex> lock(mu);
    heard.push_back(id);
    cv.notify_all();
  });
  auto m = Prepared(MakeIcosphere(2));
  ASSERT_TRUE(*a_store->Put(InfoFor(*m, "m"), m->mesh));
  EXPECT_TRUE(*b_store->Contains(m->id));
  ASSERT_TRUE(a_store->Delete(m->id).ok());
  // The lookup the request handler makes answers at once, notification or not.
  EXPECT_FALSE(*b_store->Contains(m->id));
  std::unique_lock<std::mutex> lock(mu);
  ASSERT_TRUE(cv.wait_for(lock, std::chrono::seconds(30), [&] { return !heard.empty(); }))
      << "replica B never heard of the deletion";
  EXPECT_EQ(heard, std::vector<std::string>{m->id});
}

TEST(PostgresMeshStoreTest, DatabaseAwayIsUnavailableNamingTheStoreThenRecovers) {
  REQUIRE_POSTGRES(shared);  // skips or fails as the others do; this test stops its own
  LoopbackCluster own;
  ASSERT_EQ(own.PostgresUp().exit_code, 0);
  LoopbackCluster* pg = &own;
  const std::string uri = pg->store();
  auto store = *PostgresMeshStore::Open(uri, FastOptions());
  auto a = Prepared(MakeIcosphere(2)), b = Prepared(MakeIcosphere(2, 2.0));
  ASSERT_TRUE(*store->Put(InfoFor(*a, "a"), a->mesh));
  EXPECT_EQ(store->num_meshes(), 1);
  ASSERT_EQ(pg->StopPostgres().exit_code, 0);
  absl::StatusOr<bool> put = store->Put(InfoFor(*b, "b"), b->mesh);
  EXPECT_EQ(put.status().code(), absl::StatusCode::kUnavailable) << put.status();
  EXPECT_THAT(std::string(put.status().message()),
              HasSubstr("mesh store postgresql://fuzzygeo@127.0.0.1:"));
  EXPECT_EQ(store->Get(a->id).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(store->Contains(a->id).status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(store->List().status().code(), absl::StatusCode::kUnavailable);
  EXPECT_EQ(store->num_meshes(), 1) << "stats keep the last value read";
  ASSERT_EQ(pg->StartPostgres().exit_code, 0);
  // The first call after the backoff (at most 200 ms here) reconnects by itself.
  absl::StatusOr<bool> again = store->Put(InfoFor(*b, "b"), b->mesh);
  for (int i = 0; i < 100 && !again.ok(); ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    again = store->Put(InfoFor(*b, "b"), b->mesh);
  }
  ASSERT_TRUE(again.ok()) << again.status();
  EXPECT_TRUE(*again);
  EXPECT_EQ(store->List()->size(), 2u);
}

TEST(PostgresMeshStoreTest, BadUriUnreachableDatabaseAndNewerSchemaAreClearErrors) {
  REQUIRE_POSTGRES(pg);
  absl::StatusOr<std::unique_ptr<PostgresMeshStore>> bad =
      PostgresMeshStore::Open("postgresql://a:secret@host:notaport/db");
  EXPECT_EQ(bad.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_THAT(std::string(bad.status().message()), HasSubstr("postgresql://a:***@host"));
  EXPECT_THAT(std::string(bad.status().message()), ::testing::Not(HasSubstr("secret")));
  PostgresMeshStore::Options quick = FastOptions();
  quick.startup_wait = std::chrono::milliseconds(300);
  // Port 1: only root could listen there, and nothing does.
  absl::StatusOr<std::unique_ptr<PostgresMeshStore>> away =
      PostgresMeshStore::Open("postgresql://fuzzygeo@127.0.0.1:1/fuzzygeo", quick);
  EXPECT_EQ(away.status().code(), absl::StatusCode::kUnavailable);
  EXPECT_THAT(std::string(away.status().message()), HasSubstr("gave up after 300 ms"));
  const std::string uri = FreshDatabase(pg);
  ASSERT_TRUE(PostgresMeshStore::Open(uri, FastOptions()).ok());
  ASSERT_EQ(testing::QuerySql(uri, "INSERT INTO fuzzygeo_schema (version) VALUES (99)"), "");
  absl::StatusOr<std::unique_ptr<PostgresMeshStore>> newer =
      PostgresMeshStore::Open(uri, FastOptions());
  EXPECT_EQ(newer.status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_THAT(std::string(newer.status().message()), HasSubstr("schema version 99"));
}

// A replica SIGKILLed while its upload's transaction is open (its chunk INSERTs seen in
// pg_stat_activity): no other replica ever sees the mesh, no chunk of it remains, and the same
// upload then succeeds through a restarted replica and reads back verified.
TEST(PostgresMeshStoreTest, ReplicaKilledMidUploadLeavesNothingPartial) {
  REQUIRE_POSTGRES(pg);
  const std::string uri = FreshDatabase(pg);
  auto observer = *PostgresMeshStore::Open(uri, FastOptions());
  // One connection for the polling below, so that each look takes a round trip, not a connect.
  std::unique_ptr<PGconn, decltype(&PQfinish)> watch(PQconnectdb(uri.c_str()), PQfinish);
  ASSERT_EQ(PQstatus(watch.get()), CONNECTION_OK);
  auto count = [&](const std::string& sql) {
    PGresult* r = PQexec(watch.get(), sql.c_str());
    const std::string v = PQresultStatus(r) == PGRES_TUPLES_OK ? PQgetvalue(r, 0, 0) : "error";
    PQclear(r);
    return v;
  };
  const std::string open_uploads =
      "SELECT count(*) FROM pg_stat_activity WHERE application_name = 'fuzzygeo-server' AND "
      "backend_xid IS NOT NULL";
  constexpr int kRounds = 3;
  int kills_inside = 0;
  for (int attempt = 0; kills_inside < kRounds && attempt < 4 * kRounds; ++attempt) {
    // ~41k vertices: a 2 MB encoding, two 1 MiB chunk INSERTs in one transaction.
    Mesh mesh = MakeIcosphere(6);
    mesh.vertices(0, 0) += 1e-6 * (attempt + 1);
    const std::string bytes = EncodeMeshOff(mesh);
    absl::StatusOr<Mesh> parsed = ReadMeshFromBytes(bytes, MeshFormat::kOff);
    ASSERT_TRUE(parsed.ok());
    const std::string id = MeshContentHash(*parsed);
    testing::ServerProcess server({"--store", uri, "--log-level", "warn"});
    ASSERT_TRUE(server.ok()) << "attempt " << attempt;
    std::atomic<bool> done{false};
    std::thread upload([&] {
      client::FuzzyGeoClient c(server.address());
      (void)c.UploadBytes(bytes, MeshFormat::kOff, "big");  // fails when the server dies
      done = true;
    });
    bool inside = false;
    while (!inside && !done) inside = count(open_uploads) != "0";
    if (!inside) {  // the transaction was over before a look saw it: not a kill inside it
      upload.join();
      EXPECT_EQ(server.Stop(), 0);
      continue;
    }
    server.Kill();
    upload.join();
    ++kills_inside;
    EXPECT_FALSE(*observer->Contains(id)) << "attempt " << attempt;
    EXPECT_EQ(observer->Get(id).status().code(), absl::StatusCode::kNotFound);
    absl::StatusOr<std::vector<StoredMeshInfo>> listed = observer->List();
    ASSERT_TRUE(listed.ok()) << listed.status();
    for (const StoredMeshInfo& info : *listed) EXPECT_NE(info.id, id);
    // PostgreSQL rolls the transaction back once it sees the connection closed.
    std::string left = count(open_uploads);
    for (int i = 0; i < 400 && left != "0"; ++i) {
      std::this_thread::sleep_for(std::chrono::milliseconds(25));
      left = count(open_uploads);
    }
    EXPECT_EQ(left, "0") << "the killed replica's transaction is still open";
    EXPECT_EQ(count("SELECT count(*) FROM fuzzygeo_mesh_chunks WHERE mesh_id = '" + id + "'"),
              "0");
    // A restarted replica takes the same upload, and every replica reads it back verified.
    testing::ServerProcess again({"--store", uri, "--log-level", "warn"});
    ASSERT_TRUE(again.ok());
    client::FuzzyGeoClient c(again.address());
    absl::StatusOr<client::v1::UploadMeshResponse> up = c.UploadBytes(bytes, MeshFormat::kOff, "big");
    ASSERT_TRUE(up.ok()) << up.status();
    EXPECT_EQ(up->mesh().mesh_id(), id);
    EXPECT_FALSE(up->already_stored());
    absl::StatusOr<StoredMesh> got = observer->Get(id);
    ASSERT_TRUE(got.ok()) << got.status();
    EXPECT_EQ(MeshContentHash(got->mesh), id);
    EXPECT_EQ(again.Stop(), 0) << "a clean exit after SIGTERM";
  }
  EXPECT_EQ(kills_inside, kRounds) << "too few kills landed inside an upload's transaction";
}

}  // namespace
}  // namespace fuzzygeo::server
