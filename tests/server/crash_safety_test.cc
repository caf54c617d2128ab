// Crash safety of the on-disk store: the real fuzzygeo-server is killed with SIGKILL, many
// times, while clients upload meshes and run computations; after every restart on the same
// store folder, every upload the server acknowledged must be there, byte for byte, and nothing
// else may appear except complete meshes that some client sent.
//
// Each round: start the server, verify the store against everything sent so far, upload one
// mesh (the restarted server accepts uploads), then start two uploader threads and one compute
// thread and kill the server, either after a random delay or just after a temporary object file
// of an in-flight upload shows up in the store (so that many kills land inside a write).
//
// A kill "with a write in flight" is one after which a temporary object file is left in the
// store (what startup recovery must clean up). Where the kill lands is up to the scheduler, so
// the test does not count on chance: it runs at least FUZZYGEO_CRASH_ROUNDS rounds (default 50)
// and goes on until FUZZYGEO_CRASH_WRITE_KILLS kills (default 20) had a write in flight, and
// fails, saying so, if that takes more than 4 times as many rounds as the larger of the two.
//
// FUZZYGEO_CRASH_SEED=N repeats a run's random choices (the seed is printed).
#include <dirent.h>
#include <signal.h>
#include <sys/stat.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdlib>
#include <cstring>
#include <map>
#include <mutex>
#include <random>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "tests/server/server_process.h"

namespace fuzzygeo::testing {
namespace {

using client::FuzzyGeoClient;
using Clock = std::chrono::steady_clock;

// The meshes uploads are made from; each upload perturbs vertex 0 by its own serial number, so
// every upload has a distinct content hash and can be regenerated from (base, serial).
struct Base {
  const char* name;
  Mesh mesh;
  bool large;
};

std::vector<Base> MakeBases() {
  std::vector<Base> b;
  b.push_back({"icosphere2", MakeIcosphere(2), false});
  b.push_back({"icosphere3", MakeIcosphere(3), false});
  b.push_back({"grid", MakeGrid(24, 16, 2.0, 1.0), false});
  b.push_back({"torus", MakeTorus(1.0, 0.3, 24, 12), false});
  const auto dirs = IcosahedronDirections();
  b.push_back({"star", MakeStar({dirs.begin(), dirs.begin() + 5}, {1.0, 1.2, 1.4, 1.6, 1.8}, 0.5,
                                3)
                           .mesh,
               false});
  // Large: ~40k vertices, a ~2 MB object whose write and fsync take milliseconds.
  b.push_back({"icosphere6", MakeIcosphere(6), true});
  b.push_back({"grid200", MakeGrid(200, 200, 4.0, 4.0), true});
  return b;
}

struct Spec {
  int base = 0;
  int64_t serial = 0;
};

Mesh Generate(const std::vector<Base>& bases, const Spec& s) {
  Mesh m = bases[s.base].mesh;
  m.vertices(0, 0) += static_cast<double>(s.serial + 1) * 1e-6;
  return m;
}

// The OFF bytes of an upload, and the mesh the server must store for them: the client's own
// parse of those bytes (the OFF reader does not round-trip every double exactly, so the id is
// the hash of the parsed arrays, as the CLI computes it).
struct Upload {
  std::string bytes;
  Mesh mesh;
  std::string id;
};

Upload MakeUpload(const std::vector<Base>& bases, const Spec& s) {
  Upload u;
  u.bytes = EncodeMeshOff(Generate(bases, s));
  absl::StatusOr<Mesh> parsed = ReadMeshFromBytes(u.bytes, MeshFormat::kOff);
  EXPECT_TRUE(parsed.ok()) << parsed.status();
  if (parsed.ok()) u.mesh = *std::move(parsed);
  u.id = MeshContentHash(u.mesh);
  return u;
}

// Files under DIR/objects/ and its subfolders whose name marks an unfinished write (".tmp."),
// or (temporary = false) all the others.
std::vector<std::string> ListObjectFiles(const std::string& store, bool temporary) {
  std::vector<std::string> out;
  const std::string objects = store + "/objects";
  DIR* top = ::opendir(objects.c_str());
  if (top == nullptr) return out;
  std::vector<std::string> subdirs;
  while (dirent* e = ::readdir(top)) {
    const std::string name = e->d_name;
    if (name == "." || name == "..") continue;
    struct stat st;
    if (::stat((objects + "/" + name).c_str(), &st) == 0 && S_ISDIR(st.st_mode)) {
      subdirs.push_back(name);
    } else if (absl::StrContains(name, ".tmp.") == temporary) {
      out.push_back("objects/" + name);
    }
  }
  ::closedir(top);
  for (const std::string& sub : subdirs) {
    DIR* d = ::opendir((objects + "/" + sub).c_str());
    if (d == nullptr) continue;
    while (dirent* e = ::readdir(d)) {
      const std::string name = e->d_name;
      if (name == "." || name == "..") continue;
      if (absl::StrContains(name, ".tmp.") == temporary) {
        out.push_back("objects/" + sub + "/" + name);
      }
    }
    ::closedir(d);
  }
  return out;
}

bool HasTemporaryFileFor(const std::string& store, const std::string& id) {
  const std::string sub = store + "/objects/" + id.substr(0, 2);
  DIR* d = ::opendir(sub.c_str());
  if (d == nullptr) return false;
  bool found = false;
  while (dirent* e = ::readdir(d)) {
    if (absl::StartsWith(e->d_name, id + ".mesh.tmp.")) found = true;
  }
  ::closedir(d);
  return found;
}

uint64_t SeedFromEnvironment() {
  if (const char* s = std::getenv("FUZZYGEO_CRASH_SEED")) return std::strtoull(s, nullptr, 10);
  return std::random_device{}();
}

int PositiveFromEnvironment(const char* name, int fallback) {
  if (const char* s = std::getenv(name)) return std::max(1, std::atoi(s));
  return fallback;
}

class CrashSafetyTest : public ::testing::Test {
 protected:
  CrashSafetyTest() : bases_(MakeBases()) {}

