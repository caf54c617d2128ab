#include "client/eval.h"

#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <mutex>
#include <thread>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/str_split.h"
#include "client/client.h"
#include "client/json_writer.h"
#include "core/eval/benchmark_error.h"
#include "core/eval/figure5.h"
#include "core/eval/landmarks.h"
#include "core/eval/manifest.h"
#include "core/eval/svg_histogram.h"
#include "core/util/file_util.h"

namespace fuzzygeo::client {

namespace {

using Clock = std::chrono::steady_clock;

int Fail(const absl::Status& s) {
  std::fprintf(stderr, "fuzzygeo eval: %s: %s\n", absl::StatusCodeToString(s.code()).c_str(),
               std::string(s.message()).c_str());
  return s.code() == absl::StatusCode::kInvalidArgument ? 2 : 1;
}

std::string DefaultDataRoot() {
  const char* env = std::getenv("FUZZYGEO_DATA");
  return (env != nullptr && *env != '\0') ? env : "../shared/data";
}

// A mesh of the manifest, uploaded, with its point sets as vertex ids.
struct EvalMesh {
  std::string id;
  std::vector<VertexId> landmarks;     // every ground-truth landmark (all rows)
  std::vector<int32_t> points;         // manifest points
  std::vector<int32_t> target_points;  // beam manifests
};

// Progress on stderr, only when it is a terminal.
class Progress {
 public:
  Progress(std::string label, int total)
      : label_(std::move(label)), total_(total), tty_(::isatty(STDERR_FILENO)) {}
  void Step() {
    const int done = ++done_;
    if (!tty_) return;
    std::lock_guard<std::mutex> lock(mu_);
    std::fprintf(stderr, "\r%s: %d/%d pairs%s", label_.c_str(), done, total_,
                 done == total_ ? "\n" : "");
    std::fflush(stderr);
  }

