// Tuning and measuring the automatic sparse correspondence (issue 13a) in-process, no server:
// every pair of each manifest through core/match (MatchSparseFeatures), scored by the sparse
// figure of bench/sparse_eval.h.
//
//   sparse_tuner --cache DIR [--manifests a,b,..] [--phase features|match] [option=value ...]
//
// --phase features prints each mesh's persistence diagram: per candidate its relative
// persistence and the distance to the nearest manifest point (units of sqrt(area)).
// --phase match (default) prints, per manifest, the fraction of matches within 0.05 / 0.10 /
// 0.25 (plain and with the group), the pairs whose map is wrong, and the time.
// --phase dense [--jobs N] scores the dense map instead (eval --auto's figures, computed in
// memory: --cache does not apply; a "D" line per manifest and configuration, then a "P" line:
// per manifest point, the fraction of pairs within 0.10 there) and cross-validates the grid by
// leaving one category out (DenseCrossValidation).
// Options (key=value): see ParseOption.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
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
#include "bench/sparse_eval.h"
#include "core/eval/benchmark_error.h"
#include "core/eval/dense_benchmark.h"
#include "core/eval/in_process_backend.h"
#include "core/eval/manifest_eval.h"
#include "core/match/sparse_correspondence.h"

namespace fuzzygeo::bench {
namespace {

using Clock = std::chrono::steady_clock;

const std::vector<std::string> kAllManifests = {"human-extremities", "ant-extremities",
                                                "hand-tips",         "octopus-tips",
                                                "armadillo-beam",    "fourleg-beam"};
const std::vector<double> kThresholds = {0.05, 0.10, 0.25};

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "sparse_tuner: %s\n", what.c_str());
  std::exit(1);
}

double Num(const std::string& key, const std::string& v) {
  double d;
  if (!absl::SimpleAtod(v, &d)) Die(absl::StrCat(key, " = '", v, "' is not a number"));
  return d;
}

