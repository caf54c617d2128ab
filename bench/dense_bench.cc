// The dense map on the SHREC'07 manifests, in process (no server), scored by the benchmark
// protocol of Blended Intrinsic Maps (core/eval/dense_benchmark.h).
//
//   dense_bench [--manifests=human-extremities,...] [--cache=DIR] [--truth=heat|dijkstra]
//               [--sparse=gt|standin|dir:PATH] [--proxy=0] [--pair_stride=1] [--json=FILE]
//               [--svg=FILE] [--per_pair] [--grid="weight:1,3;max_distortion:0,0.1"]
//               [--tune_on=human-extremities,ant-extremities,hand-tips]
//               [dense-map options: --init=geodesic|fmap --k_start= --k_end= --k_step=
//                --weight= --samples= --commutativity= --pin= --max_distortion= --min_matches=]
//
// --sparse: the sparse input. gt = the manifest's points (ground truth); standin = the former
// `eval --auto` pipeline (dense_eval.h); dir:PATH = 13a's dump, PATH/<manifest>/<a>-<b>.txt with
// "source target confidence" lines (full-resolution ids) or "# failed: reason".
// --grid runs every combination of the listed option values on the same sparse inputs and
// prints, besides each table, a leave-one-manifest-out cross-validation of the settings;
// --tune_on=NAMES adds a fixed split (tuned on those manifests, the others held out).
//
// --proxy=N runs everything on decimated proxies of about N vertices (core/match/dense_proxy.h)
// and scores the lifted map at full resolution. --cache keeps each mesh's eigenbasis and landmark
// distance fields as .npy files (derived from the licensed meshes: keep the folder outside the
// repository). --pair_stride=N scores every N-th pair of each manifest (for quick sweeps; the
// figures are then on a subset). Prints one Markdown table row per manifest; --json writes
// {"manifests": [...]} in the format of issue 13, --svg the error curves.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/strings/match.h"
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
  std::string sparse = "gt";  // gt, standin, or dir:PATH
  DenseMapOptions dense;
  int pair_stride = 1;
  std::string json, svg, grid;
  std::vector<std::string> tune_on;  // --grid: a fixed tuning split besides leave-one-out
  bool per_pair = false;
};

// Sets one dense-map option by its flag name; false for an unknown name or a bad value.
bool SetOption(const std::string& name, const std::string& v, DenseMapOptions* o) {
  if (name == "init") {
    absl::StatusOr<DenseInit> init = ParseDenseInit(v);
    if (init.ok()) o->init = *init;
    return init.ok();
  }
  if (name == "k_start") return absl::SimpleAtoi(v, &o->k_start);
  if (name == "k_end") return absl::SimpleAtoi(v, &o->k_end);
  if (name == "k_step") return absl::SimpleAtoi(v, &o->k_step);
  if (name == "weight") return absl::SimpleAtod(v, &o->geodesic_weight);
  if (name == "samples") return absl::SimpleAtoi(v, &o->samples);
  if (name == "commutativity") return absl::SimpleAtod(v, &o->commutativity_weight);
  if (name == "pin") return absl::SimpleAtob(v, &o->pin_matches);
  if (name == "max_distortion") return absl::SimpleAtod(v, &o->max_distortion);
  if (name == "min_matches") return absl::SimpleAtoi(v, &o->min_matches);
  return false;
}

int ParseArgs(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    std::string v;
    bool ok = true;
    const std::string arg = argv[i];
    const size_t eq = arg.find('=');
    const std::string name =
        arg.rfind("--", 0) == 0 && eq != std::string::npos ? arg.substr(2, eq - 2) : "";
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
      ok = v == "gt" || v == "standin" || v.rfind("dir:", 0) == 0;
    } else if (Flag(argv[i], "--pair_stride", &v)) {
      ok = absl::SimpleAtoi(v, &a->pair_stride) && a->pair_stride >= 1;
    } else if (Flag(argv[i], "--json", &v)) {
      a->json = v;
    } else if (Flag(argv[i], "--svg", &v)) {
      a->svg = v;
    } else if (Flag(argv[i], "--grid", &v)) {
      a->grid = v;
    } else if (Flag(argv[i], "--tune_on", &v)) {
      a->tune_on = absl::StrSplit(v, ',');
    } else if (std::strcmp(argv[i], "--per_pair") == 0) {
      a->per_pair = true;
    } else if (!name.empty() && SetOption(name, arg.substr(eq + 1), &a->dense)) {
      // a dense-map option
    } else {
      std::fprintf(stderr, "unknown or bad argument %s (see the header of dense_bench.cc)\n",
                   argv[i]);
      return 2;
    }
    if (!ok) {
      std::fprintf(stderr, "bad value in %s\n", argv[i]);
      return 2;
    }
  }
  return 0;
}

