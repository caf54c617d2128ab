#include "core/eval/manifest_eval.h"

#include <algorithm>
#include <chrono>
#include <map>
#include <mutex>
#include <utility>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/eval/benchmark_error.h"
#include "core/eval/landmarks.h"
#include "core/eval/svg_histogram.h"
#include "core/util/file_util.h"
#include "core/util/json_writer.h"
#include "core/util/parallel_for.h"

namespace fuzzygeo {
namespace {

using Clock = std::chrono::steady_clock;

std::string AutoPairsJson(const AutoManifestResult& r);

// What the paper says for each category (Section 5.1 / 5.2), for the report.
std::string PaperSays(const std::string& category) {
  if (category == "Octopus") {
    return "ICD: the first permutation is always correct; in more than 70% of pairs the first 16 "
           "are all correct. GDD: in about 40% of pairs no correct one among the first 16; about "
           "32,768 permutations needed to collect all 16.";
  }
  if (category == "Human") {
    return "ICD: in almost all pairs the two correct permutations come first. GDD: first correct "
           "in about 90% of pairs, both correct picked in only about 60%.";
  }
  if (category == "Ant") return "ICD: in almost all pairs the two correct permutations come first.";
  if (category == "Hand") {
    return "ICD: in about 80% of pairs the correct permutation is within the first two.";
  }
  if (category == "Armadillo" || category == "Fourleg") {
    return "Beam search (m into m' points, pruning from level 5) generally finds a spatially "
           "consistent correspondence, with some failures (Figures 10, 11).";
  }
  return "";
}

void WriteSummaryRowJson(JsonWriter& j, const Figure5Summary& s) {
  j.BeginObject().Key("pairs").Int(s.pairs).Key("k").Int(s.k);
  j.Key("first_correct_is_1").Double(s.first_correct_is_1);
  j.Key("first_correct_within_2").Double(s.first_correct_within_2);
  j.Key("all_k_in_first_k").Double(s.all_k_in_first_k);
  j.Key("none_in_first_k").Double(s.none_in_first_k);
  j.Key("mean_correct_in_top_k").Double(s.mean_correct_in_top_k);
  j.Key("median_all_correct").Int(s.median_all_correct);
  j.Key("max_all_correct").Int(s.max_all_correct).EndObject();
}

std::string PermutationJson(const Manifest& m, const PermutationManifestResult& r) {
  JsonWriter j;
  j.BeginObject().Key("name").String(m.name).Key("scorer").String(r.scorer);
  j.Key("seconds").Double(r.seconds).Key("pairs").BeginArray();
  for (const PairStatistics& p : r.pairs) {
    j.BeginObject().Key("a").Int(p.a).Key("b").Int(p.b).Key("first_correct").Int(p.first_correct);
    j.Key("correct_in_top_k").Int(p.correct_in_top_k).Key("all_correct").Int(p.all_correct);
    j.EndObject();
  }
  j.EndArray().Key("summary");
  WriteSummaryRowJson(j, r.summary);
  return j.EndObject().str();
}

std::string BeamJson(const Manifest& m, const BeamManifestResult& r) {
  JsonWriter j;
  j.BeginObject().Key("name").String(m.name).Key("scorer").String(r.scorer);
  j.Key("seconds").Double(r.seconds).Key("pairs").BeginArray();
  for (const BeamPairResult& p : r.pairs) {
    j.BeginObject().Key("a").Int(p.a).Key("b").Int(p.b).Key("best_is_correct").Bool(p.best_is_correct);
    j.Key("points_correct").Int(p.points_correct).Key("best_map").IntArray(p.best_map);
    j.Key("best_score").Double(p.best_score).EndObject();
  }
  j.EndArray().Key("summary").BeginObject().Key("pairs").Int(static_cast<int64_t>(r.pairs.size()));
  j.Key("fraction_correct").Double(r.fraction_correct);
  j.Key("mean_points_correct").Double(r.mean_points_correct).Key("m").Int(m.m()).EndObject();
  return j.EndObject().str();
}

std::string Pct(double x) { return absl::StrFormat("%.1f%%", 100 * x); }

// Fractions of the errors within each of kDenseThresholds, "0.xxx / 0.xxx / 0.xxx".
std::string Fractions(const std::vector<double>& errors) {
  const std::vector<double> f = FractionWithin(errors, kDenseThresholds);
  return absl::StrFormat("%.3f / %.3f / %.3f", f[0], f[1], f[2]);
}

absl::Status WriteReportFiles(const std::string& dir, const std::vector<ManifestResult>& results,
                         double total_seconds, const std::string& settings) {
  std::string md = absl::StrCat("# fuzzygeo eval report\n\nSettings: ", settings,
                                ". Total wall time ", absl::StrFormat("%.1f s", total_seconds),
                                ".\n");
  bool any_permutation = false;
  for (const ManifestResult& mr : results) any_permutation |= !mr.permutation.empty();
  if (any_permutation) {
    absl::StrAppend(
        &md,
        "\nPermutation manifests: fraction of pairs whose first permutation is correct (first = "
        "1), whose first correct one is 1st or 2nd (first <= 2), whose first k are all correct "
        "(k = number of correct maps), with none correct in the first k; and the rank at which "
        "the last correct map appears (median / max). Ties are ranked pessimistically.\n\n"
        "| manifest | scorer | pairs | k | first = 1 | first <= 2 | all k in first k | none in "
        "first k | last correct: median / max | time |\n|---|---|---|---|---|---|---|---|---|---|"
        "\n");
  }
  std::string beam_md;
  for (const ManifestResult& mr : results) {
    for (const PermutationManifestResult& r : mr.permutation) {
      const Figure5Summary& s = r.summary;
      absl::StrAppend(&md, "| ", mr.manifest.name, " | ", absl::AsciiStrToUpper(r.scorer), " | ",
                      s.pairs, " | ", s.k, " | ", Pct(s.first_correct_is_1), " | ",
                      Pct(s.first_correct_within_2), " | ", Pct(s.all_k_in_first_k), " | ",
                      Pct(s.none_in_first_k), " | ", s.median_all_correct, " / ",
                      s.max_all_correct, " | ", absl::StrFormat("%.1f s", r.seconds), " |\n");
      if (absl::Status st = WriteFileAtomically(
              absl::StrCat(dir, "/", mr.manifest.name, "-", r.scorer, ".json"),
              PermutationJson(mr.manifest, r) + "\n");
          !st.ok()) {
        return st;
      }
    }
    for (const BeamManifestResult& r : mr.beam) {
      absl::StrAppend(&beam_md, "| ", mr.manifest.name, " | ", absl::AsciiStrToUpper(r.scorer),
                      " | ", r.pairs.size(), " | ", Pct(r.fraction_correct), " | ",
                      absl::StrFormat("%.2f of %d", r.mean_points_correct, mr.manifest.m()), " | ",
                      absl::StrFormat("%.1f s", r.seconds), " |\n");
      if (absl::Status st = WriteFileAtomically(
              absl::StrCat(dir, "/", mr.manifest.name, "-", r.scorer, ".json"),
              BeamJson(mr.manifest, r) + "\n");
          !st.ok()) {
        return st;
      }
    }
    // Figure-5-style histograms, one SVG per permutation manifest with every scorer.
    if (mr.permutation.empty()) continue;
    std::vector<HistogramPanel> panels(3);
    panels[0].title = "(1) first correct permutation";
    panels[1].title = absl::StrCat("(2) correct among the first ", mr.manifest.correct.size());
    panels[2].title = "(3) all correct permutations included";
    std::vector<int64_t> all_first, all_last;
    for (const auto& r : mr.permutation) {
      for (const auto& p : r.pairs) {
        all_first.push_back(p.first_correct);
        all_last.push_back(p.all_correct);
      }
    }
    const RankHistogram h1 = HistogramOfRanks(all_first), h3 = HistogramOfRanks(all_last);
    auto labels = [](const RankHistogram& h) {
      std::vector<std::string> l;
      for (size_t i = 0; i < h.upper.size(); ++i) {
        const int64_t lo = i == 0 ? 1 : h.upper[i - 1] + 1;
        l.push_back(lo == h.upper[i] ? absl::StrCat(lo) : absl::StrCat(lo, "-", h.upper[i]));
      }
      return l;
    };
    panels[0].bin_labels = labels(h1);
    panels[2].bin_labels = labels(h3);
    for (size_t c = 0; c <= mr.manifest.correct.size(); ++c) {
      panels[1].bin_labels.push_back(absl::StrCat(c));
    }
    static const char* kColors[] = {"#2ca02c", "#d62728", "#1f77b4", "#ff7f0e"};
    for (size_t si = 0; si < mr.permutation.size(); ++si) {
      const auto& r = mr.permutation[si];
      const double n = std::max<size_t>(1, r.pairs.size());
      std::vector<int64_t> first, last;
      std::vector<double> in_k(mr.manifest.correct.size() + 1, 0);
      for (const auto& p : r.pairs) {
        first.push_back(p.first_correct);
        last.push_back(p.all_correct);
        in_k[p.correct_in_top_k] += 1 / n;
      }
      auto fractions = [&](const std::vector<int64_t>& ranks, const RankHistogram& bins) {
        std::vector<double> v(bins.upper.size(), 0);
        for (int64_t rk : ranks) {
          size_t b = 0;
          while (bins.upper[b] < rk) ++b;
          v[b] += 1 / n;
        }
        return v;
      };
      const std::string label = absl::AsciiStrToUpper(r.scorer);
      const std::string color = kColors[si % 4];
      panels[0].series.push_back({label, color, fractions(first, h1)});
      panels[1].series.push_back({label, color, in_k});
      panels[2].series.push_back({label, color, fractions(last, h3)});
    }
    if (absl::Status st = WriteFileAtomically(
            absl::StrCat(dir, "/", mr.manifest.name, "-figure5.svg"),
            RenderHistogramSvg(absl::StrCat(mr.manifest.name, " (", mr.manifest.category, ", m = ",
                                            mr.manifest.m(), ")"),
                               panels));
        !st.ok()) {
      return st;
    }
  }
  std::string auto_md, auto_failed;
  std::vector<DenseManifestSummary> auto_summaries;
  for (const ManifestResult& mr : results) {
    if (!mr.automatic.has_value()) continue;
    const AutoManifestResult& r = *mr.automatic;
    const DenseManifestSummary& s = r.summary;
    auto_summaries.push_back(s);
    absl::StrAppend(&auto_md, "| ", s.name, " | ", s.pairs, " | ", s.failed_pairs.size(), " | ",
                    Fractions(s.dense.plain), " | ", Fractions(s.dense.symmetric), " | ",
                    Fractions(s.dense_landmarks.plain), " | ",
                    Fractions(s.dense_landmarks.symmetric), " | ", Fractions(s.sparse.plain),
                    " | ", Fractions(s.sparse.symmetric), " | ",
                    absl::StrFormat("%.2f", s.seconds_per_pair), " |\n");
    for (const std::string& f : s.failed_pairs) {
      absl::StrAppend(&auto_failed, "- ", s.name, " ", f, "\n");
    }
    if (absl::Status st = WriteFileAtomically(
            absl::StrCat(dir, "/", s.name, "-auto.json"),
            absl::StrCat("{\"summary\": ", DenseManifestJson(s), ", \"pairs\": ",
                         AutoPairsJson(r), "}\n"));
        !st.ok()) {
      return st;
    }
    if (absl::Status st =
            WriteFileAtomically(absl::StrCat(dir, "/", s.name, "-auto-curves.svg"),
                                DenseErrorCurvesSvg({s}, absl::StrCat(s.name, ", automatic")));
        !st.ok()) {
      return st;
    }
  }
  if (!auto_md.empty()) {
    absl::StrAppend(
        &md,
        "\nAutomatic mode (MatchShapes with its defaults: sparse correspondence + dense map, no "
        "landmarks), scored by the benchmark protocol of Blended Intrinsic Maps: fraction of "
        "errors (geodesic distance on B from the image to the true point, over sqrt(area of B)) "
        "within 0.05 / 0.10 / 0.25. Points: the manifest's points through the dense map, plain "
        "and with the manifest's symmetry group; landmarks: every landmark, plain and with the "
        "category's flip; sparse: each sparse match through its nearest manifest point. Every "
        "pair counts; a failed pair counts with error 1. Error curves: "
        "auto-error-curves.svg.\n\n| manifest | pairs | failed | points plain | points, group "
        "| landmarks plain | landmarks, flip | sparse plain | sparse, group | s / pair "
        "|\n|---|---|---|---|---|---|---|---|---|---|\n",
        auto_md);
    if (!auto_failed.empty()) absl::StrAppend(&md, "\nFailed pairs:\n\n", auto_failed);
    if (absl::Status st = WriteFileAtomically(
            dir + "/auto-error-curves.svg",
            DenseErrorCurvesSvg(auto_summaries, "automatic mode (MatchShapes)"));
        !st.ok()) {
      return st;
    }
  }
  if (!beam_md.empty()) {
    absl::StrAppend(&md,
                    "\nBeam manifests (Section 5.2): fraction of pairs whose best leaf is a correct "
                    "map, and how many of the m points the best leaf maps correctly (best over "
                    "the correct maps).\n\n| manifest | scorer | pairs | best leaf correct | "
                    "points correct | time |\n|---|---|---|---|---|---|\n",
                    beam_md);
  }
  absl::StrAppend(&md, "\n## What the paper reports\n\n");
  std::map<std::string, bool> seen;
  for (const ManifestResult& mr : results) {
    if (seen[mr.manifest.category]) continue;
    seen[mr.manifest.category] = true;
    absl::StrAppend(&md, "- **", mr.manifest.category, "**: ", PaperSays(mr.manifest.category),
                    "\n");
  }
  return WriteFileAtomically(dir + "/summary.md", md);
}

// Per pair: the failure, or the mean errors and the symmetry chosen.
std::string AutoPairsJson(const AutoManifestResult& r) {
  const auto mean = MeanError;
  JsonWriter j;
  j.BeginArray();
  for (const AutoPairResult& p : r.pairs) {
    j.BeginObject().Key("a").Int(p.a).Key("b").Int(p.b);
    if (!p.failure.empty()) j.Key("failed").String(p.failure);
    j.Key("sparse_matches").Int(p.sparse_matches);
    j.Key("points_mean_plain").Double(mean(p.score.dense_plain));
    j.Key("points_mean_symmetric").Double(mean(p.score.dense_symmetric));
    j.Key("group_element").Int(p.score.dense_group_element);
    j.Key("landmarks_mean_plain").Double(mean(p.score.landmarks_plain));
    j.Key("landmarks_mean_symmetric").Double(mean(p.score.landmarks_symmetric));
    j.Key("landmarks_flipped").Bool(p.score.landmarks_flipped);
    j.Key("sparse_mean_symmetric").Double(mean(p.score.sparse_symmetric));
    j.Key("sparse_errors_symmetric").BeginArray();
    for (double e : p.score.sparse_symmetric) j.Double(e);
    j.EndArray().Key("sparse_source_offsets").BeginArray();
    for (double e : p.score.sparse_source_offset) j.Double(e);
    j.EndArray().Key("sparse_confidences").BeginArray();
    for (double c : p.score.sparse_confidence) j.Double(c);
    j.EndArray();
    j.Key("seconds").Double(p.seconds).EndObject();
  }
  return j.EndArray().str();
}

// Serialises progress callbacks from worker threads.
class Progress {
 public:
  Progress(const EvalOptions& options, std::string label, int total)
      : fn_(options.progress), label_(std::move(label)), total_(total) {}
  void Step() {
    if (!fn_) return;
    std::lock_guard<std::mutex> lock(mu_);
    fn_(label_, ++done_, total_);
  }