 private:
  std::string label_;
  int total_;
  bool tty_;
  std::atomic<int> done_{0};
  std::mutex mu_;
};

// Runs fn(i) for i in [0, n) on `jobs` threads; returns the first error.
absl::Status ParallelFor(int n, int jobs, const std::function<absl::Status(int)>& fn) {
  std::atomic<int> next{0};
  std::mutex mu;
  absl::Status first = absl::OkStatus();
  std::vector<std::thread> threads;
  for (int t = 0; t < std::max(1, std::min(jobs, n)); ++t) {
    threads.emplace_back([&] {
      for (int i = next++; i < n; i = next++) {
        absl::Status s = fn(i);
        if (!s.ok()) {
          std::lock_guard<std::mutex> lock(mu);
          if (first.ok()) first = s;
          next = n;  // stop handing out work
        }
      }
    });
  }
  for (auto& t : threads) t.join();
  return first;
}

struct PermutationResult {
  std::string scorer;
  std::vector<PairStatistics> pairs;
  Figure5Summary summary;
  double seconds = 0;
};

struct BeamPair {
  int a = 0, b = 0;
  bool best_is_correct = false;
  int points_correct = 0;  // best leaf vs the closest correct map
  std::vector<int32_t> best_map;
  double best_score = 0;
};

struct BeamResult {
  std::string scorer;
  std::vector<BeamPair> pairs;
  double fraction_correct = 0;
  double mean_points_correct = 0;
  double seconds = 0;
};

struct AutoResult {
  std::string scorer;
  int m = 0, m_target = 0;
  int pairs = 0;
  std::vector<double> plain, symmetric;  // every match's error, in units of sqrt(area of B)
  double seconds = 0;
};

struct ManifestResult {
  Manifest manifest;
  std::vector<PermutationResult> permutation;
  std::vector<BeamResult> beam;
  std::vector<AutoResult> automatic;
};

const std::vector<double> kErrorThresholds = {0.05, 0.10, 0.25};

std::string AutoJson(const Manifest& m, const AutoResult& r);

// A mesh's feature points and their geodesic distances to every ground-truth landmark.
struct AutoMesh {
  std::vector<int32_t> features;  // most persistent first
  Eigen::MatrixXd to_landmarks;   // #features x #landmarks
  double area = 0;
};

absl::StatusOr<AutoMesh> PrepareAutoMesh(FuzzyGeoClient& client, const std::string& id,
                                         const std::vector<VertexId>& landmarks, int count,
                                         const v1::DistanceOptions& distance) {
  AutoMesh am;
  v1::DetectFeaturesRequest fr;
  fr.set_mesh_id(id);
  fr.set_count(count);
  absl::StatusOr<v1::DetectFeaturesResponse> f = client.DetectFeatures(fr);
  if (!f.ok()) return f.status();
  am.features.assign(f->vertices().begin(), f->vertices().end());
  if (am.features.empty()) return absl::FailedPreconditionError("no feature points found");
  v1::GetDistanceFieldsRequest dr;
  dr.set_mesh_id(id);
  dr.mutable_sources()->Add(am.features.begin(), am.features.end());
  *dr.mutable_distance() = distance;
  absl::StatusOr<std::vector<v1::DistanceField>> fields = client.GetDistanceFields(dr);
  if (!fields.ok()) return fields.status();
  am.to_landmarks.resize(static_cast<int>(fields->size()), static_cast<int>(landmarks.size()));
  for (size_t i = 0; i < fields->size(); ++i) {
    for (size_t k = 0; k < landmarks.size(); ++k) {
      am.to_landmarks(i, k) = (*fields)[i].values(landmarks[k]);
    }
  }
  absl::StatusOr<v1::GetMeshResponse> info = client.GetMesh(id, false);
  if (!info.ok()) return info.status();
  am.area = info->mesh().stats().surface_area();
  return am;
}

// SHREC'07 ids run in blocks of 20 per category: ids 20(k-1)+1 .. 20k are category k.
bool IsSpectral(const std::string& method) {
  return method == "diffusion" || method == "biharmonic";
}

int CategoryNumber(int mesh_id) { return (mesh_id - 1) / 20 + 1; }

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

std::string PermutationJson(const Manifest& m, const PermutationResult& r) {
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

std::string BeamJson(const Manifest& m, const BeamResult& r) {
  JsonWriter j;
  j.BeginObject().Key("name").String(m.name).Key("scorer").String(r.scorer);
  j.Key("seconds").Double(r.seconds).Key("pairs").BeginArray();
  for (const BeamPair& p : r.pairs) {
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

absl::Status WriteReport(const std::string& dir, const std::vector<ManifestResult>& results,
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
    for (const PermutationResult& r : mr.permutation) {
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
    for (const BeamResult& r : mr.beam) {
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
    for (const AutoResult& r : mr.automatic) {
      const auto plain = FractionWithin(r.plain, kErrorThresholds);
      const auto sym = FractionWithin(r.symmetric, kErrorThresholds);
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

absl::Status RunAutomatic(FuzzyGeoClient& client, const EvalArgs& a, const std::string& shrec,
                          const Manifest& m, std::map<int, EvalMesh>& meshes,
                          const std::vector<std::pair<int, int>>& pairs,
                          const std::vector<std::string>& scorers, ManifestResult* mr) {
  const int mm = a.auto_m > 0 ? a.auto_m : m.m();
  const int mt = a.auto_m_target > 0 ? a.auto_m_target
                 : m.task == ManifestTask::kBeam ? static_cast<int>(m.target_points.size())
                                                 : mm + 2;
  if (mt < mm) {
    return absl::InvalidArgumentError(absl::StrCat("--auto-m-target = ", mt,
                                                   " must be at least --auto-m = ", mm));
  }
  const int num_landmarks = static_cast<int>(meshes.begin()->second.landmarks.size());
  absl::StatusOr<std::vector<int>> flip = ReadSymmetryFlip(
      absl::StrCat(shrec, "/gt/", CategoryNumber(m.ids.front()), ".sym.info"), num_landmarks);
  if (!flip.ok()) return flip.status();
  absl::StatusOr<v1::ScoringOptions> base = ScoringToProto(a.scoring);
  if (!base.ok()) return base.status();
  std::map<int, AutoMesh> auto_meshes;
  std::mutex mu;
  Progress features_progress(absl::StrCat(m.name, ": feature points"),
                             static_cast<int>(m.ids.size()));
  absl::Status st = ParallelFor(static_cast<int>(m.ids.size()), a.jobs, [&](int i) -> absl::Status {
    const int id = m.ids[i];
    absl::StatusOr<AutoMesh> am = PrepareAutoMesh(client, meshes[id].id, meshes[id].landmarks,
                                                  mt, base->distance());
    if (!am.ok()) {
      return absl::Status(am.status().code(),
                          absl::StrCat("mesh ", id, ": ", am.status().message()));
    }
    features_progress.Step();
    std::lock_guard<std::mutex> lock(mu);
    auto_meshes[id] = *std::move(am);
    return absl::OkStatus();
  });
  if (!st.ok()) return st;
  for (const std::string& scorer : scorers) {
    ScoringArgs sa = a.scoring;
    sa.scorer = scorer;
    if (scorer == "gdd") sa.hks_weight = 0;  // the HKS term is for ICD only
    absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(sa);
    if (!scoring.ok()) return scoring.status();
    AutoResult r;
    r.scorer = scorer;
    r.m = mm;
    r.m_target = mt;
    std::vector<MatchErrors> per_pair(pairs.size());
    const auto start = Clock::now();
    Progress progress(absl::StrCat(m.name, " auto ", scorer), static_cast<int>(pairs.size()));
    st = ParallelFor(static_cast<int>(pairs.size()), a.jobs, [&](int i) -> absl::Status {
      const auto [ia, ib] = pairs[i];
      const AutoMesh& A = auto_meshes[ia];
      const AutoMesh& B = auto_meshes[ib];
      const int na = std::min<int>(mm, static_cast<int>(A.features.size()));
      const int nb = std::min<int>(mt, static_cast<int>(B.features.size()));
      if (na < 2 || nb < na) return absl::OkStatus();  // too few maxima on one of the meshes
      v1::BeamSearchRequest request;
      request.mutable_source()->set_mesh_id(meshes[ia].id);
      request.mutable_source()->mutable_points()->Add(A.features.begin(), A.features.begin() + na);
      request.mutable_target()->set_mesh_id(meshes[ib].id);
      request.mutable_target()->mutable_points()->Add(B.features.begin(), B.features.begin() + nb);
      *request.mutable_scoring() = *scoring;
      request.set_top_k(1);
      request.set_prune_from_level(std::min(a.prune_from > 0 ? a.prune_from : 5, na));
      request.set_beam_width(a.beam_width);
      absl::StatusOr<v1::BeamSearchResponse> resp = client.BeamSearch(request);
      if (!resp.ok()) {
        return absl::Status(resp.status().code(), absl::StrCat(m.name, " pair ", ia, "-", ib,
                                                               ": ", resp.status().message()));
      }
      if (resp->results_size() == 0) return absl::OkStatus();
      const auto& map = resp->results(0).map();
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
    r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    mr->automatic.push_back(std::move(r));
  }
  return absl::OkStatus();
}

std::string AutoJson(const Manifest& m, const AutoResult& r) {
  JsonWriter j;
  j.BeginObject().Key("name").String(m.name).Key("mode").String("automatic");
  j.Key("scorer").String(r.scorer).Key("m").Int(r.m).Key("m_target").Int(r.m_target);
  j.Key("pairs").Int(r.pairs).Key("matches").Int(static_cast<int64_t>(r.plain.size()));
  j.Key("thresholds").DoubleArray(kErrorThresholds);
  j.Key("within_plain").DoubleArray(FractionWithin(r.plain, kErrorThresholds));
  j.Key("within_symmetric").DoubleArray(FractionWithin(r.symmetric, kErrorThresholds));
  j.Key("seconds").Double(r.seconds);
  return j.EndObject().str();
}

}  // namespace

int Eval(const GlobalArgs& g, const EvalArgs& a) {
  const std::string data = a.data.empty() ? DefaultDataRoot() : a.data;
  const std::string shrec = data + "/shrec07";
  std::vector<std::string> scorers = absl::StrSplit(a.scorers, ',', absl::SkipEmpty());
  for (const std::string& s : scorers) {
    if (s != "icd" && s != "gdd") {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("--scorer: '", s, "' is not a scorer (icd, gdd)")));
    }
  }
  if (!a.report_dir.empty()) {
    if (::access(a.report_dir.c_str(), F_OK) != 0 && ::mkdir(a.report_dir.c_str(), 0755) != 0) {
      return Fail(absl::InvalidArgumentError(
          absl::StrCat("--report: cannot create folder '", a.report_dir, "'")));
    }
  }
  FuzzyGeoClient client(g.server, [&] {
    ClientOptions o;
    o.timeout = std::chrono::milliseconds(static_cast<int64_t>(g.timeout_seconds * 1000));
    return o;
  }());
  const auto start_all = Clock::now();
  std::vector<ManifestResult> results;
  for (const std::string& spec : a.manifests) {
    const std::string path = (spec.find('/') != std::string::npos || absl::EndsWith(spec, ".json"))
                                 ? spec
                                 : absl::StrCat(shrec, "/manifests/", spec, ".json");
    absl::StatusOr<Manifest> manifest = LoadManifest(path);
    if (!manifest.ok()) return Fail(manifest.status());
    ManifestResult mr;
    mr.manifest = *manifest;
    const Manifest& m = mr.manifest;

    // Upload every mesh (by hash: nothing is sent twice) and read its landmarks.
    std::map<int, EvalMesh> meshes;
    std::mutex meshes_mu;
    Progress upload_progress(absl::StrCat(m.name, ": meshes"), static_cast<int>(m.ids.size()));
    absl::Status st = ParallelFor(static_cast<int>(m.ids.size()), a.jobs, [&](int i) -> absl::Status {
      const int id = m.ids[i];
      absl::StatusOr<std::vector<VertexId>> landmarks =
          ReadLandmarkVertexIds(m.LandmarksPath(shrec, id));
      if (!landmarks.ok()) return landmarks.status();
      EvalMesh em;
      em.landmarks = *landmarks;
      absl::StatusOr<std::vector<VertexId>> pts = SelectLandmarks(*landmarks, m.points);
      if (!pts.ok()) return pts.status();
      em.points.assign(pts->begin(), pts->end());
      if (m.task == ManifestTask::kBeam) {
        absl::StatusOr<std::vector<VertexId>> tp = SelectLandmarks(*landmarks, m.target_points);
        if (!tp.ok()) return tp.status();
        em.target_points.assign(tp->begin(), tp->end());
      }
      absl::StatusOr<std::string> mid = client.ResolveMesh(m.MeshPath(shrec, id));
      if (!mid.ok()) return mid.status();
      em.id = *mid;
      upload_progress.Step();
      std::lock_guard<std::mutex> lock(meshes_mu);
      meshes[id] = std::move(em);
      return absl::OkStatus();
    });
    if (!st.ok()) return Fail(st);

    std::vector<std::pair<int, int>> pairs = m.Pairs();
    if (a.max_pairs > 0 && static_cast<int>(pairs.size()) > a.max_pairs) pairs.resize(a.max_pairs);
    if (a.automatic) {
      st = RunAutomatic(client, a, shrec, m, meshes, pairs, scorers, &mr);
      if (!st.ok()) return Fail(st);
      results.push_back(std::move(mr));
      continue;
    }
    for (const std::string& scorer : scorers) {
      ScoringArgs sa = a.scoring;
      sa.scorer = scorer;
      if (scorer == "gdd") sa.hks_weight = 0;  // the HKS term is for ICD only
      absl::StatusOr<v1::ScoringOptions> scoring = ScoringToProto(sa);
      if (!scoring.ok()) return Fail(scoring.status());
      const auto start = Clock::now();
      Progress progress(absl::StrCat(m.name, " ", scorer), static_cast<int>(pairs.size()));
      if (m.task == ManifestTask::kPermutation) {
        PermutationResult r;
        r.scorer = scorer;
        r.pairs.resize(pairs.size());
        st = ParallelFor(static_cast<int>(pairs.size()), a.jobs, [&](int i) -> absl::Status {
          const auto [ia, ib] = pairs[i];
          v1::RankPermutationsRequest request;
          request.mutable_source()->set_mesh_id(meshes[ia].id);
          request.mutable_source()->mutable_points()->Add(meshes[ia].points.begin(),
                                                          meshes[ia].points.end());
          request.mutable_target()->set_mesh_id(meshes[ib].id);
          request.mutable_target()->mutable_points()->Add(meshes[ib].points.begin(),
                                                          meshes[ib].points.end());
          *request.mutable_scoring() = *scoring;
          request.set_top_k(static_cast<int>(m.correct.size()));
          request.set_search(v1::SEARCH_METHOD_EXACT);
          for (const auto& c : m.correct) request.add_rank_of()->mutable_map()->Add(c.begin(), c.end());
          absl::StatusOr<v1::RankPermutationsResponse> resp = client.RankPermutations(request);
          if (!resp.ok()) {
            return absl::Status(resp.status().code(),
                                absl::StrCat(m.name, " pair ", ia, "-", ib, ": ",
                                             resp.status().message()));
          }
          std::vector<CorrectMapRank> ranks;
          for (const auto& pr : resp->ranks()) ranks.push_back({pr.score(), pr.better(), pr.tied()});
          r.pairs[i] = Figure5Statistics(ranks);
          r.pairs[i].a = ia;
          r.pairs[i].b = ib;
          progress.Step();
          return absl::OkStatus();
        });
        if (!st.ok()) return Fail(st);
        r.summary = Summarize(r.pairs, static_cast<int>(m.correct.size()));
        r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
        mr.permutation.push_back(std::move(r));
      } else {
        BeamResult r;
        r.scorer = scorer;
        r.pairs.resize(pairs.size());
        st = ParallelFor(static_cast<int>(pairs.size()), a.jobs, [&](int i) -> absl::Status {
          const auto [ia, ib] = pairs[i];
          v1::BeamSearchRequest request;
          request.mutable_source()->set_mesh_id(meshes[ia].id);
          request.mutable_source()->mutable_points()->Add(meshes[ia].points.begin(),
                                                          meshes[ia].points.end());
          request.mutable_target()->set_mesh_id(meshes[ib].id);
          request.mutable_target()->mutable_points()->Add(meshes[ib].target_points.begin(),
                                                          meshes[ib].target_points.end());
          *request.mutable_scoring() = *scoring;
          request.set_top_k(1);
          request.set_prune_from_level(a.prune_from);
          request.set_beam_width(a.beam_width);
          absl::StatusOr<v1::BeamSearchResponse> resp = client.BeamSearch(request);
          if (!resp.ok()) {
            return absl::Status(resp.status().code(),
                                absl::StrCat(m.name, " pair ", ia, "-", ib, ": ",
                                             resp.status().message()));
          }
          BeamPair bp;
          bp.a = ia;
          bp.b = ib;
          if (resp->results_size() > 0) {
            bp.best_map.assign(resp->results(0).map().begin(), resp->results(0).map().end());
            bp.best_score = resp->results(0).score();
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
        if (!st.ok()) return Fail(st);
        for (const BeamPair& p : r.pairs) {
          r.fraction_correct += p.best_is_correct;
          r.mean_points_correct += p.points_correct;
        }
        r.fraction_correct /= std::max<size_t>(1, r.pairs.size());
        r.mean_points_correct /= std::max<size_t>(1, r.pairs.size());
        r.seconds = std::chrono::duration<double>(Clock::now() - start).count();
        mr.beam.push_back(std::move(r));
      }
    }
    results.push_back(std::move(mr));
  }
  const double total = std::chrono::duration<double>(Clock::now() - start_all).count();

  const std::string settings = absl::StrCat(
      "distance ", a.scoring.distance.method, ", sigma ",
      a.scoring.sigma.sigma != 0 ? absl::StrCat(a.scoring.sigma.sigma, " absolute")
                                 : absl::StrCat(a.scoring.sigma.sigma_fraction != 0
                                                    ? a.scoring.sigma.sigma_fraction
                                                    : 0.1,
                                                " of the point-set diameter"),
      IsSpectral(a.scoring.distance.method)
          ? absl::StrCat(" (", a.scoring.distance.spectral_eigenpairs == 0
                                   ? 100
                                   : a.scoring.distance.spectral_eigenpairs,
                         " eigenpairs",
                         a.scoring.distance.method == "diffusion"
                             ? absl::StrCat(", t = ",
                                            a.scoring.distance.diffusion_time_factor == 0
                                                ? 1.0
                                                : a.scoring.distance.diffusion_time_factor,
                                            " / lambda_2")
                             : "",
                         ")")
          : "",
      a.scoring.hks_weight > 0 ? absl::StrCat(", ICD + ", a.scoring.hks_weight, " * HKS") : "",
      ", IC p = ", a.scoring.p, ", weighting ", a.scoring.weighting, ", normalization ",
      a.scoring.normalize, ", GDD ",
      a.scoring.gdd_normalize ? "normalised by each mesh's point-set diameter" : "raw");
  if (!a.report_dir.empty()) {
    if (absl::Status s = WriteReport(a.report_dir, results, total, settings); !s.ok()) return Fail(s);
  }
  if (g.json) {
    JsonWriter j;
    j.BeginObject().Key("settings").String(settings).Key("seconds").Double(total);
    j.Key("manifests").BeginArray();
    std::string body;
    for (const ManifestResult& mr : results) {
      for (const auto& r : mr.permutation) body += (body.empty() ? "" : ",") + PermutationJson(mr.manifest, r);
      for (const auto& r : mr.beam) body += (body.empty() ? "" : ",") + BeamJson(mr.manifest, r);
      for (const auto& r : mr.automatic) body += (body.empty() ? "" : ",") + AutoJson(mr.manifest, r);
    }
    std::string out = j.str();
    std::printf("%s%s]}\n", out.c_str(), body.c_str());
    return 0;
  }
  std::printf("%s\n\n", settings.c_str());
  std::printf("%-26s %-6s %6s %4s %10s %10s %12s %12s %16s %9s\n", "manifest", "scorer", "pairs",
              "k", "first=1", "first<=2", "all k in k", "none in k", "last: med/max", "time");
  for (const ManifestResult& mr : results) {
    for (const auto& r : mr.permutation) {
      const Figure5Summary& s = r.summary;
      std::printf("%-26s %-6s %6d %4d %10s %10s %12s %12s %16s %8.1fs\n", mr.manifest.name.c_str(),
                  absl::AsciiStrToUpper(r.scorer).c_str(), s.pairs, s.k,
                  Pct(s.first_correct_is_1).c_str(), Pct(s.first_correct_within_2).c_str(),
                  Pct(s.all_k_in_first_k).c_str(), Pct(s.none_in_first_k).c_str(),
                  absl::StrCat(s.median_all_correct, " / ", s.max_all_correct).c_str(), r.seconds);
    }
    for (const auto& r : mr.automatic) {
      const auto plain = FractionWithin(r.plain, kErrorThresholds);
      const auto sym = FractionWithin(r.symmetric, kErrorThresholds);
      std::printf("%-26s %-6s %6d      auto %d->%d, error <= 0.05/0.10/0.25: %s/%s/%s, with flip "
                  "%s/%s/%s %8.1fs\n",
                  mr.manifest.name.c_str(), absl::AsciiStrToUpper(r.scorer).c_str(), r.pairs,
                  r.m, r.m_target, Pct(plain[0]).c_str(), Pct(plain[1]).c_str(),
                  Pct(plain[2]).c_str(), Pct(sym[0]).c_str(), Pct(sym[1]).c_str(),
                  Pct(sym[2]).c_str(), r.seconds);
    }
    for (const auto& r : mr.beam) {
      std::printf("%-26s %-6s %6zu      best leaf correct %s, points correct %.2f of %d %8.1fs\n",
                  mr.manifest.name.c_str(), absl::AsciiStrToUpper(r.scorer).c_str(),
                  r.pairs.size(), Pct(r.fraction_correct).c_str(), r.mean_points_correct,
                  mr.manifest.m(), r.seconds);
    }
  }
  std::printf("\ntotal wall time %.1f s\n", total);
  if (!a.report_dir.empty()) std::printf("report written to %s/summary.md\n", a.report_dir.c_str());
  return 0;
}

}  // namespace fuzzygeo::client
