// Issue 13's speed and size tables through the real MatchShapes RPC: two SHREC'07 Armadillos
// (~25k vertices) and the same pair subdivided 1 -> 4 (bench_util's SubdivideMidpoint) to ~100k
// and ~400k vertices, each size on fresh fuzzygeo-servers (the binary this build made,
// --store memory, on 127.0.0.1 port 0), so "cold" means meshes the server has not seen:
//
//   1. end to end: upload both meshes (timed apart), MatchShapes with the dense map cold (the
//      first call: every derived datum computed) and warm (the same call again, both meshes'
//      derived data cached; median of --warm calls), per stage from the response's timings;
//   2. per stage, on a second fresh server: MatchShapes without the dense map in the response
//      (spectrum, solver, features, search, and the dense maps that judge the two search
//      directions), then with it (the sparse stages cached, so the dense stage alone);
//   3. the baseline, on a third fresh server, the route before MatchShapes: DetectFeatures on
//      both meshes (m = 10 on the source, m' = 20 on the target) and BeamSearch 10 -> 20 with the
//      server's default scoring, cold and warm. It has no dense map, so the ratio
//      MatchShapes / old route is the whole new call against the old sparse route alone.
//
// Memory is the server's resident peak (VmHWM of /proc/PID/status), reset before each step by
// writing "5" to /proc/PID/clear_refs: a step's peak includes what the server already holds
// (the stored meshes, the cache).
//
//   match_speed_bench [--pair=281,282] [--levels=0,1,2] [--warm=5] [--old_route=1]
//   [--cache_bytes=8589934592] [--server=PATH]
//
// Timing matters: run it under the build lock.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "bench/bench_util.h"
#include "client/client.h"
#include "core/mesh/mesh_data.h"
#include "core/mesh/mesh_io.h"

namespace fuzzygeo::bench {
namespace {

using client::FuzzyGeoClient;
namespace v1 = client::v1;
using Clock = std::chrono::steady_clock;

struct Args {
  std::pair<int, int> pair = {281, 282};
  std::vector<int> levels = {0, 1, 2};
  int warm = 5;
  bool old_route = true;
  int64_t cache_bytes = int64_t{8} << 30;
  std::string server = FUZZYGEO_SERVER_BINARY;
};

double Since(Clock::time_point t) {
  return std::chrono::duration<double>(Clock::now() - t).count();
}
std::string F(double x, const char* format = "%.3f") { return absl::StrFormat(format, x); }

// A fresh server holding the pair: its client, the mesh ids, the upload's time and peak.
struct Session {
  std::unique_ptr<ChildServer> server;
  std::unique_ptr<FuzzyGeoClient> client;
  std::string ids[2];
  double upload_seconds = 0;
  double upload_peak_mb = 0;

