// Consistent-hash routing against round robin over the same three replicas (issue 14).
//
// One loopback cluster (scripts/cluster.sh: PostgreSQL, three fuzzygeo-server replicas, nginx)
// with two routers over the same replicas: "main" hashes x-fuzzygeo-mesh (consistent), "rr"
// goes round robin. The working set is about three times one replica's cache budget: N meshes,
// each with its derived data (prepared mesh, heat-method solver, point distances, IC tensors)
// of D bytes, measured first on one replica, and a budget of N * D / 3 per replica. Then, for
// each router in turn, with every replica restarted (cold caches): the same R ranking requests
// from C clients, spread uniformly over the meshes (fixed seed). Each request ranks a mesh's
// points P against the same points reversed (so source and target are distinct cache entries,
// each looked up once per request, and the best map is the reversal with ICD 0).
//
// Printed: per router, the cache hit rate of those lookups (point distances and IC, summed
// over the replicas), the computations (misses of every derived kind), client-side p50 / p99
// latency, and the wall time. Goal: hit rate >= 2.5x round robin's, lower p50.
//
//   build/bench/cluster_bench [--meshes N] [--requests R] [--clients C] [--subdivisions S]
#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <map>
#include <mutex>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/strings/str_cat.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_hash.h"
#include "core/mesh/mesh_io.h"
#include "server/postgres_mesh_store.h"

