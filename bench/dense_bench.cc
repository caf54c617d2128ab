// The dense map on the SHREC'07 manifests, in process (no server), scored by the benchmark
// protocol of Blended Intrinsic Maps (core/eval/dense_benchmark.h).
//
//   dense_bench [--manifests=human-extremities,...] [--cache=DIR] [--truth=heat|dijkstra]
//               [--sparse=gt] [--init=geodesic|fmap] [--k_start=10] [--k_end=100]
//               [--k_step=5] [--weight=10] [--samples=2000] [--commutativity=0.01] [--pin=1]
//               [--proxy=0] [--pair_stride=1] [--json=FILE] [--svg=FILE] [--per_pair]
//
// --proxy=N runs everything on decimated proxies of about N vertices (core/match/dense_proxy.h)
// and scores the lifted map at full resolution. --cache keeps each mesh's eigenbasis and landmark distance fields as .npy files (derived from
// the licensed meshes: keep the folder outside the repository). --pair_stride=N scores every
// N-th pair of each manifest (for quick sweeps; the figures are then on a subset).
// Prints one Markdown table row per manifest; --json writes {"manifests": [...]} in the format of
// issue 13, --svg the error curves.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "bench/bench_util.h"
#include "bench/dense_eval.h"
#include "core/eval/benchmark_error.h"
#include "core/util/file_util.h"

namespace fuzzygeo::bench {
namespace {

using Clock = std::chrono::steady_clock;

bool Flag(const char* arg, const char* name, std::string* value) {
  const size_t n = std::strlen(name);
  if (std::strncmp(arg, name, n) != 0 || arg[n] != '=') return false;
  *value = arg + n + 1;
  return true;
}

int CategoryNumber(int id) {
  if (id <= 20) return 1;
  if (id >= 81 && id <= 100) return 5;
  if (id >= 121 && id <= 140) return 7;
  if (id >= 181 && id <= 200) return 10;
  if (id >= 281 && id <= 300) return 15;
  if (id >= 381 && id <= 400) return 20;
  return (id - 1) / 20 + 1;
}

std::string Fractions(const std::vector<double>& errors) {
  const std::vector<double> f = FractionWithin(errors, kDenseThresholds);
  return absl::StrFormat("%.3f / %.3f / %.3f", f[0], f[1], f[2]);
}

struct Args {
  std::vector<std::string> manifests = {"human-extremities", "ant-extremities", "hand-tips",
                                        "octopus-tips", "armadillo-beam", "fourleg-beam"};
  DenseEvalConfig config;
  std::string sparse = "gt";
  DenseMapOptions dense;
  int pair_stride = 1;
  std::string json, svg;
  bool per_pair = false;
};

int ParseArgs(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    std::string v;
    bool ok = true;
    if (Flag(argv[i], "--manifests", &v)) {
      a->manifests = absl::StrSplit(v, ',');
    } else if (Flag(argv[i], "--cache", &v)) {
      a->config.cache_dir = v;
    } else if (Flag(argv[i], "--truth", &v)) {
      absl::StatusOr<DistanceMethod> m = ParseDistanceMethod(v);
      ok = m.ok();
      if (ok) a->config.truth_method = *m;
    } else if (Flag(argv[i], "--proxy", &v)) {
      ok = absl::SimpleAtoi(v, &a->config.proxy_vertices);
    } else if (Flag(argv[i], "--sparse", &v)) {
      a->sparse = v;
    } else if (Flag(argv[i], "--init", &v)) {
      absl::StatusOr<DenseInit> init = ParseDenseInit(v);
      ok = init.ok();
      if (ok) a->dense.init = *init;
    } else if (Flag(argv[i], "--k_start", &v)) {
      ok = absl::SimpleAtoi(v, &a->dense.k_start);
    } else if (Flag(argv[i], "--k_end", &v)) {
      ok = absl::SimpleAtoi(v, &a->dense.k_end);
    } else if (Flag(argv[i], "--k_step", &v)) {
      ok = absl::SimpleAtoi(v, &a->dense.k_step);
    } else if (Flag(argv[i], "--weight", &v)) {
      ok = absl::SimpleAtod(v, &a->dense.geodesic_weight);
    } else if (Flag(argv[i], "--samples", &v)) {
      ok = absl::SimpleAtoi(v, &a->dense.samples);
    } else if (Flag(argv[i], "--commutativity", &v)) {
      ok = absl::SimpleAtod(v, &a->dense.commutativity_weight);
    } else if (Flag(argv[i], "--pin", &v)) {
      ok = absl::SimpleAtob(v, &a->dense.pin_matches);
    } else if (Flag(argv[i], "--pair_stride", &v)) {
      ok = absl::SimpleAtoi(v, &a->pair_stride) && a->pair_stride >= 1;
    } else if (Flag(argv[i], "--json", &v)) {
      a->json = v;
    } else if (Flag(argv[i], "--svg", &v)) {
      a->svg = v;
    } else if (std::strcmp(argv[i], "--per_pair") == 0) {
      a->per_pair = true;
    } else {
      std::fprintf(stderr, "unknown argument %s (see the header of dense_bench.cc)\n", argv[i]);
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "bad value in %s\n", argv[i]);
      return 2;
    }
  }
  if (a->sparse != "gt" && a->sparse != "standin") {
    std::fprintf(stderr, "--sparse=%s: expected gt or standin\n", a->sparse.c_str());
    return 2;
  }
  return 0;
}