// One grid point: a label and the options.
struct Setting {
  std::string label;
  DenseMapOptions options;
};

// "--grid=weight:1,3,10;max_distortion:0,0.1" -> the cartesian product over the base options.
absl::StatusOr<std::vector<Setting>> ParseGrid(const std::string& grid,
                                               const DenseMapOptions& base) {
  std::vector<Setting> settings = {{"", base}};
  if (grid.empty()) return settings;
  for (absl::string_view axis : absl::StrSplit(grid, ';', absl::SkipEmpty())) {
    std::vector<std::string> nv = absl::StrSplit(axis, ':');
    if (nv.size() != 2) {
      return absl::InvalidArgumentError(absl::StrCat("bad grid axis '", axis, "'"));
    }
    std::vector<Setting> next;
    for (const Setting& s : settings) {
      for (absl::string_view value : absl::StrSplit(nv[1], ',')) {
        Setting t = s;
        if (!SetOption(nv[0], std::string(value), &t.options)) {
          return absl::InvalidArgumentError(absl::StrCat("bad grid value ", nv[0], "=", value));
        }
        t.label = absl::StrCat(t.label, t.label.empty() ? "" : " ", nv[0], "=", value);
        next.push_back(std::move(t));
      }
    }
    settings = std::move(next);
  }
  return settings;
}

struct LoadedManifest {
  Manifest manifest;
  std::map<int, std::unique_ptr<DenseEvalMesh>> meshes;
  std::vector<int> flip;
  int num_landmarks = 0;
};

// The sparse input of one pair, on the meshes the dense map runs on.
struct PairInput {
  int a = 0, b = 0;
  std::string failure;  // non-empty: the sparse stage failed
  std::vector<VertexId> source, target;
  std::vector<double> confidence;
  Eigen::MatrixXd da, db;  // distance fields from source / target points
};

absl::StatusOr<LoadedManifest> Load(const Args& args, const std::string& name) {
  LoadedManifest lm;
  const std::string shrec = args.config.shrec07_dir;
  absl::StatusOr<Manifest> manifest = LoadManifest(shrec + "/manifests/" + name + ".json");
  if (!manifest.ok()) return manifest.status();
  lm.manifest = *std::move(manifest);
  double prepare_seconds = 0;
  for (int id : lm.manifest.ids) {
    absl::StatusOr<std::unique_ptr<DenseEvalMesh>> mesh =
        LoadDenseEvalMesh(args.config, lm.manifest, id);
    if (!mesh.ok()) {
      return absl::Status(mesh.status().code(),
                          absl::StrCat("mesh ", id, ": ", mesh.status().message()));
    }
    prepare_seconds +=
        (*mesh)->proxy_seconds + (*mesh)->spectrum_seconds + (*mesh)->landmark_seconds;
    lm.meshes[id] = *std::move(mesh);
  }
  if (prepare_seconds > 0) {
    std::fprintf(stderr, "%s: derived data computed in %.1f s\n", name.c_str(), prepare_seconds);
  }
  lm.num_landmarks = static_cast<int>(lm.meshes.begin()->second->truth.landmarks.size());
  absl::StatusOr<std::vector<int>> flip = ReadSymmetryFlip(
      absl::StrCat(shrec, "/gt/", CategoryNumber(lm.manifest.ids.front()), ".sym.info"),
      lm.num_landmarks);
  if (!flip.ok()) return flip.status();
  lm.flip = *std::move(flip);
  return lm;
}