  std::unique_ptr<ServerProcess> Start() {
    auto server = std::make_unique<ServerProcess>(std::vector<std::string>{
        "--store", store_, "--threads", "2", "--log-level", "warn"});
    return server;
  }

  FuzzyGeoClient Client(const ServerProcess& server) {
    client::ClientOptions options;
    options.timeout = std::chrono::seconds(30);
    options.upload_chunk_bytes = 64 * 1024;
    return FuzzyGeoClient(server.address(), options);
  }

  // Registers an upload about to be sent; returns its expected id.
  std::string NoteSent(const Spec& s, const Upload& u) {
    const std::string id = u.id;
    std::lock_guard<std::mutex> lock(mu_);
    sent_.emplace(id, s);
    in_flight_.insert(id);
    return id;
  }

  // Checks the restarted server against everything sent so far (see the file comment).
  void Verify(const ServerProcess& server, bool all_geometry) {
    const std::vector<std::string> temporary = ListObjectFiles(store_, /*temporary=*/true);
    EXPECT_TRUE(temporary.empty()) << "temporary files left after startup recovery, e.g. "
                                   << temporary.front();
    FuzzyGeoClient c = Client(server);
    absl::StatusOr<client::v1::ListMeshesResponse> list = c.ListMeshes();
    ASSERT_TRUE(list.ok()) << list.status();
    std::set<std::string> listed;
    for (const auto& info : list->meshes()) {
      listed.insert(info.mesh_id());
      auto it = sent_.find(info.mesh_id());
      ASSERT_NE(it, sent_.end()) << "listed mesh " << info.mesh_id() << " was never uploaded";
      const Mesh& base = bases_[it->second.base].mesh;
      EXPECT_EQ(info.stats().num_vertices(), base.num_vertices()) << info.mesh_id();
      EXPECT_EQ(info.stats().num_faces(), base.num_faces()) << info.mesh_id();
    }
    // Every object file is a listed mesh: none was skipped at startup as unreadable.
    EXPECT_EQ(ListObjectFiles(store_, /*temporary=*/false).size(), listed.size())
        << "object files on disk that the server does not list";
    for (const std::string& id : acked_) {
      EXPECT_TRUE(listed.count(id)) << "acknowledged mesh " << id << " is missing after a crash";
    }
    for (const std::string& id : listed) {
      if (!all_geometry && verified_.count(id)) continue;
      absl::StatusOr<Mesh> back = c.GetMeshGeometry(id);
      ASSERT_TRUE(back.ok()) << "listed mesh " << id << " does not load: " << back.status();
      const Mesh expected = MakeUpload(bases_, sent_.at(id)).mesh;
      ASSERT_EQ(back->vertices.size(), expected.vertices.size()) << id;
      ASSERT_EQ(back->faces.size(), expected.faces.size()) << id;
      EXPECT_EQ(std::memcmp(back->vertices.data(), expected.vertices.data(),
                            sizeof(double) * expected.vertices.size()),
                0)
          << "vertices of " << id << " differ from the uploaded ones";
      EXPECT_EQ(std::memcmp(back->faces.data(), expected.faces.data(),
                            sizeof(int32_t) * expected.faces.size()),
                0)
          << "faces of " << id << " differ from the uploaded ones";
      EXPECT_EQ(MeshContentHash(*back), id) << "returned geometry does not hash to its id";
      if (!acked_.count(id) && !verified_.count(id)) ++unacknowledged_but_stored_;
      verified_.insert(id);
    }
  }