// key=value options onto the options structs.
void ParseOption(const std::string& key, const std::string& v, PrepareOptions* prep,
                 SparseMatchOptions* match) {
  if (key == "k") {
    prep->shape.spectrum.num_eigenpairs = static_cast<int>(Num(key, v));
  } else if (key == "hks_time") {
    prep->shape.features.hks_time_factor = Num(key, v);
  } else if (key == "candidates") {
    prep->shape.features.max_candidates = static_cast<int>(Num(key, v));
  } else if (key == "floor") {
    match->count.min_feature_persistence = Num(key, v);
  } else if (key == "separation") {
    prep->shape.features.min_separation = Num(key, v);
  } else if (key == "desc_min") {
    prep->shape.features.descriptor.min_time_factor = Num(key, v);
  } else if (key == "desc_max") {
    prep->shape.features.descriptor.max_time_factor = Num(key, v);
  } else if (key == "desc_times") {
    prep->shape.features.descriptor.num_times = static_cast<int>(Num(key, v));
  } else if (key == "method") {
    prep->shape.distance.method = OrExit(ParseDistanceMethod(v), key);
  } else if (key == "rule") {
    match->count.rule = OrExit(ParseFeatureCountRule(v), key);
  } else if (key == "min_count") {
    match->count.min_count = static_cast<int>(Num(key, v));
  } else if (key == "max_count") {
    match->count.max_count = static_cast<int>(Num(key, v));
  } else if (key == "persistence") {
    match->count.min_relative_persistence = Num(key, v);
  } else if (key == "extra_source") {
    match->extra_source_features = static_cast<int>(Num(key, v));
  } else if (key == "extra") {
    match->extra_target_features = static_cast<int>(Num(key, v));
  } else if (key == "min_extra") {
    match->min_extra_target_features = static_cast<int>(Num(key, v));
  } else if (key == "p") {
    match->ic.p = Num(key, v);
  } else if (key == "sigma") {
    match->ic.sigma = Sigma::FractionOfDiameter(Num(key, v));
  } else if (key == "normalize") {
    match->ic.normalization = v == "cosine" ? IcNormalization::kCosine : IcNormalization::kNone;
  } else if (key == "lambda") {
    match->hks_weight = Num(key, v);
  } else if (key == "mu") {
    match->distance_weight = Num(key, v);
  } else if (key == "search") {
    match->search = OrExit(ParseSparseSearchMethod(v), key);
  } else if (key == "prune") {
    match->prune_from_level = static_cast<int>(Num(key, v));
  } else if (key == "width") {
    match->beam_width = static_cast<int64_t>(Num(key, v));
  } else if (key == "reverse") {
    match->reverse_ratio = Num(key, v);
  } else if (key == "distortion_ratio") {
    match->reverse_distortion_ratio = Num(key, v);
  } else if (key == "distortion_samples") {
    match->distortion_samples = static_cast<int>(Num(key, v));
  } else if (key == "min_width") {
    match->min_beam_width = static_cast<int64_t>(Num(key, v));
  } else if (key == "verify") {
    match->verify_candidates = static_cast<int>(Num(key, v));
  } else if (key == "verify_margin") {
    match->verify_margin = Num(key, v);
  } else if (key == "residual") {
    match->residual_weight = Num(key, v);
  } else if (key == "verify_samples") {
    prep->shape.features.verify_samples = static_cast<int>(Num(key, v));
  } else if (key == "outliers") {
    match->max_outliers = static_cast<int>(Num(key, v));
  } else if (key == "outlier_candidates") {
    match->outlier_candidates = static_cast<int>(Num(key, v));
  } else if (key == "outlier_gain") {
    match->outlier_gain = Num(key, v);
  } else if (key == "dense_pin") {
    prep->dense.pin_matches = Num(key, v) != 0;
  } else if (key == "dense_w") {
    prep->dense.geodesic_weight = Num(key, v);
  } else if (key == "dense_distortion") {
    prep->dense.max_distortion = Num(key, v);
  } else if (key == "dense_k_start") {
    prep->dense.k_start = static_cast<int>(Num(key, v));
  } else if (key == "dense_k_start_max") {
    prep->dense.k_start_max = static_cast<int>(Num(key, v));
  } else if (key == "dense_k_end") {
    prep->dense.k_end = static_cast<int>(Num(key, v));
  } else if (key == "dense_k_step") {
    prep->dense.k_step = static_cast<int>(Num(key, v));
  } else if (key == "dense_eigenpairs") {
    prep->dense_mesh.eigenpairs = static_cast<int>(Num(key, v));
  } else if (key == "dense_proxy_vertices") {
    prep->dense_mesh.proxy.target_vertices = static_cast<int>(Num(key, v));
  } else if (key == "dense_orientation") {
    prep->dense.orientation_weight = Num(key, v);
  } else if (key == "dense_triples") {
    prep->dense.triple_orientation_threshold = Num(key, v);
  } else if (key == "dense_samples") {
    prep->dense.samples = static_cast<int>(Num(key, v));
  } else if (key == "proxy_above") {
    prep->proxy.min_vertices = static_cast<int>(Num(key, v));
  } else if (key == "proxy_vertices") {
    prep->proxy.proxy_vertices = static_cast<int>(Num(key, v));
  } else if (key == "orientation") {
    match->orientation_weight = Num(key, v);
  } else if (key == "alt_margin") {
    match->alternative_margin = Num(key, v);
  } else if (key == "alt_slack") {
    match->alternative_slack = Num(key, v);
  } else if (key == "max_alt") {
    match->max_alternatives = static_cast<int>(Num(key, v));
  } else if (key == "top_k") {
    match->top_k = static_cast<int>(Num(key, v));
  } else {
    Die(absl::StrCat("unknown option '", key, "'"));
  }
}

std::string Pct(double f) { return absl::StrFormat("%.1f%%", 100 * f); }

struct ManifestData {
  EvalManifest manifest;
  std::map<int, EvalMesh> meshes;
};