absl::Status RunManifest(const Args& args, const std::string& name, DenseManifestSummary* out,
                         std::string* stage_text) {
  const std::string shrec = args.config.shrec07_dir;
  absl::StatusOr<Manifest> manifest = LoadManifest(shrec + "/manifests/" + name + ".json");
  if (!manifest.ok()) return manifest.status();
  std::map<int, std::unique_ptr<DenseEvalMesh>> meshes;
  double prepare_seconds = 0;
  for (int id : manifest->ids) {
    absl::StatusOr<std::unique_ptr<DenseEvalMesh>> mesh =
        LoadDenseEvalMesh(args.config, *manifest, id);
    if (!mesh.ok()) return absl::Status(mesh.status().code(),
                                        absl::StrCat("mesh ", id, ": ", mesh.status().message()));
    prepare_seconds +=
        (*mesh)->proxy_seconds + (*mesh)->spectrum_seconds + (*mesh)->landmark_seconds;
    meshes[id] = *std::move(mesh);
  }
  if (prepare_seconds > 0) {
    std::fprintf(stderr, "%s: derived data computed in %.1f s\n", name.c_str(), prepare_seconds);
  }
  const int num_landmarks = static_cast<int>(meshes.begin()->second->truth.landmarks.size());
  absl::StatusOr<std::vector<int>> flip = ReadSymmetryFlip(
      absl::StrCat(shrec, "/gt/", CategoryNumber(manifest->ids.front()), ".sym.info"),
      num_landmarks);
  if (!flip.ok()) return flip.status();

  out->name = name;
  out->mode = args.sparse == "gt" ? "landmarks" : "automatic";
  const std::vector<std::pair<int, int>> all_pairs = manifest->Pairs();
  InMemoryDerivedData derived;
  double dense_seconds = 0;
  DenseMapTimings stages;
  for (size_t p = 0; p < all_pairs.size(); p += args.pair_stride) {
    const auto [ia, ib] = all_pairs[p];
    DenseEvalMesh& a = *meshes[ia];
    DenseEvalMesh& b = *meshes[ib];
    std::vector<VertexId> src, dst;
    Eigen::MatrixXd da, db;
    if (args.sparse == "gt") {
      GroundTruthSparse(*manifest, a, b, &src, &dst);
      da.resize(a.data->num_vertices(), manifest->m());
      db.resize(b.data->num_vertices(), manifest->m());
      for (int i = 0; i < manifest->m(); ++i) {
        da.col(i) = a.landmark_heat.col(manifest->points[i]);
        db.col(i) = b.landmark_heat.col(manifest->points[i]);
      }
    } else {
      const absl::Status st = StandinSparse(args.config, derived, *manifest, a, b, &src, &dst);
      if (absl::IsFailedPrecondition(st)) {
        out->failed_pairs.push_back(absl::StrCat(ia, "-", ib, ": ", st.message()));
        out->Add(FailedPairScore(*manifest, num_landmarks));
        continue;
      }
      if (!st.ok()) return st;
      absl::StatusOr<Eigen::MatrixXd> fa = PointDistances(a, src);
      if (!fa.ok()) return fa.status();
      absl::StatusOr<Eigen::MatrixXd> fb = PointDistances(b, dst);
      if (!fb.ok()) return fb.status();
      da = *std::move(fa);
      db = *std::move(fb);
    }
    DenseMapMesh ma{a.data.get(), &a.basis, &da, &a.eigenvalues};
    DenseMapMesh mb{b.data.get(), &b.basis, &db, &b.eigenvalues};
    const auto start = Clock::now();
    absl::StatusOr<DenseMap> dense = ComputeDenseMap(ma, mb, src, dst, {}, args.dense);
    dense_seconds += std::chrono::duration<double>(Clock::now() - start).count();
    if (dense.ok()) {
      stages.sampling += dense->seconds.sampling;
      stages.initial += dense->seconds.initial;
      stages.zoomout += dense->seconds.zoomout;
      stages.full_resolution += dense->seconds.full_resolution;
    }
    PairScore score;
    absl::StatusOr<std::vector<VertexId>> lifted =
        dense.ok() ? LiftDenseMap(a.proxy, b.proxy, dense->target)
                   : absl::StatusOr<std::vector<VertexId>>(dense.status());
    if (!lifted.ok()) {
      out->failed_pairs.push_back(absl::StrCat(ia, "-", ib, ": ", lifted.status().message()));
      score = FailedPairScore(*manifest, num_landmarks);
    } else {
      // The sparse matches at full resolution.
      std::vector<VertexId> src_full, dst_full;
      for (VertexId v : src) src_full.push_back(a.proxy.to_full[v]);
      for (VertexId v : dst) dst_full.push_back(b.proxy.to_full[v]);
      PairCorrespondence corr{*std::move(lifted), src_full, dst_full};
      absl::StatusOr<PairScore> s = ScorePair(*manifest, *flip, a.truth, b.truth, corr);
      if (!s.ok()) return s.status();
      score = *std::move(s);
    }
    if (args.per_pair) {
      std::printf("%s %d-%d dense %s | landmarks %s%s | %.3f s\n", name.c_str(), ia, ib,
                  Fractions(score.dense_symmetric).c_str(),
                  Fractions(score.landmarks_symmetric).c_str(),
                  score.landmarks_flipped ? " (flipped)" : "",
                  dense.ok() ? dense->seconds.sampling + dense->seconds.initial +
                                   dense->seconds.zoomout + dense->seconds.full_resolution
                             : 0.0);
    }
    out->Add(score);
  }
  out->seconds_per_pair = dense_seconds / std::max(1, out->pairs);
  const double n = std::max(1, out->pairs);
  *stage_text = absl::StrFormat("%.3f / %.3f / %.3f / %.3f", stages.sampling / n,
                                stages.initial / n, stages.zoomout / n,
                                stages.full_resolution / n);
  return absl::OkStatus();
}

}  // namespace