  // The server's peak since the last Reset.
  double Peak() const { return ReadProcessMemory(server->pid()).peak_mb; }
  void Reset() const {
    if (!ResetPeakMemory(server->pid())) {
      std::fprintf(stderr, "cannot reset VmHWM of %d (/proc/PID/clear_refs)\n", server->pid());
      std::exit(1);
    }
  }
  // SIGTERM; a server that does not exit cleanly fails the bench (its log says why).
  void Stop() {
    const std::string log = server->log_path();
    if (const int code = server->Stop(); code != 0) {
      std::fprintf(stderr, "the server exited with %d; log: %s\n", code, log.c_str());
      std::exit(1);
    }
  }
};

Session Open(const Args& args, const Mesh (&mesh)[2]) {
  Session s;
  s.server = OrExit(ChildServer::Start(args.server, {"--store", "memory", "--cache-bytes",
                                                     absl::StrCat(args.cache_bytes),
                                                     "--log-level", "warn"}),
                    "start the server");
  s.client = std::make_unique<FuzzyGeoClient>(s.server->address());
  s.Reset();
  const auto t = Clock::now();
  for (int i = 0; i < 2; ++i) {
    s.ids[i] = OrExit(s.client->UploadMesh(mesh[i], absl::StrCat("side", i)), "upload")
                   .mesh()
                   .mesh_id();
  }
  s.upload_seconds = Since(t);
  s.upload_peak_mb = s.Peak();
  return s;
}

struct Call {
  double wall = 0;
  double peak_mb = 0;
  v1::MatchShapesResponse response;
};

Call Match(Session& s, bool dense) {
  v1::MatchShapesRequest q;
  q.set_source_mesh_id(s.ids[0]);
  q.set_target_mesh_id(s.ids[1]);
  q.set_dense(dense);
  Call c;
  s.Reset();
  const auto t = Clock::now();
  client::ShapeMatch m = OrExit(s.client->MatchShapes(q), "MatchShapes");
  c.wall = Since(t);
  c.peak_mb = s.Peak();
  if (dense && static_cast<int>(m.dense_map.size()) != m.response.source_num_vertices()) {
    std::fprintf(stderr, "the dense map does not cover the source\n");
    std::exit(1);
  }
  c.response = std::move(m.response);
  return c;
}

std::string Stages(const v1::MatchStageSeconds& s) {
  return absl::StrFormat("%.3f / %.3f / %.3f / %.3f / %.3f / %.3f", s.spectrum(), s.solver(),
                         s.features(), s.search(), s.dense(), s.proxy());
}

// The old route's three calls: seconds of each and the peak over them.
struct OldRoute {
  double features[2] = {0, 0};
  double search = 0;
  double peak_mb = 0;
  int m = 0, m_target = 0;
  double Total() const { return features[0] + features[1] + search; }
};

OldRoute RunOldRoute(Session& s) {
  OldRoute r;
  std::vector<int32_t> points[2];
  s.Reset();
  for (int i = 0; i < 2; ++i) {
    v1::DetectFeaturesRequest q;
    q.set_mesh_id(s.ids[i]);
    q.set_count(i == 0 ? 10 : 20);
    const auto t = Clock::now();
    client::DetectedFeatures f = OrExit(s.client->DetectFeatures(q), "DetectFeatures");
    r.features[i] = Since(t);
    for (const v1::FeaturePoint& p : f.response.features()) points[i].push_back(p.vertex_id());
  }
  r.m = static_cast<int>(points[0].size());
  r.m_target = static_cast<int>(points[1].size());
  v1::BeamSearchRequest q;
  q.mutable_source()->set_mesh_id(s.ids[0]);
  q.mutable_source()->mutable_vertex_ids()->Add(points[0].begin(), points[0].end());
  q.mutable_target()->set_mesh_id(s.ids[1]);
  q.mutable_target()->mutable_vertex_ids()->Add(points[1].begin(), points[1].end());
  const auto t = Clock::now();
  OrExit(s.client->BeamSearch(q), "BeamSearch");
  r.search = Since(t);
  r.peak_mb = s.Peak();
  return r;
}

// The machine's 1-minute load average (the others' work shows in it: the figures are only
// comparable on a quiet machine, about 2 = this bench's own two threads).
double LoadAverage() {
  double load = -1;
  if (std::FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load) != 1) load = -1;
    std::fclose(f);
  }
  return load;
}

// How far a size's sparse matches are from the original size's (level 0), in units of
// `scale` = sqrt(area of B): each match s -> t is paired with the level-0 match whose source
// is nearest to s (Euclidean; subdivision keeps the original vertices where they were), and
// the distance between the two targets is its error. Mean and largest over the matches.
std::string AgreementWithLevel0(const v1::MatchShapesResponse& r, const Mesh (&mesh)[2],
                                const v1::MatchShapesResponse& r0, const Mesh (&base)[2],
                                double scale) {
  if (r0.best().matches_size() == 0) return "-";
  double sum = 0, worst = 0;
  for (const v1::VertexMatch& m : r.best().matches()) {
    const Eigen::Vector3d xs = mesh[0].vertices.row(m.source_vertex_id());
    const v1::VertexMatch* nearest = nullptr;
    double best = 0;
    for (const v1::VertexMatch& m0 : r0.best().matches()) {
      const double d = (xs - Eigen::Vector3d(base[0].vertices.row(m0.source_vertex_id()))).norm();
      if (nearest == nullptr || d < best) {
        nearest = &m0;
        best = d;
      }
    }
    const double e = (Eigen::Vector3d(mesh[1].vertices.row(m.target_vertex_id())) -
                      Eigen::Vector3d(base[1].vertices.row(nearest->target_vertex_id())))
                         .norm() /
                     scale;
    sum += e;
    worst = std::max(worst, e);
  }
  return absl::StrFormat("%.3f / %.3f", sum / r.best().matches_size(), worst);
}