void PrintDiagrams(const ManifestData& md) {
  std::printf(
      "\n## %s: persistence diagrams (relative persistence / distance to the nearest "
      "manifest point over sqrt(area))\n\n",
      md.manifest.manifest.name.c_str());
  for (const auto& [id, em] : md.meshes) {
    const Eigen::MatrixXd& f = em.features.distances.fields;
    const int zeros = static_cast<int>((f.array() == 0).count()) - static_cast<int>(f.cols());
    // Broken fields: how far the pairwise distances are from symmetric.
    double asym = 0;
    for (int i = 0; i < f.cols(); ++i) {
      for (int j = 0; j < f.cols(); ++j) {
        if (i == j) continue;
        const double a = f(em.features.vertices[j], i), b = f(em.features.vertices[i], j);
        asym = std::max(asym, std::abs(a - b) / std::max({a, b, 1e-300}));
      }
    }
    std::string line = absl::StrFormat("%4d n=%2d max=%3d zeros=%d asym=%.2f:", id,
                                       em.features.size(), em.features.num_maxima, zeros, asym);
    const double scale = 1.0 / std::sqrt(em.features.surface_area);
    for (int i = 0; i < std::min(em.features.size(), 16); ++i) {
      double d = std::numeric_limits<double>::infinity();
      for (int row : md.manifest.manifest.points) {
        d = std::min(d, em.candidate_to_landmarks(i, row) * scale);
      }
      absl::StrAppend(&line, absl::StrFormat(" %.3f/%s%.2f", em.features.persistence[i],
                                             d < 0.05 ? "*" : "", d));
    }
    std::printf("%s\n", line.c_str());
  }
}

struct Figure {
  int pairs = 0;
  int failed = 0;
  std::vector<double> plain, symmetric, oracle;
  int decisions = 0, decisions_right = 0, pairs_right = 0;
  std::vector<std::string> bad;  // pairs with a symmetric mean error above 0.10
  double seconds = 0;
  double search_seconds = 0;
  std::map<std::pair<int, int>, int> counts;  // (m, m') -> pairs
};

Figure MatchAll(const ManifestData& md, const SparseMatchOptions& options) {
  Figure fig;
  const auto start = Clock::now();
  for (const auto& [ia, ib] : md.manifest.manifest.Pairs()) {
    const EvalMesh& a = md.meshes.at(ia);
    const EvalMesh& b = md.meshes.at(ib);
    ++fig.pairs;
    absl::StatusOr<SparseCorrespondence> c =
        MatchSparseFeatures(*a.data, a.features, *b.data, b.features, options);
    if (!c.ok()) {
      ++fig.failed;
      // A failed pair counts as error 1 for each of the manifest's m points.
      fig.plain.insert(fig.plain.end(), md.manifest.manifest.m(), 1.0);
      fig.symmetric.insert(fig.symmetric.end(), md.manifest.manifest.m(), 1.0);
      fig.bad.push_back(absl::StrCat(ia, "-", ib, " failed: ", c.status().message()));
      continue;
    }
    ++fig.counts[{c->source_count, c->target_count}];
    fig.search_seconds += c->timings.search;
    std::vector<std::pair<int, int>> matches;
    for (int i = 0; i < c->source_count; ++i) {
      matches.push_back({c->source_candidates[i], c->best.map[i]});
    }
    const PairErrors e = SparseErrors(a, b, md.manifest, matches, c->target_count);
    fig.plain.insert(fig.plain.end(), e.plain.begin(), e.plain.end());
    fig.symmetric.insert(fig.symmetric.end(), e.symmetric.begin(), e.symmetric.end());
    fig.oracle.insert(fig.oracle.end(), e.oracle.begin(), e.oracle.end());
    double mean = 0;
    int wrong = 0;
    std::string detail;
    for (size_t k = 0; k < e.symmetric.size(); ++k) {
      mean += e.symmetric[k] / e.symmetric.size();
      const bool right = e.symmetric[k] <= e.oracle[k] + 0.05;
      wrong += !right;
      ++fig.decisions;
      fig.decisions_right += right;
      absl::StrAppend(
          &detail, absl::StrFormat(" %s%.2f/%.2f", right ? "" : "!", e.symmetric[k], e.oracle[k]));
    }
    fig.pairs_right += wrong == 0;
    if (wrong > 0) {
      fig.bad.push_back(absl::StrFormat("%d-%d m=%d->%d wrong %d, mean %.3f, g=%d:%s", ia, ib,
                                        c->source_count, c->target_count, wrong, mean,
                                        e.group_element, detail));
    }
  }
  fig.seconds = std::chrono::duration<double>(Clock::now() - start).count();
  return fig;
}

