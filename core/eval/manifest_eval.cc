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
#include "core/search/beam_search.h"
#include "core/util/file_util.h"
#include "core/util/json_writer.h"
#include "core/util/parallel_for.h"

namespace fuzzygeo {
namespace {

using Clock = std::chrono::steady_clock;

std::string AutoJson(const Manifest& m, const AutoManifestResult& r);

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

absl::Status WriteReportFiles(const std::string& dir, const std::vector<ManifestResult>& results,
                         double total_seconds, const std::string& settings) {
  std::string md = absl::StrCat(
      "# fuzzygeo eval report\n\nSettings: ", settings, ". Total wall time ",
      absl::StrFormat("%.1f s", total_seconds), ".\n\n",
      "Permutation manifests: fraction of pairs whose first permutation is correct (first = 1), "
      "whose first correct one is 1st or 2nd (first <= 2), whose first k are all correct "
      "(k = number of correct maps), with none correct in the first k; and the rank at which the "
      "last correct map appears (median / max). Ties are ranked pessimistically.\n\n"
      "| manifest | scorer | pairs | k | first = 1 | first <= 2 | all k in first k | none in "
      "first k | last correct: median / max | time |\n|---|---|---|---|---|---|---|---|---|---|\n");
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
  std::string auto_md;
  for (const ManifestResult& mr : results) {
    for (const AutoManifestResult& r : mr.automatic) {
      const auto plain = FractionWithin(r.plain, kAutoErrorThresholds);
      const auto sym = FractionWithin(r.symmetric, kAutoErrorThresholds);
      absl::StrAppend(&auto_md, "| ", mr.manifest.name, " | ", absl::AsciiStrToUpper(r.scorer),
                      " | ", r.m, " -> ", r.m_target, " | ", r.pairs, " | ", Pct(plain[0]), " / ",
                      Pct(plain[1]), " / ", Pct(plain[2]), " | ", Pct(sym[0]), " / ", Pct(sym[1]),
                      " / ", Pct(sym[2]), " |\n");
      if (absl::Status st = WriteFileAtomically(
              absl::StrCat(dir, "/", mr.manifest.name, "-auto-", r.scorer, ".json"),
              AutoJson(mr.manifest, r) + "\n");
          !st.ok()) {
        return st;
      }
    }
  }
  if (!auto_md.empty()) {
    absl::StrAppend(&md,
                    "\nAutomatic mode (feature points from HKS persistence, beam search): "
                    "fraction of matches whose benchmark error (geodesic distance on B to the "
                    "landmark nearest the source point, over sqrt(area of B)) is at most 0.05 / "
                    "0.10 / 0.25, plain and allowing the symmetric flip.\n\n| manifest | scorer "
                    "| m -> m' | pairs | plain | with flip |\n|---|---|---|---|---|---|\n",
                    auto_md);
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

std::string AutoJson(const Manifest& m, const AutoManifestResult& r) {
  JsonWriter j;
  j.BeginObject().Key("name").String(m.name).Key("mode").String("automatic");
  j.Key("scorer").String(r.scorer).Key("m").Int(r.m).Key("m_target").Int(r.m_target);
  j.Key("pairs").Int(r.pairs).Key("matches").Int(static_cast<int64_t>(r.plain.size()));
  j.Key("thresholds").DoubleArray(kAutoErrorThresholds);
  j.Key("within_plain").DoubleArray(FractionWithin(r.plain, kAutoErrorThresholds));
  j.Key("within_symmetric").DoubleArray(FractionWithin(r.symmetric, kAutoErrorThresholds));
  j.Key("seconds").Double(r.seconds);
  return j.EndObject().str();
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

// A mesh's feature points and their geodesic distances to every ground-truth landmark.
struct AutoMesh {
  std::vector<VertexId> features;  // most persistent first
  Eigen::MatrixXd to_landmarks;    // #features x #landmarks
  double area = 0;
};

absl::Status RunAutomatic(const Manifest& m, const std::string& shrec,
                          std::map<int, EvalMesh>& meshes,
                          const std::vector<std::pair<int, int>>& pairs, EvalBackend& backend,
                          const EvalOptions& options, ManifestResult* mr) {
  const int mm = options.auto_m > 0 ? options.auto_m : m.m();
  const int mt = options.auto_m_target > 0 ? options.auto_m_target
                 : m.task == ManifestTask::kBeam ? static_cast<int>(m.target_points.size())
                                                 : mm + 2;
  if (mt < mm) {
    return absl::InvalidArgumentError(absl::StrCat("--auto-m-target = ", mt,
                                                   " must be at least --auto-m = ", mm));
  }
  const int num_landmarks = static_cast<int>(meshes.begin()->second.landmarks.size());
  absl::StatusOr<std::vector<int>> flip = ReadSymmetryFlip(
      absl::StrCat(shrec, "/gt/", Shrec07CategoryNumber(m.ids.front()), ".sym.info"),
      num_landmarks);
  if (!flip.ok()) return flip.status();
  for (const std::string& scorer : options.scorers) {
    std::map<int, AutoMesh> auto_meshes;
    std::mutex mu;
    Progress features_progress(options, absl::StrCat(m.name, ": feature points"),
                               static_cast<int>(m.ids.size()));
    absl::Status st = ParallelFor(static_cast<int>(m.ids.size()), options.jobs, [&](int i) -> absl::Status {
      const EvalMesh& em = meshes.at(m.ids[i]);
      AutoMesh am;
      absl::StatusOr<std::vector<VertexId>> f = backend.FeaturePoints(em, mt);
      if (f.ok() && f->empty()) f = absl::FailedPreconditionError("no feature points found");
      absl::StatusOr<Eigen::MatrixXd> d =
          f.ok() ? backend.DistancesToLandmarks(scorer, em, *f) : f.status();
      absl::StatusOr<double> area = d.ok() ? backend.SurfaceArea(em) : d.status();
      if (!area.ok()) {
        return absl::Status(area.status().code(),
                            absl::StrCat("mesh ", em.id, ": ", area.status().message()));
      }
      am.features = *std::move(f);
      am.to_landmarks = *std::move(d);
      am.area = *area;
      features_progress.Step();
      std::lock_guard<std::mutex> lock(mu);
      auto_meshes[em.id] = std::move(am);
      return absl::OkStatus();
    });
    if (!st.ok()) return st;
    AutoManifestResult r;
    r.scorer = scorer;
    r.m = mm;
    r.m_target = mt;
    std::vector<MatchErrors> per_pair(pairs.size());
    const auto start = Clock::now();
    Progress progress(options, absl::StrCat(m.name, " auto ", scorer),
                      static_cast<int>(pairs.size()));
    st = ParallelFor(static_cast<int>(pairs.size()), options.jobs, [&](int i) -> absl::Status {
      const auto [ia, ib] = pairs[i];
      const AutoMesh& A = auto_meshes.at(ia);
      const AutoMesh& B = auto_meshes.at(ib);
      const int na = std::min<int>(mm, static_cast<int>(A.features.size()));
      const int nb = std::min<int>(mt, static_cast<int>(B.features.size()));
      if (na < 2 || nb < na) return absl::OkStatus();  // too few maxima on one of the meshes
      EvalBeamSettings beam = options.beam;
      if (beam.prune_from_level == 0) beam.prune_from_level = BeamOptions().prune_from_level;
      beam.prune_from_level = std::min(beam.prune_from_level, na);
      absl::StatusOr<std::optional<ScoredMap>> best = backend.BestBeamMap(
          scorer, meshes.at(ia), absl::MakeConstSpan(A.features).first(na), meshes.at(ib),
          absl::MakeConstSpan(B.features).first(nb), beam);
      if (!best.ok()) return PairError(m, ia, ib, best.status());
      if (!best->has_value()) return absl::OkStatus();
      const std::vector<int>& map = (*best)->map;
      Eigen::MatrixXd da(na, num_landmarks), db(na, num_landmarks);
      for (int k = 0; k < na; ++k) {
        da.row(k) = A.to_landmarks.row(k);
        db.row(k) = B.to_landmarks.row(map[k]);
      }
      per_pair[i] = BenchmarkErrors(da, db, B.area, *flip);
      progress.Step();
      return absl::OkStatus();
    });
    if (!st.ok()) return st;
    for (const MatchErrors& e : per_pair) {
      if (e.plain.empty()) continue;
      ++r.pairs;
      r.plain.insert(r.plain.end(), e.plain.begin(), e.plain.end());
      r.symmetric.insert(r.symmetric.end(), e.symmetric.begin(), e.symmetric.end());
    }
    r.seconds = SecondsSince(start);
    mr->automatic.push_back(std::move(r));
  }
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
  for (const ManifestResult& mr : results) {
    for (const auto& r : mr.permutation) {
      body += (body.empty() ? "" : ",") + PermutationJson(mr.manifest, r);
    }
    for (const auto& r : mr.beam) body += (body.empty() ? "" : ",") + BeamJson(mr.manifest, r);
    for (const auto& r : mr.automatic) {
      body += (body.empty() ? "" : ",") + AutoJson(mr.manifest, r);
    }
  }
  return absl::StrCat(j.str(), body, "]}");
}

std::string ManifestResultsTable(const std::vector<ManifestResult>& results,
                                 const std::string& settings, double seconds) {
  std::string out = absl::StrCat(settings, "\n\n");
  absl::StrAppendFormat(&out, "%-26s %-6s %6s %4s %10s %10s %12s %12s %16s %9s\n", "manifest",
                        "scorer", "pairs", "k", "first=1", "first<=2", "all k in k", "none in k",
                        "last: med/max", "time");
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
    for (const auto& r : mr.automatic) {
      const auto plain = FractionWithin(r.plain, kAutoErrorThresholds);
      const auto sym = FractionWithin(r.symmetric, kAutoErrorThresholds);
      absl::StrAppendFormat(
          &out,
          "%-26s %-6s %6d      auto %d->%d, error <= 0.05/0.10/0.25: %s/%s/%s, with flip "
          "%s/%s/%s %8.1fs\n",
          mr.manifest.name, absl::AsciiStrToUpper(r.scorer), r.pairs, r.m, r.m_target,
          Pct(plain[0]), Pct(plain[1]), Pct(plain[2]), Pct(sym[0]), Pct(sym[1]), Pct(sym[2]),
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
  absl::StrAppendFormat(&out, "\ntotal wall time %.1f s\n", seconds);
  return out;
}

}  // namespace fuzzygeo
