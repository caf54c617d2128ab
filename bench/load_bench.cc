// Load generator over loopback: C concurrent clients, each with its own channel, send a fixed
// mix of RPCs to one fuzzygeo-server for D seconds (or until a request cap), each call with its
// own deadline. Reports requests, throughput, p50/p99 latency per RPC and overall, errors by
// status code, the cache's own accounting (GetServerStats, sampled each second), and the
// server's peak resident memory against the cache budget (VmHWM from /proc/PID/status at the
// end, and VmRSS sampled every 100 ms).
//
//   load_bench [--clients 64] [--seconds 60] [--max-requests 2000000] [--cache-mb 256]
//              [--threads N] [--deadline-ms 30000] [--seed 1]
//              [--server-binary PATH | --address HOST:PORT [--server-pid PID]]
//
// By default it starts the fuzzygeo-server this build made (--store memory, --log-level warn,
// --cache-bytes from --cache-mb) on 127.0.0.1 port 0 and stops it at the end. With --address
// it loads a running server instead (RSS only with --server-pid).
//
// Meshes (generated, ~2-2.6k vertices each): two 8-arm stars (the search requests map tips of
// one onto tips of the other), an icosphere, a torus and a grid.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <mutex>
#include <numeric>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "client/client.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::bench {
namespace {

using client::FuzzyGeoClient;
namespace v1 = client::v1;
using Clock = std::chrono::steady_clock;

struct Options {
  int clients = 64;
  double seconds = 60;
  int64_t max_requests = 2'000'000;
  int64_t cache_mb = 256;
  int threads = 0;  // server compute threads; 0 = the server default (the cores)
  int deadline_ms = 30'000;
  uint64_t seed = 1;
  std::string server_binary = FUZZYGEO_SERVER_BINARY;
  std::string address;
  pid_t server_pid = -1;
};

// ------------------------------------------------------------------------------ the server

struct Server {
  pid_t pid = -1;
  std::string address;
};

// Starts the server with stdout on a pipe and waits for its "listening on HOST:PORT" line.
absl::StatusOr<Server> StartServer(const Options& o) {
  int out[2];
  if (::pipe(out) != 0) return absl::InternalError("pipe failed");
  std::vector<std::string> args = {o.server_binary, "--store", "memory", "--listen",
                                   "127.0.0.1:0", "--cache-bytes",
                                   std::to_string(o.cache_mb << 20), "--log-level", "warn"};
  if (o.threads > 0) {
    args.push_back("--threads");
    args.push_back(std::to_string(o.threads));
  }
  const pid_t pid = ::fork();
  if (pid == 0) {
    ::dup2(out[1], 1);
    ::close(out[0]);
    ::close(out[1]);
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    ::execv(argv[0], argv.data());
    std::_Exit(127);
  }
  ::close(out[1]);
  std::string text;
  char buf[256];
  while (text.find('\n') == std::string::npos) {
    const ssize_t n = ::read(out[0], buf, sizeof(buf));
    if (n <= 0) break;
    text.append(buf, static_cast<size_t>(n));
  }
  ::close(out[0]);  // the server writes nothing else to stdout
  const size_t at = text.find("listening on ");
  if (at == std::string::npos) {
    ::kill(pid, SIGKILL);
    ::waitpid(pid, nullptr, 0);
    return absl::UnavailableError(absl::StrCat("the server did not start: ", o.server_binary));
  }
  Server s;
  s.pid = pid;
  s.address = text.substr(at + 13, text.find('\n', at) - at - 13);
  return s;
}

// VmRSS and VmHWM of a process, in bytes (0 when unreadable).
struct Rss {
  int64_t rss = 0, hwm = 0;
};
Rss ReadRss(pid_t pid) {
  Rss r;
  std::ifstream in(absl::StrCat("/proc/", pid, "/status"));
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmRSS:", 0) == 0) r.rss = std::atoll(line.c_str() + 6) * 1024;
    if (line.rfind("VmHWM:", 0) == 0) r.hwm = std::atoll(line.c_str() + 6) * 1024;
  }
  return r;
}

double Mb(int64_t bytes) { return static_cast<double>(bytes) / (1 << 20); }

// ------------------------------------------------------------------------------ the workload

struct Inputs {
  std::vector<std::string> ids;          // all meshes
  std::vector<int> num_vertices;         // per mesh
  std::string star_a, star_b;            // the search pair
  std::vector<int32_t> tips_a, tips_b;   // 8 each, arm i of a <-> arm i of b
};