int Main(int argc, char** argv) {
  Args args;
  args.config.shrec07_dir = DataRoot() + "/shrec07";
  if (int rc = ParseArgs(argc, argv, &args); rc != 0) return rc;
  if (!FileExists(args.config.shrec07_dir + "/manifests")) {
    std::fprintf(stderr, "SHREC'07 data not found at %s (set FUZZYGEO_DATA)\n",
                 args.config.shrec07_dir.c_str());
    return 1;
  }
  std::printf("dense map: init %s, k %d..%d step %d, w %g, samples %d, pin %d; truth %s\n\n",
              std::string(DenseInitName(args.dense.init)).c_str(), args.dense.k_start,
              args.dense.k_end, args.dense.k_step, args.dense.geodesic_weight, args.dense.samples,
              args.dense.pin_matches,
              std::string(DistanceMethodName(args.config.truth_method)).c_str());
  Table table({"manifest", "pairs", "failed", "dense plain", "dense group",
               "landmarks plain", "landmarks flip", "sparse group", "s / pair",
               "samples / init / zoomout / full (s)"});
  std::vector<DenseManifestSummary> summaries;
  for (const std::string& name : args.manifests) {
    DenseManifestSummary s;
    std::string stage_text;
    if (absl::Status st = RunManifest(args, name, &s, &stage_text); !st.ok()) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), st.ToString().c_str());
      return 1;
    }
    table.AddRow({name, absl::StrCat(s.pairs), absl::StrCat(s.failed_pairs.size()),
                  Fractions(s.dense.plain), Fractions(s.dense.symmetric),
                  Fractions(s.dense_landmarks.plain), Fractions(s.dense_landmarks.symmetric),
                  Fractions(s.sparse.symmetric), absl::StrFormat("%.3f", s.seconds_per_pair),
                  stage_text});
    for (const std::string& f : s.failed_pairs) std::printf("failed: %s %s\n", name.c_str(), f.c_str());
    summaries.push_back(std::move(s));
  }
  std::printf("fractions within 0.05 / 0.10 / 0.25 of sqrt(area)\n\n");
  table.Print();
  if (!args.json.empty()) {
    std::vector<std::string> parts;
    for (const auto& s : summaries) parts.push_back(DenseManifestJson(s));
    const std::string body = absl::StrCat("{\"manifests\": [", absl::StrJoin(parts, ", "), "]}\n");
    if (absl::Status st = WriteFileAtomically(args.json, body); !st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
      return 1;
    }
  }
  if (!args.svg.empty()) {
    if (absl::Status st = WriteFileAtomically(args.svg, DenseErrorCurvesSvg(summaries, "dense map")); !st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