  const std::vector<Base> bases_;
  std::string store_ = MakeTempDir("crashstore");
  std::mutex mu_;
  std::map<std::string, Spec> sent_;   // every upload started, by expected id
  std::set<std::string> in_flight_;    // sent, no response yet (this round)
  std::set<std::string> acked_;        // UploadMesh returned OK
  std::vector<std::string> acked_small_;
  std::set<std::string> verified_;     // geometry checked after some restart
  int unacknowledged_but_stored_ = 0;
  std::atomic<int64_t> serial_{0};
};

TEST_F(CrashSafetyTest, AcknowledgedUploadsSurviveSigkillAndNothingPartialAppears) {
  const uint64_t seed = SeedFromEnvironment();
  const int min_rounds = PositiveFromEnvironment("FUZZYGEO_CRASH_ROUNDS", 50);
  const int write_kills = PositiveFromEnvironment("FUZZYGEO_CRASH_WRITE_KILLS", 20);
  const int max_rounds = 4 * std::max(min_rounds, write_kills);
  std::printf("crash safety: seed %llu (FUZZYGEO_CRASH_SEED=%llu to repeat), at least %d rounds "
              "and %d kills with a write in flight, at most %d rounds\n",
              static_cast<unsigned long long>(seed), static_cast<unsigned long long>(seed),
              min_rounds, write_kills, max_rounds);
  std::mt19937_64 rng(seed);
  ASSERT_FALSE(store_.empty());

  int kills_during_write = 0, kills_waiting_for_write = 0, in_flight_at_kill = 0;
  int64_t computations_ok = 0;
  const auto t0 = Clock::now();
  int rounds = 0;
  for (; rounds < min_rounds || kills_during_write < write_kills; ++rounds) {
    const int round = rounds;
    if (round == max_rounds) {
      FAIL() << "only " << kills_during_write << " of " << round << " kills had a write in "
             << "flight (" << kills_waiting_for_write << " rounds waited for one); "
             << write_kills << " are needed (seed " << seed << ")";
    }
    SCOPED_TRACE(absl::StrCat("round ", round, ", seed ", seed));
    std::unique_ptr<ServerProcess> server = Start();
    ASSERT_TRUE(server->ok()) << "server did not restart on the store; log: "
                              << server->log_path();
    Verify(*server, /*all_geometry=*/false);
    if (HasFatalFailure()) return;

    // The restarted server accepts new uploads.
    {
      const Spec s{static_cast<int>(serial_ % 5), serial_++};
      const Upload u = MakeUpload(bases_, s);
      const std::string id = NoteSent(s, u);
      FuzzyGeoClient c = Client(*server);
      absl::StatusOr<client::v1::UploadMeshResponse> up = c.UploadBytes(u.bytes, MeshFormat::kOff, "first");
      ASSERT_TRUE(up.ok()) << up.status();
      ASSERT_EQ(up->mesh().mesh_id(), id);
      acked_.insert(id);
      acked_small_.push_back(id);
      in_flight_.erase(id);
    }

    std::atomic<bool> killed{false}, stop{false};
    std::atomic<int> unexpected_errors{0};
    std::atomic<int64_t> round_computations{0};
    const uint64_t round_seed = rng();
    auto uploader = [&](int which) {
      std::mt19937_64 r(round_seed + which);
      FuzzyGeoClient c = Client(*server);
      while (!stop) {
        Spec s;
        const bool large = std::uniform_real_distribution<double>(0, 1)(r) < 0.3;
        s.base = large ? 5 + static_cast<int>(r() % 2) : static_cast<int>(r() % 5);
        s.serial = serial_++;
        const Upload u = MakeUpload(bases_, s);
        const std::string id = NoteSent(s, u);
        absl::StatusOr<client::v1::UploadMeshResponse> up =
            c.UploadBytes(u.bytes, MeshFormat::kOff, bases_[s.base].name);
        if (!up.ok()) {
          if (!killed) {
            ++unexpected_errors;
            ADD_FAILURE() << "upload failed before the kill: " << up.status();
          }
          return;
        }
        std::lock_guard<std::mutex> lock(mu_);
        in_flight_.erase(id);
        if (up->mesh().mesh_id() != id) {
          ++unexpected_errors;
          ADD_FAILURE() << "acknowledged id " << up->mesh().mesh_id() << ", expected " << id;
          return;
        }
        acked_.insert(id);
        if (!large) acked_small_.push_back(id);
      }
    };
    auto computer = [&] {
      std::mt19937_64 r(round_seed + 7);
      FuzzyGeoClient c = Client(*server);
      while (!stop) {
        std::string id;
        int nv = 0;
        {
          std::lock_guard<std::mutex> lock(mu_);
          id = acked_small_[r() % acked_small_.size()];
          nv = bases_[sent_.at(id).base].mesh.num_vertices();
        }
        absl::Status status;
        if (r() % 2 == 0) {
          client::v1::GetDistanceFieldsRequest q;
          q.set_mesh_id(id);
          q.add_source_vertex_ids(0);
          q.add_source_vertex_ids(nv - 1);
          status = c.GetDistanceFields(q).status();
        } else {
          client::v1::GetFuzzyGeodesicRequest q;
          q.set_mesh_id(id);
          q.add_vertex_ids(0);
          q.add_vertex_ids(nv / 2);
          status = c.GetFuzzyGeodesic(q).status();
        }
        if (!status.ok()) {
          if (!killed) {
            ++unexpected_errors;
            ADD_FAILURE() << "computation failed before the kill: " << status;
          }
          return;
        }
        ++round_computations;
      }
    };
    std::vector<std::thread> threads;
    threads.emplace_back(uploader, 0);
    threads.emplace_back(uploader, 1);
    threads.emplace_back(computer);

    // Kill: half the rounds after a random delay, half just after a temporary object file of
    // an in-flight upload appears (plus a random 0-3 ms, so the kill may land before or after
    // its fsync and rename).
    const auto started = Clock::now();
    if (rng() % 2 == 0) {
      std::this_thread::sleep_for(
          std::chrono::microseconds(std::uniform_int_distribution<int>(20000, 400000)(rng)));
    } else {
      ++kills_waiting_for_write;
      bool seen = false;
      while (!seen && Clock::now() - started < std::chrono::seconds(3)) {
        std::vector<std::string> ids;
        {
          std::lock_guard<std::mutex> lock(mu_);
          ids.assign(in_flight_.begin(), in_flight_.end());
        }
        for (const std::string& id : ids) seen = seen || HasTemporaryFileFor(store_, id);
        if (!seen) std::this_thread::sleep_for(std::chrono::microseconds(100));
      }
      std::this_thread::sleep_for(
          std::chrono::microseconds(std::uniform_int_distribution<int>(0, 3000)(rng)));
    }
    killed = true;
    server->Kill();  // SIGKILL on purpose: the exit status is not checked
    stop = true;
    for (std::thread& t : threads) t.join();
    ASSERT_EQ(unexpected_errors.load(), 0);
    computations_ok += round_computations;
    if (!ListObjectFiles(store_, /*temporary=*/true).empty()) ++kills_during_write;
    in_flight_at_kill += static_cast<int>(in_flight_.size());
    in_flight_.clear();
  }

  // A last restart: everything acknowledged over all rounds, with its full geometry; then a
  // new upload and a clean shutdown.
  std::unique_ptr<ServerProcess> server = Start();
  ASSERT_TRUE(server->ok()) << server->log_path();
  Verify(*server, /*all_geometry=*/true);
  {
    const Spec s{0, serial_++};
    const Upload u = MakeUpload(bases_, s);
    const std::string id = NoteSent(s, u);
    FuzzyGeoClient c = Client(*server);
    absl::StatusOr<client::v1::UploadMeshResponse> up = c.UploadBytes(u.bytes, MeshFormat::kOff, "");
    ASSERT_TRUE(up.ok()) << up.status();
    EXPECT_EQ(up->mesh().mesh_id(), id);
    EXPECT_FALSE(up->already_stored());
  }
  EXPECT_EQ(server->Stop(), 0);  // a clean exit after SIGTERM (Stop checks it too)
  const double seconds = std::chrono::duration<double>(Clock::now() - t0).count();
  std::printf(
      "crash safety: %d rounds in %.1f s; %d kills with a write in progress (temporary file "
      "present; %d rounds waited for one, the others killed at a random time); %zu uploads "
      "acknowledged, %d in flight at a kill (%d of them stored complete, 0 partial), %lld "
      "computations\n",
      rounds, seconds, kills_during_write, kills_waiting_for_write,
      acked_.size(), in_flight_at_kill, unacknowledged_but_stored_,
      static_cast<long long>(computations_ok));
  // The loop ran until this held; it is what the kills are meant to exercise: interrupted
  // writes that recovery cleaned up.
  EXPECT_GE(kills_during_write, write_kills);
}

}  // namespace
}  // namespace fuzzygeo::testing