enum Rpc { kHealth, kGetMesh, kDistance, kFuzzy, kIc, kRank, kBeam, kFeatures, kNumRpcs };
constexpr const char* kRpcNames[kNumRpcs] = {
    "Health",       "GetMesh (info)",          "GetDistanceFields (2 sources)",
    "GetFuzzyGeodesic (pair)", "GetIntersectionConfiguration (m=5)",
    "RankPermutations (exact, m=5)", "BeamSearch (5 -> 8)", "DetectFeatures (5 points)"};
// Percent of requests; they sum to 100.
constexpr int kWeights[kNumRpcs] = {10, 10, 20, 20, 10, 10, 10, 10};

absl::StatusOr<Inputs> Upload(FuzzyGeoClient& c) {
  Inputs in;
  const auto dirs = IcosahedronDirections();
  const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
  const StarShape a = MakeStar(arms, {1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4}, 0.5, 4);
  const StarShape b = MakeStar(arms, {1.1, 1.3, 1.4, 1.5, 1.9, 2.0, 2.3, 2.4}, 0.5, 4);
  const std::vector<std::pair<std::string, Mesh>> meshes = {
      {"star-a", a.mesh},
      {"star-b", b.mesh},
      {"icosphere4", MakeIcosphere(4)},
      {"torus", MakeTorus(1.0, 0.35, 64, 32)},
      {"grid", MakeGrid(50, 50, 2.0, 2.0)}};
  for (const auto& [name, mesh] : meshes) {
    absl::StatusOr<v1::UploadMeshResponse> r = c.UploadBytes(EncodeMeshOff(mesh), MeshFormat::kOff, name);
    if (!r.ok()) return r.status();
    in.ids.push_back(r->mesh().mesh_id());
    in.num_vertices.push_back(mesh.num_vertices());
  }
  in.star_a = in.ids[0];
  in.star_b = in.ids[1];
  in.tips_a.assign(a.tips.begin(), a.tips.end());
  in.tips_b.assign(b.tips.begin(), b.tips.end());
  return in;
}

// 5 of the 8 arms (56 subsets, so the IC cache sees a bounded set of keys).
std::vector<int> FiveArms(std::mt19937_64& r) {
  std::vector<int> arms(8);
  std::iota(arms.begin(), arms.end(), 0);
  std::shuffle(arms.begin(), arms.end(), r);
  arms.resize(5);
  std::sort(arms.begin(), arms.end());
  return arms;
}

// One request of kind `rpc`, with random parameters from a bounded pool.
absl::Status Call(FuzzyGeoClient& c, Rpc rpc, const Inputs& in, std::mt19937_64& r) {
  const int mesh = static_cast<int>(r() % in.ids.size());
  const std::string& id = in.ids[mesh];
  // 16 candidate points per mesh, spread over its vertex ids.
  auto point = [&] {
    return static_cast<int32_t>((r() % 16) * (in.num_vertices[mesh] - 1) / 15);
  };
  switch (rpc) {
    case kHealth: {
      absl::StatusOr<bool> ok = c.CheckHealth();
      if (!ok.ok()) return ok.status();
      return *ok ? absl::OkStatus() : absl::UnavailableError("health: NOT_SERVING");
    }
    case kGetMesh: return c.GetMesh(id).status();
    case kDistance: {
      v1::GetDistanceFieldsRequest q;
      q.set_mesh_id(id);
      q.add_source_vertex_ids(point());
      q.add_source_vertex_ids(point());
      return c.GetDistanceFields(q).status();
    }
    case kFuzzy: {
      v1::GetFuzzyGeodesicRequest q;
      q.set_mesh_id(id);
      int32_t p = point(), s = point();
      while (s == p) s = point();
      q.add_vertex_ids(p);
      q.add_vertex_ids(s);
      return c.GetFuzzyGeodesic(q).status();
    }
    case kIc: {
      v1::GetIntersectionConfigurationRequest q;
      q.set_mesh_id(r() % 2 ? in.star_a : in.star_b);
      for (int arm : FiveArms(r)) q.add_vertex_ids(in.tips_a[arm]);
      // tips_a are vertex ids of star a; both stars share the icosphere's vertex order and the
      // tips lie on the same icosahedron vertices, so they are valid on star b too.
      return c.GetIntersectionConfiguration(q).status();
    }
    case kRank: {
      v1::RankPermutationsRequest q;
      const std::vector<int> arms = FiveArms(r);
      q.mutable_source()->set_mesh_id(in.star_a);
      q.mutable_target()->set_mesh_id(in.star_b);
      for (int arm : arms) {
        q.mutable_source()->add_vertex_ids(in.tips_a[arm]);
        q.mutable_target()->add_vertex_ids(in.tips_b[arm]);
      }
      q.set_top_k(4);
      q.set_search(v1::SEARCH_METHOD_EXACT);
      return c.RankPermutations(q).status();
    }
    case kBeam: {
      v1::BeamSearchRequest q;
      q.mutable_source()->set_mesh_id(in.star_a);
      q.mutable_target()->set_mesh_id(in.star_b);
      for (int arm : FiveArms(r)) q.mutable_source()->add_vertex_ids(in.tips_a[arm]);
      for (int32_t t : in.tips_b) q.mutable_target()->add_vertex_ids(t);
      q.set_top_k(4);
      return c.BeamSearch(q).status();
    }
    case kFeatures: {
      v1::DetectFeaturesRequest q;
      q.set_mesh_id(id);
      q.set_count(5);
      return c.DetectFeatures(q).status();
    }
    default: return absl::InternalError("unknown rpc");
  }
}

