// Choosing the default ScoringOptions (what RankPermutations and BeamSearch use when a request
// leaves the scoring options unset; issue 13, item 1) by leave-one-category-out cross-validation
// on the SHREC'07 permutation manifests, in process (core/eval/in_process_backend.h and
// EvaluateManifest: the figures `fuzzygeo eval` reports, without a server).
//
//   defaults_tuner [--sigmas 0.02,0.05,0.1] [--ps 1,2,4] [--norms none,cosine]
//                  [--methods heat,dijkstra] [--manifests octopus-tips,...] [--jobs 2]
//
// The objective of a setting on a set of categories is the mean over those categories of the
// fraction of pairs whose first k permutations are all the k correct ones (k = the number of
// correct maps: 16 for the octopus, 1 for the hand, whose figure is thus "first correct"); ties
// go to the higher mean fraction of pairs whose first permutation is correct, then to the
// earlier setting of the grid. Each category is one manifest (human-extremities-paper is a
// subset of human-extremities and is not a category of its own). For each held-out category
// the setting best on the others is chosen and its figure on the held-out one reported beside
// its in-sample figure; the last row is the setting best on all categories. The beam manifests
// (armadillo, fourleg) take no part: they are categories the choice never saw.
#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <vector>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "bench/bench_util.h"
#include "core/eval/in_process_backend.h"
#include "core/eval/manifest.h"
#include "core/eval/manifest_eval.h"
#include "core/pipeline/derived_data.h"
#include "core/pipeline/scoring_options.h"

namespace fuzzygeo::bench {
namespace {

[[noreturn]] void Die(const std::string& what) {
  std::fprintf(stderr, "defaults_tuner: %s\n", what.c_str());
  std::exit(1);
}

std::vector<double> Numbers(const std::string& flag, const std::string& list) {
  std::vector<double> out;
  for (absl::string_view s : absl::StrSplit(list, ',', absl::SkipEmpty())) {
    double d;
    if (!absl::SimpleAtod(s, &d)) Die(absl::StrCat(flag, ": '", s, "' is not a number"));
    out.push_back(d);
  }
  return out;
}

struct Setting {
  DistanceMethod method = DistanceMethod::kHeat;
  double sigma = 0.1;
  double p = 1;
  IcNormalization normalization = IcNormalization::kNone;