namespace fuzzygeo {
namespace {

using client::FuzzyGeoClient;
using Clock = std::chrono::steady_clock;

struct Args {
  int meshes = 36;
  int requests = 1440;
  int clients = 4;
  int subdivisions = 4;  // icosphere: 2562 vertices
};

std::string g_dir;

int Script(const std::string& args) {
  const std::string cmd = std::string("FUZZYGEO_SERVER_BIN='") + FUZZYGEO_SERVER_BINARY +
                          "' bash '" + FUZZYGEO_SOURCE_DIR + "/scripts/cluster.sh' " + args +
                          " >>'" + g_dir + "/bench-script.log' 2>&1";
  return std::system(cmd.c_str());
}

std::map<std::string, std::string> Env() {
  std::map<std::string, std::string> env;
  std::ifstream in(g_dir + "/cluster.env");
  std::string line;
  while (std::getline(in, line)) {
    const size_t eq = line.find('=');
    if (eq != std::string::npos) env[line.substr(0, eq)] = line.substr(eq + 1);
  }
  return env;
}

const std::vector<int32_t> kPoints = {0, 97, 211, 305, 420, 533, 640};

client::v1::RankPermutationsRequest Ranking(const std::string& id) {
  client::v1::RankPermutationsRequest r;
  r.mutable_source()->set_mesh_id(id);
  r.mutable_target()->set_mesh_id(id);
  for (int32_t p : kPoints) r.mutable_source()->add_vertex_ids(p);
  for (auto it = kPoints.rbegin(); it != kPoints.rend(); ++it) r.mutable_target()->add_vertex_ids(*it);
  r.set_top_k(1);
  return r;
}

struct Totals {
  int64_t lookups_hit = 0, lookups = 0;  // point_distances + ic
  int64_t computations = 0;              // misses of every kind but "mesh"
  int64_t cache_bytes = 0;
};

Totals ReplicaTotals(const std::vector<std::string>& replicas) {
  Totals t;
  for (const std::string& r : replicas) {
    FuzzyGeoClient c(r);
    absl::StatusOr<client::v1::GetServerStatsResponse> s = c.GetServerStats();
    if (!s.ok()) {
      std::fprintf(stderr, "cluster_bench: stats of %s: %s\n", r.c_str(),
                   s.status().ToString().c_str());
      continue;
    }
    t.cache_bytes += s->cache_bytes();
    for (const auto& k : s->cache()) {
      if (k.kind() == "point_distances" || k.kind() == "ic") {
        t.lookups_hit += k.hits() + k.waits();
        t.lookups += k.hits() + k.waits() + k.misses();
      }
      if (k.kind() != "mesh") t.computations += k.misses();
    }
  }
  return t;
}

double Percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

struct Phase {
  std::string name;
  int ok = 0, failed = 0;
  double hit_rate = 0, p50 = 0, p99 = 0, seconds = 0;
  int64_t computations = 0;
};

Phase Run(const std::string& name, const std::string& router, const std::vector<std::string>& ids,
          const std::vector<std::string>& replicas, const Args& a) {
  Phase p;
  p.name = name;
  std::mt19937 rng(14);  // the same request sequence for every router
  std::vector<int> order(a.requests);
  std::uniform_int_distribution<int> pick(0, static_cast<int>(ids.size()) - 1);
  for (int& i : order) i = pick(rng);
  std::atomic<int> next{0}, ok{0}, failed{0};
  std::mutex mu;
  std::vector<double> latencies;
  const auto start = Clock::now();
  std::vector<std::thread> threads;
  for (int c = 0; c < a.clients; ++c) {
    threads.emplace_back([&] {
      client::ClientOptions o;
      o.timeout = std::chrono::seconds(120);
      o.max_attempts = 5;
      FuzzyGeoClient client(router, o);
      std::vector<double> mine;
      for (int i; (i = next.fetch_add(1)) < a.requests;) {
        const auto t0 = Clock::now();
        absl::StatusOr<client::v1::RankPermutationsResponse> r =
            client.RankPermutations(Ranking(ids[order[i]]));
        mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
        if (r.ok() && r->results_size() > 0 && r->results(0).score() < 1e-12) {
          ++ok;
        } else {
          ++failed;
          if (!r.ok()) std::fprintf(stderr, "cluster_bench: %s\n", r.status().ToString().c_str());
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
    });
  }
  for (auto& t : threads) t.join();
  p.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  p.ok = ok;
  p.failed = failed;
  p.p50 = Percentile(latencies, 0.5);
  p.p99 = Percentile(latencies, 0.99);
  const Totals t = ReplicaTotals(replicas);
  p.hit_rate = t.lookups > 0 ? static_cast<double>(t.lookups_hit) / t.lookups : 0;
  p.computations = t.computations;
  return p;
}

int Main(const Args& a) {
  char tmpl[] = "/tmp/fuzzygeo-cluster-bench-XXXXXX";
  if (::mkdtemp(tmpl) == nullptr) return 1;
  g_dir = tmpl;
  std::printf("cluster_bench: %d meshes (icosphere %d, noisy), %d requests, %d clients; "
              "cluster in %s\n",
              a.meshes, a.subdivisions, a.requests, a.clients, g_dir.c_str());
  const std::string common = "--threads 1 --log-level warn";
  if (Script("up '" + g_dir + "' --replicas 3 --balance hash -- " + common) != 0 ||
      Script("router '" + g_dir + "' rr round-robin") != 0) {
    std::fprintf(stderr, "cluster_bench: the cluster did not start (see %s/bench-script.log)\n",
                 g_dir.c_str());
    Script("down '" + g_dir + "'");
    return 1;
  }
  std::map<std::string, std::string> env = Env();
  std::vector<std::string> replicas = {env["REPLICA_1"], env["REPLICA_2"], env["REPLICA_3"]};

  // The meshes, uploaded through the router.
  std::vector<std::string> ids;
  {
    FuzzyGeoClient up(env["ROUTER"]);
    for (int i = 0; i < a.meshes; ++i) {
      Mesh m = MakeIcosphere(a.subdivisions);
      std::mt19937 rng(static_cast<uint32_t>(100 + i));
      std::normal_distribution<double> noise(0.0, 0.02);
      for (int v = 0; v < m.num_vertices(); ++v) {
        for (int c = 0; c < 3; ++c) m.vertices(v, c) *= 1.0 + noise(rng);
      }
      absl::StatusOr<client::v1::UploadMeshResponse> r =
          up.UploadBytes(EncodeMeshOff(m), MeshFormat::kOff, absl::StrCat("bench", i));
      if (!r.ok()) {
        std::fprintf(stderr, "cluster_bench: upload: %s\n", r.status().ToString().c_str());
        Script("down '" + g_dir + "'");
        return 1;
      }
      ids.push_back(r->mesh().mesh_id());
    }
  }
  // D: derived bytes per mesh, from six meshes ranked on replica 1 alone (uploads seeded the
  // prepared meshes in the caches of the replicas they went to: restart first).
  auto restart = [&](const std::string& args) {
    Script("replica-args '" + g_dir + "' -- " + args);
    for (int r = 1; r <= 3; ++r) {
      Script(absl::StrCat("replica-stop '", g_dir, "' ", r));
      Script(absl::StrCat("replica-start '", g_dir, "' ", r));
    }
    env = Env();
    replicas = {env["REPLICA_1"], env["REPLICA_2"], env["REPLICA_3"]};
  };
  restart(common);
  int64_t per_mesh = 0;
  {
    FuzzyGeoClient one(replicas[0]);
    for (int i = 0; i < 6; ++i) (void)one.RankPermutations(Ranking(ids[i]));
    per_mesh = ReplicaTotals({replicas[0]}).cache_bytes / 6;
  }
  const int64_t working_set = per_mesh * a.meshes;
  const int64_t budget = working_set / 3;
  std::printf("derived data per mesh D = %.2f MB; working set N * D = %.1f MB; budget per "
              "replica %.1f MB (working set / 3)\n\n",
              per_mesh / 1e6, working_set / 1e6, budget / 1e6);

  // The per-request coherence lookup (MeshStore::Contains, one indexed SELECT) that each
  // request makes per mesh it names, timed against this PostgreSQL.
  double lookup_us = 0;
  {
    absl::StatusOr<std::unique_ptr<server::PostgresMeshStore>> store =
        server::PostgresMeshStore::Open(env["STORE"]);
    if (store.ok()) {
      constexpr int kLookups = 2000;
      const auto t0 = Clock::now();
      for (int i = 0; i < kLookups; ++i) (void)(*store)->Contains(ids[i % ids.size()]);
      lookup_us = std::chrono::duration<double, std::micro>(Clock::now() - t0).count() / kLookups;
    }
  }

  std::vector<Phase> phases;
  for (const auto& [name, key] : {std::pair<std::string, std::string>{"consistent hash", "ROUTER"},
                                  {"round robin", "ROUTER_RR"}}) {
    restart(common + " --cache-bytes " + std::to_string(budget));
    phases.push_back(Run(name, env[key], ids, replicas, a));
  }
  const int down = Script("down '" + g_dir + "'");

  std::printf("| routing | requests ok / failed | cache hit rate | computations | p50 ms | p99 ms "
              "| wall s |\n|---|---|---|---|---|---|---|\n");
  for (const Phase& p : phases) {
    std::printf("| %s | %d / %d | %.1f%% | %lld | %.2f | %.2f | %.1f |\n", p.name.c_str(), p.ok,
                p.failed, 100 * p.hit_rate, static_cast<long long>(p.computations), p.p50, p.p99,
                p.seconds);
  }
  const Phase& h = phases[0];
  const Phase& rr = phases[1];
  std::printf("\nhit rate ratio (hash / round robin) = %.2fx (goal >= 2.5x); p50 %.2f vs %.2f ms "
              "(goal: lower); computations %.2fx fewer\n",
              rr.hit_rate > 0 ? h.hit_rate / rr.hit_rate : 0, h.p50, rr.p50,
              h.computations > 0 ? static_cast<double>(rr.computations) / h.computations : 0);
  std::printf("coherence lookup (MeshStore::Contains on PostgreSQL): %.0f us per mesh named, "
              "sequential\n",
              lookup_us);
  if (down != 0) std::fprintf(stderr, "cluster_bench: a replica did not exit 0 at the end\n");
  return (down == 0 && h.failed == 0 && rr.failed == 0) ? 0 : 1;
}

}  // namespace
}  // namespace fuzzygeo

int main(int argc, char** argv) {
  fuzzygeo::Args a;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string flag = argv[i];
    const int v = std::atoi(argv[i + 1]);
    if (flag == "--meshes") a.meshes = v;
    else if (flag == "--requests") a.requests = v;
    else if (flag == "--clients") a.clients = v;
    else if (flag == "--subdivisions") a.subdivisions = v;
    else {
      std::fprintf(stderr, "usage: cluster_bench [--meshes N] [--requests R] [--clients C] "
                           "[--subdivisions S]\n");
      return 2;
    }
  }
  if (a.meshes < 6 || a.requests < 1 || a.clients < 1 || a.subdivisions < 3) {
    std::fprintf(stderr, "cluster_bench: --meshes >= 6, --requests >= 1, --clients >= 1, "
                         "--subdivisions >= 3 (the points go up to vertex 640)\n");
    return 2;
  }
  return fuzzygeo::Main(a);
}