double Percentile(std::vector<double>& v, double q) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

struct PerRpc {
  std::vector<double> ms;
  std::map<absl::StatusCode, int64_t> errors;
  std::map<absl::StatusCode, std::string> example;  // the first message per code
};

int Usage() {
  std::fprintf(stderr,
               "usage: load_bench [--clients N] [--seconds S] [--max-requests N] [--cache-mb MB] "
               "[--threads N] [--deadline-ms MS] [--seed N] [--server-binary PATH | --address "
               "HOST:PORT [--server-pid PID]]\n");
  return 2;
}

}  // namespace

int Main(int argc, char** argv) {
  Options o;
  for (int i = 1; i < argc; ++i) {
    const std::string flag = argv[i];
    if (i + 1 >= argc) return Usage();
    const char* v = argv[++i];
    if (flag == "--clients") o.clients = std::atoi(v);
    else if (flag == "--seconds") o.seconds = std::atof(v);
    else if (flag == "--max-requests") o.max_requests = std::atoll(v);
    else if (flag == "--cache-mb") o.cache_mb = std::atoll(v);
    else if (flag == "--threads") o.threads = std::atoi(v);
    else if (flag == "--deadline-ms") o.deadline_ms = std::atoi(v);
    else if (flag == "--seed") o.seed = std::strtoull(v, nullptr, 10);
    else if (flag == "--server-binary") o.server_binary = v;
    else if (flag == "--address") o.address = v;
    else if (flag == "--server-pid") o.server_pid = std::atoi(v);
    else return Usage();
  }
  if (o.clients < 1 || o.seconds <= 0 || o.max_requests < 1 || o.cache_mb < 0 ||
      o.deadline_ms < 1) {
    return Usage();
  }
  Server server;
  if (o.address.empty()) {
    absl::StatusOr<Server> s = StartServer(o);
    if (!s.ok()) {
      std::fprintf(stderr, "%s\n", s.status().ToString().c_str());
      return 1;
    }
    server = *s;
  } else {
    server.address = o.address;
    server.pid = o.server_pid;
  }

  client::ClientOptions copt;
  copt.timeout = std::chrono::milliseconds(o.deadline_ms);
  FuzzyGeoClient setup(server.address, copt);
  absl::StatusOr<Inputs> in = Upload(setup);
  if (!in.ok()) {
    std::fprintf(stderr, "upload failed: %s\n", in.status().ToString().c_str());
    if (o.address.empty()) ::kill(server.pid, SIGKILL);
    return 1;
  }
  absl::StatusOr<v1::GetServerStatsResponse> before = setup.GetServerStats();
  const int64_t budget = before.ok() ? before->cache_budget_bytes() : (o.cache_mb << 20);
  const Rss idle = server.pid > 0 ? ReadRss(server.pid) : Rss{};

  // RSS sampler.
  std::atomic<bool> done{false};
  std::atomic<int64_t> max_sampled_rss{idle.rss}, max_cache_bytes{0};
  // The server's own breakdown (GetServerStats.memory) at its largest resident size sampled.
  v1::GetServerStatsResponse peak_stats;
  std::thread sampler([&] {
    FuzzyGeoClient stats_client(server.address, copt);
    for (int tick = 0; !done; ++tick) {
      if (server.pid > 0) {
        const Rss r = ReadRss(server.pid);
        if (r.rss > max_sampled_rss) max_sampled_rss = r.rss;
      }
      if (tick % 10 == 0) {  // the cache's own accounting, once a second
        absl::StatusOr<v1::GetServerStatsResponse> s = stats_client.GetServerStats();
        if (s.ok() && s->cache_bytes() > max_cache_bytes) max_cache_bytes = s->cache_bytes();
        if (s.ok() && s->memory().resident_bytes() > peak_stats.memory().resident_bytes()) {
          peak_stats = *s;
        }
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(100));
    }
  });

  std::vector<int> table;  // weighted choice
  for (int k = 0; k < kNumRpcs; ++k) table.insert(table.end(), kWeights[k], k);
  std::atomic<int64_t> issued{0};
  std::vector<PerRpc> results(kNumRpcs);
  std::mutex mu;
  const auto t0 = Clock::now();
  const auto until = t0 + std::chrono::duration_cast<Clock::duration>(
                              std::chrono::duration<double>(o.seconds));
  std::vector<std::thread> clients;
  for (int k = 0; k < o.clients; ++k) {
    clients.emplace_back([&, k] {
      std::mt19937_64 r(o.seed * 1000003 + k);
      FuzzyGeoClient c(server.address, copt);
      std::vector<PerRpc> mine(kNumRpcs);
      while (Clock::now() < until && issued.fetch_add(1) < o.max_requests) {
        const Rpc rpc = static_cast<Rpc>(table[r() % table.size()]);
        const auto s0 = Clock::now();
        const absl::Status status = Call(c, rpc, *in, r);
        mine[rpc].ms.push_back(std::chrono::duration<double, std::milli>(Clock::now() - s0).count());
        if (!status.ok() && mine[rpc].errors[status.code()]++ == 0) {
          mine[rpc].example[status.code()] = std::string(status.message());
        }
      }
      std::lock_guard<std::mutex> lock(mu);
      for (int j = 0; j < kNumRpcs; ++j) {
        results[j].ms.insert(results[j].ms.end(), mine[j].ms.begin(), mine[j].ms.end());
        for (auto [code, n] : mine[j].errors) results[j].errors[code] += n;
        for (auto& [code, m] : mine[j].example) results[j].example.emplace(code, m);
      }
    });
  }
  for (auto& t : clients) t.join();
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  done = true;
  sampler.join();
  const Rss end = server.pid > 0 ? ReadRss(server.pid) : Rss{};
  absl::StatusOr<v1::GetServerStatsResponse> after = setup.GetServerStats();

  // ---------------------------------------------------------------------------- report
  std::printf("## Load: %d clients, %.0f s, cache budget %.0f MB, deadline %d ms per call\n\n",
              o.clients, o.seconds, Mb(budget), o.deadline_ms);
  Table t({"RPC", "weight %", "requests", "errors", "p50 ms", "p99 ms", "max ms"});
  std::vector<double> all;
  std::map<absl::StatusCode, int64_t> errors;
  int64_t total = 0, total_errors = 0;
  for (int k = 0; k < kNumRpcs; ++k) {
    PerRpc& p = results[k];
    int64_t e = 0;
    for (auto [code, n] : p.errors) {
      e += n;
      errors[code] += n;
    }
    total += static_cast<int64_t>(p.ms.size());
    total_errors += e;
    all.insert(all.end(), p.ms.begin(), p.ms.end());
    const double max = p.ms.empty() ? 0 : *std::max_element(p.ms.begin(), p.ms.end());
    t.AddRow({kRpcNames[k], std::to_string(kWeights[k]), std::to_string(p.ms.size()),
              std::to_string(e), absl::StrFormat("%.2f", Percentile(p.ms, 0.5)),
              absl::StrFormat("%.2f", Percentile(p.ms, 0.99)), absl::StrFormat("%.1f", max)});
  }
  const double all_max = all.empty() ? 0 : *std::max_element(all.begin(), all.end());
  t.AddRow({"**all**", "100", std::to_string(total), std::to_string(total_errors),
            absl::StrFormat("%.2f", Percentile(all, 0.5)),
            absl::StrFormat("%.2f", Percentile(all, 0.99)), absl::StrFormat("%.1f", all_max)});
  t.Print();
  std::string codes;
  std::map<absl::StatusCode, std::string> examples;
  for (const PerRpc& p : results) examples.insert(p.example.begin(), p.example.end());
  for (auto [code, n] : errors) {
    absl::StrAppend(&codes, codes.empty() ? "" : ", ", absl::StatusCodeToString(code), " ", n,
                    " (e.g. \"", examples[code].substr(0, 120), "\")");
  }
  std::printf("\ntotal %lld requests in %.1f s = %.1f req/s; errors: %s\n",
              static_cast<long long>(total), secs, total / secs,
              codes.empty() ? "none" : codes.c_str());
  if (after.ok()) {
    int64_t evictions = 0, misses = 0, hits = 0, reclaimed = 0;
    for (const auto& k : after->cache()) {
      evictions += k.evictions();
      reclaimed += k.reclaimed();
      misses += k.misses();
      hits += k.hits();
    }
    if (after->cache_bytes() > max_cache_bytes) max_cache_bytes = after->cache_bytes();
    std::printf("cache: %.1f MB held at the end, at most %.1f MB (sampled each second) of the "
                "%.0f MB budget; %lld hits (%lld of them evicted values still in use, taken "
                "back), %lld computations, %lld evictions\n",
                Mb(after->cache_bytes()), Mb(max_cache_bytes.load()), Mb(budget),
                static_cast<long long>(hits), static_cast<long long>(reclaimed),
                static_cast<long long>(misses), static_cast<long long>(evictions));
  }
  if (server.pid > 0) {
    const int64_t peak = std::max(end.hwm, max_sampled_rss.load());
    std::printf("server RSS: %.1f MB after the uploads, %.1f MB at the end, sampled max %.1f "
                "MB, VmHWM %.1f MB\n",
                Mb(idle.rss), Mb(end.rss), Mb(max_sampled_rss.load()), Mb(end.hwm));
    std::printf("peak RSS = %.1f MB = budget %.0f MB + %.1f MB\n", Mb(peak), Mb(budget),
                Mb(peak - budget));
    std::printf("peak RSS = %.1f MB = largest cache content seen %.1f MB + %.1f MB\n", Mb(peak),
                Mb(max_cache_bytes.load()), Mb(peak - max_cache_bytes.load()));
  }
  if (peak_stats.memory().resident_bytes() > 0) {
    // Resident = file-backed + thread stacks + anonymous; anonymous = the cache's values + the
    // rest of the heap in use + what the allocator holds free (and other private pages).
    const v1::ProcessMemoryStats& m = peak_stats.memory();
    const int64_t cache = peak_stats.cache_bytes();
    int64_t held_evicted = 0;
    std::string held_kinds;
    for (const v1::CacheKindStats& k : peak_stats.cache()) {
      if (k.evicted_in_use() == 0) continue;
      held_evicted += k.evicted_in_use_bytes();
      absl::StrAppendFormat(&held_kinds, "%s%d %s %.1f MB", held_kinds.empty() ? "" : ", ",
                            k.evicted_in_use(), k.kind(), Mb(k.evicted_in_use_bytes()));
    }
    const int64_t other_in_use =
        std::max<int64_t>(0, m.allocator_in_use_bytes() - cache - held_evicted);
    const int64_t free_resident =
        std::max<int64_t>(0, m.anonymous_bytes() - m.allocator_in_use_bytes());
    std::printf("\nThe server's resident memory at its largest sample (GetServerStats.memory, "
                "once a second):\n\n");
    Table b({"part", "MB"});
    b.AddRow({"resident", absl::StrFormat("%.1f", Mb(m.resident_bytes()))});
    b.AddRow({"  cache values (the cache's accounting)", absl::StrFormat("%.1f", Mb(cache))});
    b.AddRow({absl::StrCat("  evicted values requests still hold",
                           held_kinds.empty() ? "" : absl::StrCat(" (", held_kinds, ")")),
              absl::StrFormat("%.1f", Mb(held_evicted))});
    b.AddRow({"  other heap in use outside the cache (gRPC buffers, requests in flight)",
              absl::StrFormat("%.1f", Mb(other_in_use))});
    b.AddRow({"  heap held free by the allocator, and other private pages",
              absl::StrFormat("%.1f", Mb(free_resident))});
    b.AddRow({absl::StrCat("  thread stacks (", m.threads(), " threads)"),
              absl::StrFormat("%.1f", Mb(m.thread_stack_bytes()))});
    b.AddRow({"  binary and libraries (file-backed)",
              absl::StrFormat("%.1f", Mb(m.file_backed_bytes()))});
    b.AddRow({"overhead over the cache values",
              absl::StrFormat("%.1f", Mb(m.resident_bytes() - cache))});
    b.Print();
  }
  if (o.address.empty()) {
    ::kill(server.pid, SIGTERM);
    ::waitpid(server.pid, nullptr, 0);
  }
  return total_errors == 0 ? 0 : 1;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