// Prints the best map and its alternatives for pairs "a-b" of the first manifest, each with its
// scores and its mean error (group).
void DebugPairs(const ManifestData& md, SparseMatchOptions options,
                const std::vector<std::string>& pairs) {
  options.alternative_margin = 10;
  options.max_alternatives = 24;
  for (const std::string& p : pairs) {
    const std::vector<std::string> ab = absl::StrSplit(p, '-');
    const EvalMesh& a = md.meshes.at(std::stoi(ab[0]));
    const EvalMesh& b = md.meshes.at(std::stoi(ab[1]));
    absl::StatusOr<SparseCorrespondence> c =
        MatchSparseFeatures(*a.data, a.features, *b.data, b.features, options);
    if (!c.ok()) {
      std::printf("%s: %s\n", p.c_str(), c.status().ToString().c_str());
      continue;
    }
    std::printf("%s m=%d->%d\n", p.c_str(), c->source_count, c->target_count);
    std::vector<const SparseMap*> maps = {&c->best};
    for (const SparseMap& alt : c->alternatives) maps.push_back(&alt);
    for (const SparseMap* sm : maps) {
      std::vector<std::pair<int, int>> matches;
      for (int i = 0; i < c->source_count; ++i) {
        matches.push_back({c->source_candidates[i], sm->map[i]});
      }
      const PairErrors e = SparseErrors(a, b, md.manifest, matches, c->target_count);
      double mean = 0;
      for (double x : e.symmetric) mean += x / e.symmetric.size();
      std::printf("  score %.5f icd/m4 %.5f R %.4f  err %.3f g=%d  map %s  conf %s\n", sm->score,
                  sm->score_icd / std::pow(c->source_count, 4), sm->residual, mean, e.group_element,
                  absl::StrJoin(sm->map, ",").c_str(),
                  absl::StrJoin(sm->matches, ",", [](std::string* out, const SparseMatch& x) {
                    absl::StrAppend(out, absl::StrFormat("%.2f", x.confidence));
                  }).c_str());
    }
  }
}

// The cartesian product of "key=v1,v2 key2=w1,w2" as lists of key=value settings.
std::vector<std::vector<std::string>> Grid(const std::string& spec) {
  std::vector<std::vector<std::string>> out = {{}};
  for (absl::string_view dim : absl::StrSplit(spec, ' ', absl::SkipEmpty())) {
    const std::vector<std::string> kv = absl::StrSplit(dim, absl::MaxSplits('=', 1));
    if (kv.size() != 2) Die(absl::StrCat("bad grid dimension '", dim, "'"));
    std::vector<std::vector<std::string>> next;
    for (const auto& partial : out) {
      for (absl::string_view v : absl::StrSplit(kv[1], ',')) {
        std::vector<std::string> c = partial;
        c.push_back(absl::StrCat(kv[0], "=", v));
        next.push_back(std::move(c));
      }
    }
    out = std::move(next);
  }
  return out;
}

void Apply(const std::vector<std::string>& settings, PrepareOptions* prep,
           SparseMatchOptions* match) {
  for (const std::string& kv : settings) {
    const std::vector<std::string> parts = absl::StrSplit(kv, absl::MaxSplits('=', 1));
    ParseOption(parts[0], parts[1], prep, match);
  }
}