 private:
  const std::function<void(const std::string&, int, int)>& fn_;
  std::string label_;
  int total_;
  int done_ = 0;
  std::mutex mu_;
};

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

absl::Status PairError(const Manifest& m, int a, int b, const absl::Status& s) {
  return absl::Status(s.code(), absl::StrCat(m.name, " pair ", a, "-", b, ": ", s.message()));
}

// Every pair through the backend's MatchShapes, scored against the ground truth.
absl::Status RunAutomatic(const Manifest& m, const std::string& shrec,
                          const std::map<int, EvalMesh>& meshes,
                          const std::vector<std::pair<int, int>>& pairs, EvalBackend& backend,
                          const EvalOptions& options, ManifestResult* mr) {
  const int num_landmarks = static_cast<int>(meshes.begin()->second.landmarks.size());
  for (const auto& [id, em] : meshes) {
    if (static_cast<int>(em.landmarks.size()) != num_landmarks) {
      return absl::InvalidArgumentError(absl::StrCat(
          m.name, ": mesh ", id, " has ", em.landmarks.size(), " landmarks, mesh ",
          meshes.begin()->first, " has ", num_landmarks));
    }
  }
  absl::StatusOr<std::vector<int>> flip = ReadSymmetryFlip(
      absl::StrCat(shrec, "/gt/", Shrec07CategoryNumber(m.ids.front()), ".sym.info"),
      num_landmarks);
  if (!flip.ok()) return flip.status();

  // The ground truth of every mesh: distance fields from its landmarks and its area.
  std::map<int, BenchmarkMesh> truth;
  std::mutex mu;
  Progress truth_progress(options, absl::StrCat(m.name, ": landmark distances"),
                          static_cast<int>(m.ids.size()));
  absl::Status st =
      ParallelFor(static_cast<int>(m.ids.size()), options.jobs, [&](int i) -> absl::Status {
        const EvalMesh& em = meshes.at(m.ids[i]);
        BenchmarkMesh bm;
        bm.landmarks = em.landmarks;
        absl::StatusOr<Eigen::MatrixXd> fields = backend.LandmarkDistanceFields(em);
        absl::StatusOr<double> area = fields.ok() ? backend.SurfaceArea(em) : fields.status();
        if (!area.ok()) {
          return absl::Status(area.status().code(),
                              absl::StrCat("mesh ", em.id, ": ", area.status().message()));
        }
        bm.landmark_distances = *std::move(fields);
        bm.surface_area = *area;
        truth_progress.Step();
        std::lock_guard<std::mutex> lock(mu);
        truth[em.id] = std::move(bm);
        return absl::OkStatus();
      });
  if (!st.ok()) return st;

  AutoManifestResult r;
  r.summary.name = m.name;
  r.summary.mode = "automatic";
  r.pairs.resize(pairs.size());
  const auto start = Clock::now();
  Progress progress(options, absl::StrCat(m.name, ": MatchShapes"),
                    static_cast<int>(pairs.size()));
  st = ParallelFor(static_cast<int>(pairs.size()), options.jobs, [&](int i) -> absl::Status {
    const auto [ia, ib] = pairs[i];
    AutoPairResult& p = r.pairs[i];
    p.a = ia;
    p.b = ib;
    const auto call = Clock::now();
    absl::StatusOr<PairCorrespondence> corr = backend.MatchShapes(meshes.at(ia), meshes.at(ib));
    p.seconds = SecondsSince(call);
    if (!corr.ok()) {
      if (!IsPairFailure(corr.status())) return PairError(m, ia, ib, corr.status());
      p.failure = absl::StrCat(absl::StatusCodeToString(corr.status().code()), ": ",
                               corr.status().message());
      p.score = FailedPairScore(m, num_landmarks);
    } else {
      absl::StatusOr<PairScore> score = ScorePair(m, *flip, truth.at(ia), truth.at(ib), *corr);
      if (!score.ok()) return PairError(m, ia, ib, score.status());
      p.score = *std::move(score);
      p.sparse_matches = static_cast<int>(corr->sparse_source.size());
      p.sparse_source = corr->sparse_source;
      p.sparse_target = corr->sparse_target;
    }
    progress.Step();
    return absl::OkStatus();
  });
  if (!st.ok()) return st;
  r.seconds = SecondsSince(start);
  double call_seconds = 0;
  for (const AutoPairResult& p : r.pairs) {
    r.summary.Add(p.score);
    if (!p.failure.empty()) r.summary.failed_pairs.push_back(absl::StrCat(p.a, "-", p.b, ": ", p.failure));
    call_seconds += p.seconds;
  }
  r.summary.seconds_per_pair = call_seconds / std::max<size_t>(1, r.pairs.size());
  mr->automatic = std::move(r);
  return absl::OkStatus();
}

absl::StatusOr<PermutationManifestResult> RunPermutations(const Manifest& m,
                                                  const std::map<int, EvalMesh>& meshes,
                                                  const std::vector<std::pair<int, int>>& pairs,
                                                  const std::string& scorer, EvalBackend& backend,
                                                  const EvalOptions& options) {
  const auto start = Clock::now();
  Progress progress(options, absl::StrCat(m.name, " ", scorer), static_cast<int>(pairs.size()));
  PermutationManifestResult r;
  r.scorer = scorer;
  r.pairs.resize(pairs.size());
  absl::Status st = ParallelFor(static_cast<int>(pairs.size()), options.jobs, [&](int i) -> absl::Status {
    const auto [ia, ib] = pairs[i];
    const EvalMesh& a = meshes.at(ia);
    const EvalMesh& b = meshes.at(ib);
    absl::StatusOr<std::vector<CorrectMapRank>> ranks =
        backend.RankCorrectMaps(scorer, a, a.points, b, b.points, m.correct);
    if (!ranks.ok()) return PairError(m, ia, ib, ranks.status());
    r.pairs[i] = Figure5Statistics(*ranks);
    r.pairs[i].a = ia;
    r.pairs[i].b = ib;
    progress.Step();
    return absl::OkStatus();
  });
  if (!st.ok()) return st;
  r.summary = Summarize(r.pairs, static_cast<int>(m.correct.size()));
  r.seconds = SecondsSince(start);
  return r;
}

absl::StatusOr<BeamManifestResult> RunBeam(const Manifest& m, const std::map<int, EvalMesh>& meshes,
                                   const std::vector<std::pair<int, int>>& pairs,
                                   const std::string& scorer, EvalBackend& backend,
                                   const EvalOptions& options) {
  const auto start = Clock::now();
  Progress progress(options, absl::StrCat(m.name, " ", scorer), static_cast<int>(pairs.size()));
  BeamManifestResult r;
  r.scorer = scorer;
  r.pairs.resize(pairs.size());
  absl::Status st = ParallelFor(static_cast<int>(pairs.size()), options.jobs, [&](int i) -> absl::Status {
    const auto [ia, ib] = pairs[i];
    const EvalMesh& a = meshes.at(ia);
    const EvalMesh& b = meshes.at(ib);
    absl::StatusOr<std::optional<ScoredMap>> best =
        backend.BestBeamMap(scorer, a, a.points, b, b.target_points, options.beam);
    if (!best.ok()) return PairError(m, ia, ib, best.status());
    BeamPairResult bp;
    bp.a = ia;
    bp.b = ib;
    if (best->has_value()) {
      bp.best_map.assign((*best)->map.begin(), (*best)->map.end());
      bp.best_score = (*best)->score;
      for (const auto& c : m.correct) {
        int agree = 0;
        for (size_t k = 0; k < c.size() && k < bp.best_map.size(); ++k) {
          agree += bp.best_map[k] == c[k];
        }
        bp.points_correct = std::max(bp.points_correct, agree);
        bp.best_is_correct = bp.best_is_correct || agree == m.m();
      }
    }
    r.pairs[i] = bp;
    progress.Step();
    return absl::OkStatus();
  });
  if (!st.ok()) return st;
  for (const BeamPairResult& p : r.pairs) {
    r.fraction_correct += p.best_is_correct;
    r.mean_points_correct += p.points_correct;
  }
  r.fraction_correct /= std::max<size_t>(1, r.pairs.size());
  r.mean_points_correct /= std::max<size_t>(1, r.pairs.size());
  r.seconds = SecondsSince(start);
  return r;
}

}  // namespace

int Shrec07CategoryNumber(int mesh_id) { return (mesh_id - 1) / 20 + 1; }

bool IsPairFailure(const absl::Status& status) {
  switch (status.code()) {
    case absl::StatusCode::kFailedPrecondition:
    case absl::StatusCode::kInvalidArgument:
    case absl::StatusCode::kOutOfRange:
    case absl::StatusCode::kResourceExhausted:
    case absl::StatusCode::kDeadlineExceeded:
    case absl::StatusCode::kInternal:
      return true;
    default:
      return false;
  }
}

absl::StatusOr<ManifestResult> EvaluateManifest(const Manifest& manifest,
                                                const std::string& shrec07_dir,
                                                EvalBackend& backend, const EvalOptions& options) {
  ManifestResult mr;
  mr.manifest = manifest;
  const Manifest& m = mr.manifest;
  // Every mesh known to the backend (e.g. uploaded by hash: nothing is sent twice), with its
  // landmarks.
  std::map<int, EvalMesh> meshes;
  std::mutex meshes_mu;
  Progress upload_progress(options, absl::StrCat(m.name, ": meshes"),
                           static_cast<int>(m.ids.size()));
  absl::Status st = ParallelFor(static_cast<int>(m.ids.size()), options.jobs, [&](int i) -> absl::Status {
    const int id = m.ids[i];
    absl::StatusOr<std::vector<VertexId>> landmarks =
        ReadLandmarkVertexIds(m.LandmarksPath(shrec07_dir, id));
    if (!landmarks.ok()) return landmarks.status();
    EvalMesh em;
    em.id = id;
    em.landmarks = *landmarks;
    absl::StatusOr<std::vector<VertexId>> pts = SelectLandmarks(*landmarks, m.points);
    if (!pts.ok()) return pts.status();
    em.points = *std::move(pts);
    if (m.task == ManifestTask::kBeam) {
      absl::StatusOr<std::vector<VertexId>> tp = SelectLandmarks(*landmarks, m.target_points);
      if (!tp.ok()) return tp.status();
      em.target_points = *std::move(tp);
    }
    absl::StatusOr<std::string> handle = backend.AddMesh(m.MeshPath(shrec07_dir, id));
    if (!handle.ok()) return handle.status();
    em.handle = *std::move(handle);
    upload_progress.Step();
    std::lock_guard<std::mutex> lock(meshes_mu);
    meshes[id] = std::move(em);
    return absl::OkStatus();
  });
  if (!st.ok()) return st;

  std::vector<std::pair<int, int>> pairs = m.Pairs();
  if (options.max_pairs > 0 && static_cast<int>(pairs.size()) > options.max_pairs) {
    pairs.resize(options.max_pairs);
  }
  if (options.automatic) {
    st = RunAutomatic(m, shrec07_dir, meshes, pairs, backend, options, &mr);
    if (!st.ok()) return st;
    return mr;
  }
  for (const std::string& scorer : options.scorers) {
    if (m.task == ManifestTask::kPermutation) {
      absl::StatusOr<PermutationManifestResult> r =
          RunPermutations(m, meshes, pairs, scorer, backend, options);
      if (!r.ok()) return r.status();
      mr.permutation.push_back(*std::move(r));
    } else {
      absl::StatusOr<BeamManifestResult> r = RunBeam(m, meshes, pairs, scorer, backend, options);
      if (!r.ok()) return r.status();
      mr.beam.push_back(*std::move(r));
    }
  }
  return mr;
}

absl::Status WriteManifestReport(const std::string& dir, const std::vector<ManifestResult>& results,
                                 double seconds, const std::string& settings) {
  return WriteReportFiles(dir, results, seconds, settings);
}

std::string ManifestResultsJson(const std::vector<ManifestResult>& results,
                                const std::string& settings, double seconds) {
  JsonWriter j;
  j.BeginObject().Key("settings").String(settings).Key("seconds").Double(seconds);
  j.Key("manifests").BeginArray();
  std::string body;
  // Appended in two steps: GCC 12 warns (-Wrestrict, a false positive) on `"," + string&&`.
  auto append = [&body](const std::string& object) {
    if (!body.empty()) body += ',';
    body += object;
  };
  for (const ManifestResult& mr : results) {
    for (const auto& r : mr.permutation) append(PermutationJson(mr.manifest, r));
    for (const auto& r : mr.beam) append(BeamJson(mr.manifest, r));
    if (mr.automatic.has_value()) append(DenseManifestJson(mr.automatic->summary));
  }
  return absl::StrCat(j.str(), body, "]}");
}

std::string ManifestResultsTable(const std::vector<ManifestResult>& results,
                                 const std::string& settings, double seconds) {
  std::string out = absl::StrCat(settings, "\n\n");
  bool ranked = false, automatic = false;
  for (const ManifestResult& mr : results) {
    ranked = ranked || !mr.permutation.empty() || !mr.beam.empty();
    automatic = automatic || mr.automatic.has_value();
  }
  if (ranked) {
    absl::StrAppendFormat(&out, "%-26s %-6s %6s %4s %10s %10s %12s %12s %16s %9s\n", "manifest",
                          "scorer", "pairs", "k", "first=1", "first<=2", "all k in k",
                          "none in k", "last: med/max", "time");
  }
  for (const ManifestResult& mr : results) {
    for (const auto& r : mr.permutation) {
      const Figure5Summary& s = r.summary;
      absl::StrAppendFormat(&out, "%-26s %-6s %6d %4d %10s %10s %12s %12s %16s %8.1fs\n",
                            mr.manifest.name, absl::AsciiStrToUpper(r.scorer), s.pairs, s.k,
                            Pct(s.first_correct_is_1), Pct(s.first_correct_within_2),
                            Pct(s.all_k_in_first_k), Pct(s.none_in_first_k),
                            absl::StrCat(s.median_all_correct, " / ", s.max_all_correct),
                            r.seconds);
    }
    for (const auto& r : mr.beam) {
      absl::StrAppendFormat(&out,
                            "%-26s %-6s %6d      best leaf correct %s, points correct %.2f of "
                            "%d %8.1fs\n",
                            mr.manifest.name, absl::AsciiStrToUpper(r.scorer),
                            static_cast<int>(r.pairs.size()), Pct(r.fraction_correct),
                            r.mean_points_correct, mr.manifest.m(), r.seconds);
    }
  }
  if (automatic) {
    if (ranked) out += "\n";
    absl::StrAppend(&out,
                    "automatic (MatchShapes, sparse + dense map): fractions of errors within "
                    "0.05 / 0.10 / 0.25 of sqrt(area of B);\npoints = the manifest's points "
                    "(group = its symmetry group), landmarks = every landmark (flip = the "
                    "category's), sparse = the sparse matches\n\n");
    absl::StrAppendFormat(&out, "%-20s %5s %6s  %-21s %-21s %-21s %-21s %-21s %-21s %7s %8s\n",
                          "manifest", "pairs", "failed", "points plain", "points group",
                          "landmarks plain", "landmarks flip", "sparse plain", "sparse group",
                          "s/pair", "time");
    std::string failed;
    for (const ManifestResult& mr : results) {
      if (!mr.automatic.has_value()) continue;
      const DenseManifestSummary& s = mr.automatic->summary;
      absl::StrAppendFormat(
          &out, "%-20s %5d %6d  %-21s %-21s %-21s %-21s %-21s %-21s %7.2f %7.1fs\n", s.name,
          s.pairs, static_cast<int>(s.failed_pairs.size()), Fractions(s.dense.plain),
          Fractions(s.dense.symmetric), Fractions(s.dense_landmarks.plain),
          Fractions(s.dense_landmarks.symmetric), Fractions(s.sparse.plain),
          Fractions(s.sparse.symmetric), s.seconds_per_pair, mr.automatic->seconds);
      for (const std::string& f : s.failed_pairs) {
        absl::StrAppend(&failed, "failed: ", s.name, " ", f, "\n");
      }
    }
    if (!failed.empty()) absl::StrAppend(&out, "\n", failed);
    std::string calibration;
    for (const ManifestResult& mr : results) {
      if (!mr.automatic.has_value()) continue;
      const ConfidenceCalibration& c = mr.automatic->summary.confidence;
      if (c.Counted() == 0) continue;  // the backend gave no confidences
      absl::StrAppendFormat(&calibration, "%-20s", mr.automatic->summary.name);
      for (size_t i = 0; i < c.matches.size(); ++i) {
        absl::StrAppendFormat(&calibration, " %5.3f (%4d)", c.Fraction(static_cast<int>(i)),
                              c.matches[i]);
      }
      absl::StrAppendFormat(&calibration, " %8d\n", c.left_out);
    }
    if (!calibration.empty()) {
      absl::StrAppend(&out,
                      "\nsparse matches by confidence: fraction within 0.10 (with the group) and "
                      "how many, of the matches whose source is within 0.05 of a manifest "
                      "point\n\n");
      absl::StrAppendFormat(&out, "%-20s", "manifest");
      for (size_t i = 0; i + 1 < kConfidenceBins.size(); ++i) {
        const bool last = i + 2 == kConfidenceBins.size();
        absl::StrAppendFormat(&out, " %-12s",
                              absl::StrCat("[", kConfidenceBins[i], ", ", kConfidenceBins[i + 1],
                                           last ? "]" : ")"));
      }
      absl::StrAppendFormat(&out, " %8s\n%s", "left out", calibration);
    }
  }
  absl::StrAppendFormat(&out, "\ntotal wall time %.1f s\n", seconds);
  return out;
}

}  // namespace fuzzygeo
