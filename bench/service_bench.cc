// Service benchmark over loopback: RankPermutations (m = 8, ICD, exact search) cold (a fresh
// server: mesh preparation, distance solver, point distances and IC tensors computed) versus
// cached (IC tensors in the cache, only the search runs), and throughput with 16 concurrent
// clients. The server runs in this process on 127.0.0.1 port 0 with the memory store; all
// figures come from one run so the ratios can be trusted.
//
//   service_bench [--data DIR] [--repeats N]
// Uses SHREC'07 octopus meshes 121/122 and their tip landmarks when available, else two
// generated star shapes.
#include <grpcpp/grpcpp.h>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <thread>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "client/client.h"
#include "core/eval/landmarks.h"
#include "core/mesh/generators.h"
#include "core/mesh/mesh_io.h"
#include "core/util/file_util.h"
#include "server/derived_cache.h"
#include "server/mesh_store.h"
#include "server/request_handler.h"
#include "server/service.h"

namespace fuzzygeo::bench {
namespace {

using client::FuzzyGeoClient;
using Clock = std::chrono::steady_clock;

struct InProcessServer {
  explicit InProcessServer(int threads)
      : cache(int64_t{1} << 30), handler(&store, &cache, threads),
        service(&handler, std::chrono::seconds(600)) {
    grpc::ServerBuilder b;
    b.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &port);
    b.RegisterService(&service);
    b.SetMaxReceiveMessageSize(64 << 20);
    b.SetMaxSendMessageSize(64 << 20);
    server = b.BuildAndStart();
  }
  ~InProcessServer() { server->Shutdown(); }
  std::string address() const { return absl::StrCat("127.0.0.1:", port); }

  server::MemoryMeshStore store;
  server::DerivedCache cache;
  server::RequestHandler handler;
  server::FuzzyGeoService service;
  std::unique_ptr<grpc::Server> server;
  int port = 0;
};

struct Input {
  std::string name;
  std::string a_bytes, b_bytes;
  std::vector<int32_t> a_points, b_points;
};

Input LoadInput(const std::string& data) {
  Input in;
  const std::string dir = data + "/shrec07";
  if (FileExists(dir + "/meshes/121.off")) {
    in.name = "SHREC'07 octopus 121 -> 122, 8 tips";
    in.a_bytes = *ReadFileBytes(dir + "/meshes/121.off");
    in.b_bytes = *ReadFileBytes(dir + "/meshes/122.off");
    const std::vector<int> rows = {2, 4, 6, 8, 10, 12, 14, 16};
    for (int id : {121, 122}) {
      auto lm = ReadLandmarkVertexIds(absl::StrCat(dir, "/gt/", id, ".vts"));
      auto pts = SelectLandmarks(*lm, rows);
      (id == 121 ? in.a_points : in.b_points).assign(pts->begin(), pts->end());
    }
    return in;
  }
  in.name = "generated 8-arm stars";
  const auto dirs = IcosahedronDirections();
  const std::vector<Eigen::Vector3d> arms(dirs.begin(), dirs.begin() + 8);
  const StarShape a = MakeStar(arms, {1.0, 1.2, 1.4, 1.6, 1.8, 2.0, 2.2, 2.4}, 0.5, 4);
  const StarShape b = MakeStar(arms, {1.1, 1.3, 1.4, 1.5, 1.9, 2.0, 2.3, 2.4}, 0.5, 4);
  in.a_bytes = EncodeMeshOff(a.mesh);
  in.b_bytes = EncodeMeshOff(b.mesh);
  in.a_points.assign(a.tips.begin(), a.tips.end());
  in.b_points.assign(b.tips.begin(), b.tips.end());
  return in;
}

double Percentile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, static_cast<size_t>(q * (v.size() - 1) + 0.5))];
}

}  // namespace