// A pair's sparse matches from a dump (13a's format, full-resolution ids): "source target
// confidence" lines, "# failed: reason", alternatives after "# alternative" (ignored here).
absl::Status ReadSparseDump(const std::string& path, PairInput* in) {
  absl::StatusOr<std::string> text = ReadFileBytes(path);
  if (!text.ok()) return text.status();
  for (absl::string_view line : absl::StrSplit(*text, '\n', absl::SkipWhitespace())) {
    if (absl::StartsWith(line, "# failed")) {
      in->failure = std::string(line.substr(std::min<size_t>(line.size(), 10)));
      return absl::OkStatus();
    }
    if (absl::StartsWith(line, "# alternative")) break;
    if (absl::StartsWith(line, "#")) continue;
    std::vector<absl::string_view> f = absl::StrSplit(line, ' ', absl::SkipEmpty());
    int s = 0, t = 0;
    double c = 1;
    if (f.size() < 2 || !absl::SimpleAtoi(f[0], &s) || !absl::SimpleAtoi(f[1], &t) ||
        (f.size() >= 3 && !absl::SimpleAtod(f[2], &c))) {
      return absl::InvalidArgumentError(absl::StrCat(path, ": bad line '", line, "'"));
    }
    in->source.push_back(s);
    in->target.push_back(t);
    in->confidence.push_back(std::clamp(c, 0.0, 1.0));
  }
  if (in->source.empty()) in->failure = "no matches in the dump";
  return absl::OkStatus();
}

absl::StatusOr<PairInput> MakePairInput(const Args& args, LoadedManifest& lm,
                                        InMemoryDerivedData& derived, int ia, int ib) {
  PairInput in;
  in.a = ia;
  in.b = ib;
  DenseEvalMesh& a = *lm.meshes[ia];
  DenseEvalMesh& b = *lm.meshes[ib];
  const Manifest& manifest = lm.manifest;
  if (args.sparse == "gt") {
    GroundTruthSparse(manifest, a, b, &in.source, &in.target);
    in.da.resize(a.data->num_vertices(), manifest.m());
    in.db.resize(b.data->num_vertices(), manifest.m());
    for (int i = 0; i < manifest.m(); ++i) {
      in.da.col(i) = a.landmark_heat.col(manifest.points[i]);
      in.db.col(i) = b.landmark_heat.col(manifest.points[i]);
    }
    return in;
  }
  if (args.sparse == "standin") {
    const absl::Status st =
        StandinSparse(args.config, derived, manifest, a, b, &in.source, &in.target);
    if (absl::IsFailedPrecondition(st)) {
      in.failure = std::string(st.message());
      return in;
    }
    if (!st.ok()) return st;
  } else {
    const std::string path =
        absl::StrCat(args.sparse.substr(4), "/", manifest.name, "/", ia, "-", ib, ".txt");
    if (absl::Status st = ReadSparseDump(path, &in); !st.ok()) return st;
    if (!in.failure.empty()) return in;
    // Full-resolution ids onto the meshes the dense map runs on.
    for (VertexId& v : in.source) {
      if (v < 0 || v >= static_cast<int>(a.proxy.from_full.size()))
        return absl::InvalidArgumentError(absl::StrCat(path, ": vertex ", v));
      v = a.proxy.from_full[v];
    }
    for (VertexId& v : in.target) {
      if (v < 0 || v >= static_cast<int>(b.proxy.from_full.size()))
        return absl::InvalidArgumentError(absl::StrCat(path, ": vertex ", v));
      v = b.proxy.from_full[v];
    }
  }
  absl::StatusOr<Eigen::MatrixXd> fa = PointDistances(a, in.source);
  if (!fa.ok()) return fa.status();
  absl::StatusOr<Eigen::MatrixXd> fb = PointDistances(b, in.target);
  if (!fb.ok()) return fb.status();
  in.da = *std::move(fa);
  in.db = *std::move(fb);
  return in;
}