template <typename T, typename Key>
T Median(std::vector<T> v, Key key) {
  std::sort(v.begin(), v.end(), [&](const T& a, const T& b) { return key(a) < key(b); });
  return v[v.size() / 2];
}

}  // namespace

int Main(int argc, char** argv) {
  Args args;
  if (!ParseFlags(argc, argv,
                  {{"--pair", IntPairFlag(&args.pair)},
                   {"--levels", IntListFlag(&args.levels)},
                   {"--warm", IntFlag(&args.warm)},
                   {"--old_route", BoolFlag(&args.old_route)},
                   {"--cache_bytes", Int64Flag(&args.cache_bytes)},
                   {"--server", StringFlag(&args.server)}},
                  "see the header of match_speed_bench.cc")) {
    return 2;
  }
  if (args.warm < 1) {
    std::fprintf(stderr, "--warm must be >= 1\n");
    return 2;
  }
  Mesh base[2];
  const int ids[2] = {args.pair.first, args.pair.second};
  for (int i = 0; i < 2; ++i) {
    base[i] = OrExit(
        ReadMeshFromFile(absl::StrCat(DataRoot(), "/shrec07/meshes/", ids[i], ".off")), "mesh");
  }
  std::printf("Armadillo %d -> %d through the MatchShapes RPC (fresh servers per size, "
              "--store memory); seconds, server peak resident MB (VmHWM)\n\n",
              ids[0], ids[1]);

  Table end_to_end({"vertices (A / B)", "upload s", "cold: wall s", "cold: total s", "stages s",
                    "cold peak MB", "warm: wall s", "warm: total s", "warm peak MB",
                    "old route cold / warm s", "MatchShapes / old route, cold / warm",
                    "matches vs the original size's, mean / max (sqrt area)",
                    "load average, start / end"});
  v1::MatchShapesResponse level0;  // the first size's cold response
  const double scale_b =
      std::sqrt(OrExit(PrepareMesh(base[1]), "prepare mesh B")->stats.surface_area);
  Table stages({"vertices (A / B)", "step", "seconds", "server peak MB"});
  for (int level : args.levels) {
    Mesh mesh[2] = {base[0], base[1]};
    for (int l = 0; l < level; ++l) {
      for (Mesh& m : mesh) m = SubdivideMidpoint(m);
    }
    const std::string size = absl::StrCat(mesh[0].num_vertices(), " / ", mesh[1].num_vertices());
    std::fprintf(stderr, "%s: end to end\n", size.c_str());
    const double load_start = LoadAverage();

    // 1. End to end, cold then warm.
    Session e2e = Open(args, mesh);
    const Call cold = Match(e2e, /*dense=*/true);
    if (level == args.levels.front()) level0 = cold.response;
    std::vector<Call> warm_calls;
    for (int r = 0; r < args.warm; ++r) warm_calls.push_back(Match(e2e, true));
    const Call warm = Median(warm_calls, [](const Call& c) { return c.wall; });
    double warm_peak = 0;
    for (const Call& c : warm_calls) warm_peak = std::max(warm_peak, c.peak_mb);
    if (warm.response.cache_misses() != 0) {
      std::fprintf(stderr, "warning: %d cache misses in a warm call (raise --cache_bytes)\n",
                   warm.response.cache_misses());
    }
    e2e.Stop();
    stages.AddRow({size, "upload both meshes", F(e2e.upload_seconds), F(e2e.upload_peak_mb, "%.0f")});

    // 2. Per stage: the sparse stages, then the dense stage alone.
    std::fprintf(stderr, "%s: per stage\n", size.c_str());
    Session staged = Open(args, mesh);
    const Call sparse = Match(staged, /*dense=*/false);
    const Call dense = Match(staged, /*dense=*/true);
    staged.Stop();
    const v1::MatchStageSeconds& ss = sparse.response.seconds();
    // Without the dense map in the response the dense maps still judge the two directions.
    stages.AddRow({size,
                   "MatchShapes without dense, cold (spectrum / solver / features / search / "
                   "dense maps judging the directions)",
                   absl::StrFormat("%.3f (%.3f / %.3f / %.3f / %.3f / %.3f)", sparse.wall,
                                   ss.spectrum(), ss.solver(), ss.features(), ss.search(),
                                   ss.dense()),
                   F(sparse.peak_mb, "%.0f")});
    stages.AddRow({size, "then with dense (sparse cached; dense stage / search)",
                   absl::StrFormat("%.3f (%.3f / %.3f)", dense.wall,
                                   dense.response.seconds().dense(),
                                   dense.response.seconds().search()),
                   F(dense.peak_mb, "%.0f")});
    stages.AddRow({size, "MatchShapes with dense, cold (one call)", F(cold.wall),
                   F(cold.peak_mb, "%.0f")});
    stages.AddRow({size, "MatchShapes with dense, warm (median)", F(warm.wall),
                   F(warm_peak, "%.0f")});

    // 3. The old route, cold then warm.
    std::string old_cell = "-", ratio_cell = "-";
    if (args.old_route) {
      std::fprintf(stderr, "%s: old route\n", size.c_str());
      Session old = Open(args, mesh);
      const OldRoute old_cold = RunOldRoute(old);
      std::vector<OldRoute> old_warm_runs;
      for (int r = 0; r < std::min(args.warm, 3); ++r) old_warm_runs.push_back(RunOldRoute(old));
      const OldRoute old_warm = Median(old_warm_runs, [](const OldRoute& o) { return o.Total(); });
      old.Stop();
      old_cell = absl::StrFormat("%.3f / %.3f", old_cold.Total(), old_warm.Total());
      ratio_cell = absl::StrFormat("%.2f / %.3f", cold.wall / old_cold.Total(),
                                   warm.wall / old_warm.Total());
      for (const auto& [name, o] : {std::pair{"cold", &old_cold}, std::pair{"warm", &old_warm}}) {
        stages.AddRow({size,
                       absl::StrFormat("old route, %s: DetectFeatures A (m %d) / B (m' %d) / "
                                       "BeamSearch %d -> %d",
                                       name, o->m, o->m_target, o->m, o->m_target),
                       absl::StrFormat("%.3f (%.3f / %.3f / %.3f)", o->Total(), o->features[0],
                                       o->features[1], o->search),
                       F(o->peak_mb, "%.0f")});
      }
    }
    end_to_end.AddRow({size, F(e2e.upload_seconds), F(cold.wall),
                       F(cold.response.seconds().total()), Stages(cold.response.seconds()),
                       F(cold.peak_mb, "%.0f"), F(warm.wall), F(warm.response.seconds().total()),
                       F(warm_peak, "%.0f"), old_cell, ratio_cell,
                       args.levels.front() == 0
                           ? AgreementWithLevel0(cold.response, mesh, level0, base, scale_b)
                           : std::string("-"),
                       absl::StrFormat("%.1f / %.1f", load_start, LoadAverage())});
  }
  std::printf("stages s = spectrum / solver / features / search / dense / proxy (the cold "
              "response's timings); wall = the client's, dense map received\n\n");
  end_to_end.Print();
  std::printf("\n");
  stages.Print();
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