// --phase dense: every pair through MatchShapes as the server runs it (sparse correspondence,
// then the dense map; core/eval/in_process_backend.h) under each configuration, scored by the
// benchmark protocol of `eval --auto` (the manifest's points with its group, within 0.10 and
// 0.25; every landmark with the category's flip, within 0.25). Then leave one category out:
// per held-out manifest, the configuration with the best mean "points, group, within 0.10" over
// the other manifests (ties: the earlier configuration), and its figure on the held-out one.
int DenseCrossValidation(const std::string& shrec, const std::vector<std::string>& names,
                         const std::vector<std::string>& base,
                         const std::vector<std::vector<std::string>>& configs, int jobs) {
  std::vector<Manifest> manifests;
  for (const std::string& name : names) {
    manifests.push_back(OrExit(LoadEvalManifest(shrec, name), name).manifest);
  }
  EvalOptions eval;
  eval.automatic = true;
  eval.jobs = jobs;
  InMemoryDerivedData data;  // spectra and solvers, shared by every configuration
  std::map<std::string, std::unique_ptr<InProcessEvalBackend>> backends;  // by shape options
  std::vector<std::vector<double>> g10(configs.size());  // [config][manifest]
  std::vector<std::string> labels;
  for (size_t ci = 0; ci < configs.size(); ++ci) {
    PrepareOptions prep;
    SparseMatchOptions match;
    Apply(base, &prep, &match);
    Apply(configs[ci], &prep, &match);
    labels.push_back(configs[ci].empty() ? "base" : absl::StrJoin(configs[ci], " "));
    std::unique_ptr<InProcessEvalBackend>& backend =
        backends[absl::StrCat(prep.shape.CacheKey(), "|", prep.proxy.min_vertices, "|",
                              prep.proxy.CacheKey(), "|", prep.dense_mesh.eigenpairs, "|",
                              prep.dense_mesh.proxy.target_vertices)];
    if (backend == nullptr) {
      backend = std::make_unique<InProcessEvalBackend>(&data,
                                                       std::map<std::string, ScoringOptions>());
      backend->SetProxyOptions(prep.proxy);
      backend->SetDenseMeshOptions(prep.dense_mesh);
    }
    backend->SetMatchOptions(prep.shape, match);
    backend->SetDenseOptions(prep.dense);
    for (const Manifest& m : manifests) {
      const ManifestResult r = OrExit(EvaluateManifest(m, shrec, *backend, eval), m.name);
      const DenseManifestSummary& sum = r.automatic->summary;
      const auto points = FractionWithin(sum.dense.symmetric, kThresholds);
      const auto landmarks = FractionWithin(sum.dense_landmarks.symmetric, kThresholds);
      g10[ci].push_back(points[1]);
      const double alternatives =
          static_cast<double>(backend->TakeAlternatives()) / std::max(1, sum.pairs);
      std::printf("D %zu %-18s points-group10 %.3f points-group25 %.3f landmarks-flip25 %.3f "
                  "failed %zu s/pair %.3f alternatives/pair %.2f | %s\n",
                  ci, m.name.c_str(), points[1], points[2], landmarks[2],
                  sum.failed_pairs.size(), sum.seconds_per_pair, alternatives,
                  labels.back().c_str());
      // Per manifest point (position in `points`): the fraction of pairs whose dense error
      // there, with the group, is within 0.10.
      std::string per_point;
      for (size_t k = 0; k < m.points.size(); ++k) {
        int within = 0, n = 0;
        for (const AutoPairResult& pr : r.automatic->pairs) {
          if (k >= pr.score.dense_symmetric.size()) continue;
          within += pr.score.dense_symmetric[k] <= 0.10;
          ++n;
        }
        absl::StrAppend(&per_point, absl::StrFormat(" %.2f", within / std::max(1.0, 1.0 * n)));
      }
      std::printf("P %zu %-18s%s\n", ci, m.name.c_str(), per_point.c_str());
      std::fflush(stdout);
    }
  }
  auto mean_over = [&](size_t ci, size_t held_out) {
    double sum = 0;
    int n = 0;
    for (size_t k = 0; k < manifests.size(); ++k) {
      if (k == held_out) continue;
      sum += g10[ci][k];
      ++n;
    }
    return n == 0 ? 0.0 : sum / n;
  };
  auto best_config = [&](size_t held_out) {
    size_t best = 0;
    for (size_t ci = 1; ci < configs.size(); ++ci) {
      if (mean_over(ci, held_out) > mean_over(best, held_out)) best = ci;
    }
    return best;
  };
  const size_t none = manifests.size();  // no category held out
  const size_t chosen = best_config(none);
  Table t({"manifest", "in sample (config chosen on all)", "out of sample (chosen on the others)",
           "config chosen on the others"});
  double in_sample = 0, held_out = 0;  // means over the manifests
  for (size_t k = 0; k < manifests.size(); ++k) {
    const size_t fold = best_config(k);
    in_sample += g10[chosen][k] / manifests.size();
    held_out += g10[fold][k] / manifests.size();
    t.AddRow({manifests[k].name, absl::StrFormat("%.3f", g10[chosen][k]),
              absl::StrFormat("%.3f", g10[fold][k]), labels[fold]});
  }
  // The held-out mean estimates the procedure (choosing on this grid), not one setting.
  t.AddRow({"mean", absl::StrFormat("%.3f", in_sample), absl::StrFormat("%.3f", held_out), ""});
  std::printf("\n## Leave one category out: points with the group, within 0.10 (dense map); "
              "in-sample choice: %s\n\n", labels[chosen].c_str());
  t.Print();
  return 0;
}