int Main(int argc, char** argv) {
  spdlog::set_level(spdlog::level::warn);  // no per-request log lines in the tables
  std::string data = DataRoot();
  int repeats = 30;
  for (int i = 1; i + 1 < argc; ++i) {
    if (std::strcmp(argv[i], "--data") == 0) data = argv[++i];
    if (std::strcmp(argv[i], "--repeats") == 0) repeats = std::atoi(argv[++i]);
  }
  const Input in = LoadInput(data);
  const int threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::printf("## RankPermutations over loopback: %s, ICD, exact top-16 (%d compute threads)\n\n",
              in.name.c_str(), threads);

  auto request_for = [&](const std::string& a, const std::string& b) {
    client::v1::RankPermutationsRequest r;
    r.mutable_source()->set_mesh_id(a);
    r.mutable_source()->mutable_vertex_ids()->Add(in.a_points.begin(), in.a_points.end());
    r.mutable_target()->set_mesh_id(b);
    r.mutable_target()->mutable_vertex_ids()->Add(in.b_points.begin(), in.b_points.end());
    r.set_top_k(16);
    r.set_search(client::v1::SEARCH_METHOD_EXACT);
    return r;
  };

  // Cold: a fresh server each time (upload excluded from the timing).
  std::vector<double> cold;
  for (int i = 0; i < std::max(3, repeats / 10); ++i) {
    InProcessServer s(threads);
    FuzzyGeoClient c(s.address());
    const std::string a = c.UploadBytes(in.a_bytes, MeshFormat::kOff, "a")->mesh().mesh_id();
    const std::string b = c.UploadBytes(in.b_bytes, MeshFormat::kOff, "b")->mesh().mesh_id();
    const auto t0 = Clock::now();
    auto r = c.RankPermutations(request_for(a, b));
    cold.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    if (!r.ok()) {
      std::fprintf(stderr, "RankPermutations failed: %s\n", r.status().ToString().c_str());
      return 1;
    }
  }

  InProcessServer s(threads);
  FuzzyGeoClient c(s.address());
  const std::string a = c.UploadBytes(in.a_bytes, MeshFormat::kOff, "a")->mesh().mesh_id();
  const std::string b = c.UploadBytes(in.b_bytes, MeshFormat::kOff, "b")->mesh().mesh_id();
  const auto request = request_for(a, b);
  (void)c.RankPermutations(request);  // warm the cache
  std::vector<double> cached;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    (void)c.RankPermutations(request);
    cached.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  // A trivial RPC, for the transport's own share.
  std::vector<double> stats;
  for (int i = 0; i < repeats; ++i) {
    const auto t0 = Clock::now();
    (void)c.GetServerStats();
    stats.push_back(std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
  }
  Table t({"request", "n", "p50 ms", "p90 ms", "max ms", "vs cached p50"});
  const double cached_p50 = Percentile(cached, 0.5);
  auto row = [&](const char* name, const std::vector<double>& v) {
    t.AddRow({name, std::to_string(v.size()), absl::StrFormat("%.2f", Percentile(v, 0.5)),
              absl::StrFormat("%.2f", Percentile(v, 0.9)),
              absl::StrFormat("%.2f", *std::max_element(v.begin(), v.end())),
              absl::StrFormat("%.2fx", Percentile(v, 0.5) / cached_p50)});
  };
  row("RankPermutations, cold server", cold);
  row("RankPermutations, cached IC", cached);
  row("GetServerStats (transport only)", stats);
  t.Print();

  // Throughput: 16 clients, each its own channel, for ~3 s.
  std::printf("\n## Throughput, 16 concurrent clients, cached RankPermutations\n\n");
  std::atomic<int64_t> done{0}, errors{0};
  std::vector<double> latencies;
  std::mutex mu;
  const auto until = Clock::now() + std::chrono::seconds(3);
  const auto t0 = Clock::now();
  std::vector<std::thread> clients;
  for (int k = 0; k < 16; ++k) {
    clients.emplace_back([&] {
      FuzzyGeoClient ck(s.address());
      std::vector<double> mine;
      while (Clock::now() < until) {
        const auto r0 = Clock::now();
        auto r = ck.RankPermutations(request);
        mine.push_back(std::chrono::duration<double, std::milli>(Clock::now() - r0).count());
        (r.ok() ? done : errors)++;
      }
      std::lock_guard<std::mutex> lock(mu);
      latencies.insert(latencies.end(), mine.begin(), mine.end());
    });
  }
  for (auto& th : clients) th.join();
  const double secs = std::chrono::duration<double>(Clock::now() - t0).count();
  Table tp({"clients", "requests", "errors", "requests/s", "p50 ms", "p99 ms"});
  tp.AddRow({"16", std::to_string(done.load()), std::to_string(errors.load()),
             absl::StrFormat("%.1f", done.load() / secs),
             absl::StrFormat("%.2f", Percentile(latencies, 0.5)),
             absl::StrFormat("%.2f", Percentile(latencies, 0.99))});
  tp.Print();
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