absl::Status Evaluate(const Args& args, const DenseMapOptions& options, LoadedManifest& lm,
                      const std::vector<PairInput>& inputs, DenseManifestSummary* out,
                      std::string* stage_text) {
  const Manifest& manifest = lm.manifest;
  out->name = manifest.name;
  out->mode = args.sparse == "gt" ? "landmarks" : "automatic";
  double dense_seconds = 0;
  DenseMapTimings stages;
  for (const PairInput& in : inputs) {
    DenseEvalMesh& a = *lm.meshes[in.a];
    DenseEvalMesh& b = *lm.meshes[in.b];
    if (!in.failure.empty()) {
      out->failed_pairs.push_back(absl::StrCat(in.a, "-", in.b, ": ", in.failure));
      out->Add(FailedPairScore(manifest, lm.num_landmarks));
      continue;
    }
    DenseMapMesh ma{a.data.get(), &a.basis, &in.da, &a.eigenvalues};
    DenseMapMesh mb{b.data.get(), &b.basis, &in.db, &b.eigenvalues};
    const auto start = Clock::now();
    absl::StatusOr<DenseMap> dense =
        ComputeDenseMap(ma, mb, in.source, in.target, in.confidence, options);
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
      out->failed_pairs.push_back(absl::StrCat(in.a, "-", in.b, ": ", lifted.status().message()));
      score = FailedPairScore(manifest, lm.num_landmarks);
    } else {
      // The sparse matches at full resolution.
      std::vector<VertexId> src_full, dst_full;
      for (VertexId v : in.source) src_full.push_back(a.proxy.to_full[v]);
      for (VertexId v : in.target) dst_full.push_back(b.proxy.to_full[v]);
      PairCorrespondence corr{*std::move(lifted), src_full, dst_full};
      absl::StatusOr<PairScore> s = ScorePair(manifest, lm.flip, a.truth, b.truth, corr);
      if (!s.ok()) return s.status();
      score = *std::move(s);
    }
    if (args.per_pair) {
      std::printf(
          "%s %d-%d dense %s | landmarks %s%s | sparse %s | rejected %zu\n", manifest.name.c_str(),
          in.a, in.b, Fractions(score.dense_symmetric).c_str(),
          Fractions(score.landmarks_symmetric).c_str(), score.landmarks_flipped ? " (flipped)" : "",
          Fractions(score.sparse_symmetric).c_str(), dense.ok() ? dense->rejected.size() : 0);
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

double Within(const std::vector<double>& e, double t) { return FractionWithin(e, {t})[0]; }

// The cross-validation objective: the issue's goal columns, averaged: manifest points within
// 0.10 with the group, and all landmarks within 0.25 with the flip.
double Objective(const DenseManifestSummary& s) {
  return 0.5 * (Within(s.dense.symmetric, 0.10) + Within(s.dense_landmarks.symmetric, 0.25));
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
  absl::StatusOr<std::vector<Setting>> settings = ParseGrid(args.grid, args.dense);
  if (!settings.ok()) {
    std::fprintf(stderr, "%s\n", settings.status().ToString().c_str());
    return 2;
  }
  std::printf(
      "dense map: init %s, k %d..%d step %d, w %g, samples %d, pin %d, max_distortion %g;"
      " sparse %s, proxy %d, truth %s\n\n",
      std::string(DenseInitName(args.dense.init)).c_str(), args.dense.k_start, args.dense.k_end,
      args.dense.k_step, args.dense.geodesic_weight, args.dense.samples, args.dense.pin_matches,
      args.dense.max_distortion, args.sparse.c_str(), args.config.proxy_vertices,
      std::string(DistanceMethodName(args.config.truth_method)).c_str());
  // results[setting][manifest]
  std::vector<std::vector<DenseManifestSummary>> results(settings->size());
  std::vector<std::vector<std::string>> stage_texts(settings->size());
  for (const std::string& name : args.manifests) {
    absl::StatusOr<LoadedManifest> lm = Load(args, name);
    if (!lm.ok()) {
      std::fprintf(stderr, "%s: %s\n", name.c_str(), lm.status().ToString().c_str());
      return 1;
    }
    InMemoryDerivedData derived;
    std::vector<PairInput> inputs;
    const std::vector<std::pair<int, int>> pairs = lm->manifest.Pairs();
    for (size_t p = 0; p < pairs.size(); p += args.pair_stride) {
      absl::StatusOr<PairInput> in =
          MakePairInput(args, *lm, derived, pairs[p].first, pairs[p].second);
      if (!in.ok()) {
        std::fprintf(stderr, "%s %d-%d: %s\n", name.c_str(), pairs[p].first, pairs[p].second,
                     in.status().ToString().c_str());
        return 1;
      }
      inputs.push_back(*std::move(in));
    }
    for (size_t g = 0; g < settings->size(); ++g) {
      DenseManifestSummary s;
      std::string stage_text;
      if (absl::Status st = Evaluate(args, (*settings)[g].options, *lm, inputs, &s, &stage_text);
          !st.ok()) {
        std::fprintf(stderr, "%s: %s\n", name.c_str(), st.ToString().c_str());
        return 1;
      }
      results[g].push_back(std::move(s));
      stage_texts[g].push_back(std::move(stage_text));
    }
  }
  std::printf("fractions within 0.05 / 0.10 / 0.25 of sqrt(area)\n");
  for (size_t g = 0; g < settings->size(); ++g) {
    if (settings->size() > 1) std::printf("\n### %s\n", (*settings)[g].label.c_str());
    std::printf("\n");
    Table table({"manifest", "pairs", "failed", "dense plain", "dense group", "landmarks plain",
                 "landmarks flip", "sparse group", "s / pair",
                 "samples / init / zoomout / full (s)"});
    for (size_t i = 0; i < results[g].size(); ++i) {
      const DenseManifestSummary& s = results[g][i];
      table.AddRow({s.name, absl::StrCat(s.pairs), absl::StrCat(s.failed_pairs.size()),
                    Fractions(s.dense.plain), Fractions(s.dense.symmetric),
                    Fractions(s.dense_landmarks.plain), Fractions(s.dense_landmarks.symmetric),
                    Fractions(s.sparse.symmetric), absl::StrFormat("%.3f", s.seconds_per_pair),
                    stage_texts[g][i]});
      if (settings->size() == 1) {
        for (const std::string& f : s.failed_pairs)
          std::printf("failed: %s %s\n", s.name.c_str(), f.c_str());
      }
    }
    table.Print();
  }
  if (settings->size() > 1) {
    // Leave one category out: the setting best on the other categories (mean objective),
    // scored on the held-out one; in-sample = the setting best on all of them.
    const size_t nm = args.manifests.size();
    // The mean objective of setting g over the manifests `use` accepts, and the best setting.
    auto mean_over = [&](size_t g, const std::function<bool(size_t)>& use) {
      double sum = 0;
      int n = 0;
      for (size_t i = 0; i < nm; ++i) {
        if (!use(i)) continue;
        sum += Objective(results[g][i]);
        ++n;
      }
      return sum / std::max(1, n);
    };
    auto best_on = [&](const std::function<bool(size_t)>& use) {
      size_t b = 0;
      for (size_t g = 1; g < settings->size(); ++g) {
        if (mean_over(g, use) > mean_over(b, use)) b = g;
      }
      return b;
    };
    auto best = [&](int skip) {
      return best_on([skip](size_t i) { return static_cast<int>(i) != skip; });
    };
    const size_t in_sample = best(-1);
    std::printf(
        "\nObjective = mean of (manifest points within 0.10, group) and (all landmarks"
        " within 0.25, flip). In-sample: tuned on all %zu manifests -> %s\n\n",
        nm, (*settings)[in_sample].label.c_str());
    Table cv({"held-out manifest", "setting chosen on the others",
              "out-of-sample points 0.10 / landmarks 0.25",
              "in-sample points 0.10 / landmarks 0.25", "its own best (oracle)"});
    for (size_t i = 0; i < nm; ++i) {
      const size_t g = best(static_cast<int>(i));
      size_t own = 0;
      for (size_t h = 1; h < settings->size(); ++h) {
        if (Objective(results[h][i]) > Objective(results[own][i])) own = h;
      }
      auto fig = [&](size_t h) {
        const DenseManifestSummary& s = results[h][i];
        return absl::StrFormat("%.3f / %.3f", Within(s.dense.symmetric, 0.10),
                               Within(s.dense_landmarks.symmetric, 0.25));
      };
      cv.AddRow({args.manifests[i], (*settings)[g].label, fig(g), fig(in_sample),
                 absl::StrCat(fig(own), " (", (*settings)[own].label, ")")});
    }
    cv.Print();
    if (!args.tune_on.empty()) {
      // A fixed split: tuned on the --tune_on manifests, reported on all; the others are
      // out-of-sample.
      auto tuning = [&](size_t i) {
        return std::find(args.tune_on.begin(), args.tune_on.end(), args.manifests[i]) !=
               args.tune_on.end();
      };
      const size_t g = best_on(tuning);
      std::printf("\nFixed split: tuned on %s -> %s\n\n", absl::StrJoin(args.tune_on, ", ").c_str(),
                  (*settings)[g].label.c_str());
      Table split({"manifest", "role", "points 0.10 / landmarks 0.25, tuned on the split",
                   "same, tuned on all (in-sample)"});
      for (size_t i = 0; i < nm; ++i) {
        auto fig = [&](size_t h) {
          const DenseManifestSummary& s = results[h][i];
          return absl::StrFormat("%.3f / %.3f", Within(s.dense.symmetric, 0.10),
                                 Within(s.dense_landmarks.symmetric, 0.25));
        };
        split.AddRow({args.manifests[i], tuning(i) ? "tuning (in-sample)" : "held out", fig(g),
                      fig(in_sample)});
      }
      split.Print();
    }
  }
  const std::vector<DenseManifestSummary>& summaries = results.front();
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
    if (absl::Status st =
            WriteFileAtomically(args.svg, DenseErrorCurvesSvg(summaries, "dense map"));
        !st.ok()) {
      std::fprintf(stderr, "%s\n", st.ToString().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