int Main(int argc, char** argv) {
  std::string cache_dir;
  std::vector<std::string> base;
  std::vector<std::string> names = kAllManifests;
  std::string phase = "match", grid;
  bool verbose = false;
  int jobs = 2;
  std::vector<std::string> debug_pairs;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (arg == "--cache" && i + 1 < argc) {
      cache_dir = argv[++i];
    } else if (arg == "--manifests" && i + 1 < argc) {
      names = absl::StrSplit(argv[++i], ',');
    } else if (arg == "--phase" && i + 1 < argc) {
      phase = argv[++i];
    } else if (arg == "--grid" && i + 1 < argc) {
      grid = argv[++i];
    } else if (arg == "--debug" && i + 1 < argc) {
      debug_pairs = absl::StrSplit(argv[++i], ',');
    } else if (arg == "--jobs" && i + 1 < argc) {
      jobs = static_cast<int>(Num("--jobs", argv[++i]));
      if (jobs < 1) Die("--jobs must be at least 1");
    } else if (arg == "-v") {
      verbose = true;
    } else if (arg.find('=') != std::string::npos) {
      base.push_back(arg);
    } else {
      Die(absl::StrCat("unknown argument '", arg, "'"));
    }
  }
  const std::string shrec = DataRoot() + "/shrec07";
  // Meshes per (manifest, shape options), kept across the grid's configurations.
  std::map<std::string, ManifestData> loaded;
  auto load = [&](const std::string& name, const PrepareOptions& prep) -> const ManifestData& {
    const std::string key = absl::StrCat(name, "|", prep.shape.CacheKey());
    auto it = loaded.find(key);
    if (it != loaded.end()) return it->second;
    ManifestData md;
    md.manifest = OrExit(LoadEvalManifest(shrec, name), name);
    double prep_seconds = 0;
    for (int id : md.manifest.manifest.ids) {
      EvalMesh em = OrExit(PrepareEvalMesh(shrec, md.manifest, id, prep), absl::StrCat("mesh ", id));
      prep_seconds += em.seconds;
      md.meshes.emplace(id, std::move(em));
    }
    std::fprintf(stderr, "%s: %zu meshes prepared in %.1f s\n", name.c_str(), md.meshes.size(),
                 prep_seconds);
    return loaded.emplace(key, std::move(md)).first->second;
  };
  const std::vector<std::vector<std::string>> configs = Grid(grid);
  if (phase == "dense") return DenseCrossValidation(shrec, names, base, configs, jobs);
  for (size_t ci = 0; ci < configs.size(); ++ci) {
    PrepareOptions prep;
    prep.cache_dir = cache_dir;
    SparseMatchOptions match;
    Apply(base, &prep, &match);
    Apply(configs[ci], &prep, &match);
    const std::string label = configs[ci].empty() ? "base" : absl::StrJoin(configs[ci], " ");
    std::printf("# config %zu: %s\n#   shape %s\n#   match %s\n", ci, label.c_str(),
                prep.shape.CacheKey().c_str(), match.CacheKey().c_str());
    Table table({"manifest", "pairs", "failed", "(m, m')", "plain <= .05/.10/.25",
                 "group <= .05/.10/.25", "oracle <= .10", "decisions right", "pairs right",
                 "s/pair", "search s/pair"});
    double sum_dec = 0, sum_g10 = 0, sum_pairs = 0;
    int count = 0;
    for (const std::string& name : names) {
      const ManifestData& md = load(name, prep);
      if (!debug_pairs.empty()) {
        DebugPairs(md, match, debug_pairs);
        continue;
      }
      if (phase == "features") {
        PrintDiagrams(md);
        continue;
      }
      const Figure fig = MatchAll(md, match);
      const auto p = FractionWithin(fig.plain, kThresholds);
      const auto s = FractionWithin(fig.symmetric, kThresholds);
      const double dec = static_cast<double>(fig.decisions_right) / std::max(1, fig.decisions);
      const double pairs_right = static_cast<double>(fig.pairs_right) / std::max(1, fig.pairs);
      sum_dec += dec;
      sum_g10 += s[1];
      sum_pairs += pairs_right;
      ++count;
      std::string counts;
      for (const auto& [mm, n] : fig.counts) {
        absl::StrAppend(&counts, counts.empty() ? "" : " ", mm.first, "->", mm.second, ":", n);
      }
      if (!grid.empty()) {
        std::printf(
            "R %zu %-18s plain10 %5.1f g05 %5.1f g10 %5.1f g25 %5.1f oracle10 %5.1f "
            "dec %5.1f pairs %5.1f failed %d s/pair %.3f\n",
            ci, name.c_str(), 100 * p[1], 100 * s[0], 100 * s[1], 100 * s[2],
            100 * FractionWithin(fig.oracle, {0.10})[0], 100 * dec, 100 * pairs_right, fig.failed,
            fig.seconds / fig.pairs);
      }
      table.AddRow({name, absl::StrCat(fig.pairs), absl::StrCat(fig.failed), counts,
                    absl::StrCat(Pct(p[0]), " / ", Pct(p[1]), " / ", Pct(p[2])),
                    absl::StrCat(Pct(s[0]), " / ", Pct(s[1]), " / ", Pct(s[2])),
                    Pct(FractionWithin(fig.oracle, {0.10})[0]), Pct(dec), Pct(pairs_right),
                    absl::StrFormat("%.3f", fig.seconds / fig.pairs),
                    absl::StrFormat("%.3f", fig.search_seconds / fig.pairs)});
      if (verbose) {
        for (const std::string& b : fig.bad) std::printf("  %s: %s\n", name.c_str(), b.c_str());
      }
    }
    if (phase == "match" && debug_pairs.empty()) {
      if (grid.empty()) table.Print();
      if (count > 0) {
        std::printf("S %zu mean dec %5.1f g10 %5.1f pairs %5.1f  | %s\n", ci, 100 * sum_dec / count,
                    100 * sum_g10 / count, 100 * sum_pairs / count, label.c_str());
      }
    }
    std::fflush(stdout);
  }
  return 0;
}

}  // namespace
}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