  std::string Label() const {
    return absl::StrFormat("%s, sigma %g, p %g, %s", DistanceMethodName(method), sigma, p,
                           IcNormalizationName(normalization));
  }
  // Everything else is core's default (area weights, the methods' own parameters).
  ScoringOptions Scoring() const {
    ScoringOptions s;
    s.distance = DistanceOptions();
    s.distance.method = method;
    s.ic = IcOptions();
    s.ic.sigma = Sigma::FractionOfDiameter(sigma);
    s.ic.p = p;
    s.ic.normalization = normalization;
    return s;
  }
};

struct Figures {
  std::vector<double> all_k;  // per category: fraction of pairs with the first k all correct
  std::vector<double> first;  // per category: fraction of pairs with the first one correct
};

// Mean over the categories `in` of each statistic.
std::pair<double, double> Mean(const Figures& f, const std::vector<int>& in) {
  double a = 0, b = 0;
  for (int c : in) {
    a += f.all_k[c];
    b += f.first[c];
  }
  return {a / in.size(), b / in.size()};
}

// The best setting on the categories `in` (see the header for the order).
int Best(const std::vector<Figures>& figures, const std::vector<int>& in) {
  int best = 0;
  for (size_t s = 1; s < figures.size(); ++s) {
    const auto [a, b] = Mean(figures[s], in);
    const auto [ba, bb] = Mean(figures[best], in);
    constexpr double kEps = 1e-12;  // fractions of the same pair counts compare exactly
    if (a > ba + kEps || (a > ba - kEps && b > bb + kEps)) best = static_cast<int>(s);
  }
  return best;
}

std::string Pct(double f) { return absl::StrFormat("%.1f%%", 100 * f); }

int Main(int argc, char** argv) {
  std::vector<double> sigmas = {0.02, 0.05, 0.10}, ps = {1, 2, 4};
  std::vector<std::string> norms = {"none", "cosine"}, methods = {"heat", "dijkstra"};
  std::vector<std::string> names = {"octopus-tips", "human-extremities", "ant-extremities",
                                    "hand-tips"};
  int jobs = 2;
  for (int i = 1; i < argc; ++i) {
    const std::string arg = argv[i];
    if (i + 1 >= argc) Die(absl::StrCat("'", arg, "' needs a value"));
    const std::string v = argv[++i];
    if (arg == "--sigmas") {
      sigmas = Numbers(arg, v);
    } else if (arg == "--ps") {
      ps = Numbers(arg, v);
    } else if (arg == "--norms") {
      norms = absl::StrSplit(v, ',', absl::SkipEmpty());
    } else if (arg == "--methods") {
      methods = absl::StrSplit(v, ',', absl::SkipEmpty());
    } else if (arg == "--manifests") {
      names = absl::StrSplit(v, ',', absl::SkipEmpty());
    } else if (arg == "--jobs") {
      jobs = std::max(1, static_cast<int>(Numbers(arg, v).at(0)));
    } else {
      Die(absl::StrCat("unknown argument '", arg, "'"));
    }
  }
  if (names.size() < 2) Die("cross-validation needs at least 2 categories");
  const std::string shrec = DataRoot() + "/shrec07";
  std::vector<Manifest> manifests;
  for (const std::string& n : names) {
    manifests.push_back(OrExit(LoadManifest(absl::StrCat(shrec, "/manifests/", n, ".json")), n));
    if (manifests.back().task != ManifestTask::kPermutation) {
      Die(absl::StrCat(n, " is not a permutation manifest"));
    }
  }
  std::vector<Setting> settings;
  for (const std::string& m : methods) {
    for (double sigma : sigmas) {
      for (double p : ps) {
        for (const std::string& n : norms) {
          Setting s;
          s.method = OrExit(ParseDistanceMethod(m), "--methods");
          s.sigma = sigma;
          s.p = p;
          s.normalization = OrExit(ParseIcNormalization(n), "--norms");
          settings.push_back(s);
        }
      }
    }
  }
  EvalOptions eval;
  eval.scorers = {"icd"};
  eval.jobs = jobs;
  std::vector<Figures> figures(settings.size());
  std::vector<std::string> header = {"#", "setting"};
  for (const std::string& n : names) header.push_back(n);
  header.push_back("mean");
  Table all(header);
  // One pipeline per distance method: each mesh's distances are computed once for all the
  // settings of that method, the IC per setting; a fresh one per method bounds the memory.
  for (size_t start = 0; start < settings.size();) {
    size_t end = start;
    while (end < settings.size() && settings[end].method == settings[start].method) ++end;
    InMemoryDerivedData data;
    InProcessEvalBackend backend(&data, {});
    for (size_t s = start; s < end; ++s) {
      backend.SetScorer("icd", settings[s].Scoring());
      std::vector<std::string> row = {absl::StrCat(s), settings[s].Label()};
      for (const Manifest& m : manifests) {
        const ManifestResult r = OrExit(EvaluateManifest(m, shrec, backend, eval), m.name);
        const Figure5Summary& sum = r.permutation.front().summary;
        figures[s].all_k.push_back(sum.all_k_in_first_k);
        figures[s].first.push_back(sum.first_correct_is_1);
        row.push_back(absl::StrCat(Pct(sum.all_k_in_first_k), " (", Pct(sum.first_correct_is_1),
                                   ")"));
      }
      std::vector<int> every(names.size());
      for (size_t c = 0; c < names.size(); ++c) every[c] = static_cast<int>(c);
      const auto [a, b] = Mean(figures[s], every);
      row.push_back(absl::StrCat(Pct(a), " (", Pct(b), ")"));
      all.AddRow(row);
      std::fprintf(stderr, "%zu/%zu %s: mean %.3f (%.3f)\n", s + 1, settings.size(),
                   settings[s].Label().c_str(), a, b);
    }
    start = end;
  }
  std::printf(
      "\n## Every setting: fraction of pairs whose first k permutations are all correct (first "
      "permutation correct), ICD, area weights\n\n");
  all.Print();

  Table loco({"held out", "setting chosen on the others", "in-sample (mean of the others)",
              "out-of-sample (held out)"});
  for (size_t h = 0; h < names.size(); ++h) {
    std::vector<int> in;
    for (size_t c = 0; c < names.size(); ++c) {
      if (c != h) in.push_back(static_cast<int>(c));
    }
    const int best = Best(figures, in);
    loco.AddRow({names[h], settings[best].Label(), Pct(Mean(figures[best], in).first),
                 Pct(figures[best].all_k[h])});
  }
  std::vector<int> every(names.size());
  for (size_t c = 0; c < names.size(); ++c) every[c] = static_cast<int>(c);
  const int chosen = Best(figures, every);
  // The leave-one-out estimate of the procedure: the mean of the held-out figures.
  double held_out = 0;
  for (size_t h = 0; h < names.size(); ++h) {
    std::vector<int> in;
    for (size_t c = 0; c < names.size(); ++c) {
      if (c != h) in.push_back(static_cast<int>(c));
    }
    held_out += figures[Best(figures, in)].all_k[h] / names.size();
  }
  loco.AddRow({"(none: all categories)", settings[chosen].Label(),
               Pct(Mean(figures[chosen], every).first),
               absl::StrCat(Pct(held_out), " (mean of the held-out figures)")});
  std::printf(
      "\n## Leave one category out: objective = mean over categories of the fraction of pairs "
      "with all k correct maps first\n\n");
  loco.Print();
  // For scale, the settings a user got before (the grid's, when it holds them).
  struct Reference {
    const char* name;
    Setting setting;
  };
  const Reference references[] = {
      {"the paper's (`--preset paper`)",
       {DistanceMethod::kDijkstra, 0.1, 1, IcNormalization::kNone}},
      {"the defaults before this choice", {DistanceMethod::kHeat, 0.1, 1, IcNormalization::kNone}},
  };
  for (const Reference& r : references) {
    for (size_t s = 0; s < settings.size(); ++s) {
      if (settings[s].Label() == r.setting.Label()) {
        std::printf("\n%s: %s, mean %s over all categories\n", r.name, r.setting.Label().c_str(),
                    Pct(Mean(figures[s], every).first).c_str());
      }
    }
  }
  return 0;
}

}  // namespace
}  // namespace fuzzygeo::bench

int main(int argc, char** argv) { return fuzzygeo::bench::Main(argc, argv); }
