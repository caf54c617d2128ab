#include "core/eval/dense_benchmark.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "core/eval/benchmark_error.h"
#include "core/eval/svg_line_chart.h"

namespace fuzzygeo {

double MeanError(const std::vector<double>& errors) {
  return errors.empty() ? 0.0
                        : std::accumulate(errors.begin(), errors.end(), 0.0) / errors.size();
}

namespace {

// Rows of B's landmarks that position i of a correct map c refers to.
const std::vector<int>& TargetRows(const Manifest& m) {
  return m.task == ManifestTask::kBeam ? m.target_points : m.points;
}

absl::Status CheckMesh(const BenchmarkMesh& mesh, const char* name) {
  if (mesh.landmark_distances.cols() != static_cast<int>(mesh.landmarks.size())) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": ", mesh.landmarks.size(),
                                                   " landmarks but ",
                                                   mesh.landmark_distances.cols(),
                                                   " distance columns"));
  }
  for (VertexId v : mesh.landmarks) {
    if (v < 0 || v >= mesh.landmark_distances.rows()) {
      return absl::InvalidArgumentError(absl::StrCat(name, ": landmark vertex ", v,
                                                     " is not a vertex (#V = ",
                                                     mesh.landmark_distances.rows(), ")"));
    }
  }
  if (!(mesh.surface_area > 0)) {
    return absl::InvalidArgumentError(absl::StrCat(name, ": surface area ", mesh.surface_area,
                                                   " is not positive"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<PairScore> ScorePair(const Manifest& manifest, absl::Span<const int> flip,
                                    const BenchmarkMesh& a, const BenchmarkMesh& b,
                                    const PairCorrespondence& corr) {
  if (absl::Status s = CheckMesh(a, "A"); !s.ok()) return s;
  if (absl::Status s = CheckMesh(b, "B"); !s.ok()) return s;
  const int num_landmarks = static_cast<int>(a.landmarks.size());
  if (static_cast<int>(b.landmarks.size()) != num_landmarks) {
    return absl::InvalidArgumentError(absl::StrCat("A has ", num_landmarks, " landmarks, B ",
                                                   b.landmarks.size()));
  }
  if (static_cast<int>(flip.size()) != num_landmarks) {
    return absl::InvalidArgumentError(absl::StrCat("the flip has ", flip.size(),
                                                   " entries for ", num_landmarks, " landmarks"));
  }
  const int na = static_cast<int>(a.landmark_distances.rows());
  const int nb = static_cast<int>(b.landmark_distances.rows());
  if (static_cast<int>(corr.dense.size()) != na) {
    return absl::InvalidArgumentError(absl::StrCat("the dense map has ", corr.dense.size(),
                                                   " entries for ", na, " vertices of A"));
  }
  for (size_t x = 0; x < corr.dense.size(); ++x) {
    if (corr.dense[x] < 0 || corr.dense[x] >= nb) {
      return absl::InvalidArgumentError(absl::StrCat("dense[", x, "] = ", corr.dense[x],
                                                     " is not a vertex of B (#V = ", nb, ")"));
    }
  }
  if (corr.sparse_source.size() != corr.sparse_target.size()) {
    return absl::InvalidArgumentError("sparse_source and sparse_target differ in length");
  }
  for (size_t i = 0; i < corr.sparse_source.size(); ++i) {
    if (corr.sparse_source[i] < 0 || corr.sparse_source[i] >= na || corr.sparse_target[i] < 0 ||
        corr.sparse_target[i] >= nb) {
      return absl::InvalidArgumentError(absl::StrCat("sparse match ", i, " (",
                                                     corr.sparse_source[i], " -> ",
                                                     corr.sparse_target[i], ") is out of range"));
    }
  }
  for (int r : manifest.points) {
    if (r >= num_landmarks) {
      return absl::InvalidArgumentError(absl::StrCat("manifest point row ", r, " >= ",
                                                     num_landmarks, " landmarks"));
    }
  }
  const std::vector<int>& rows_b = TargetRows(manifest);
  const double scale = 1.0 / std::sqrt(b.surface_area);
  PairScore out;

  // Chooses the group element with the smallest mean; errors(c) gives the errors under map c.
  auto best_of_group = [&](auto errors, std::vector<double>* plain, std::vector<double>* sym,
                           int* element) {
    *plain = errors(manifest.correct.front());
    for (size_t g = 0; g < manifest.correct.size(); ++g) {
      std::vector<double> e = errors(manifest.correct[g]);
      if (g == 0 || MeanError(e) < MeanError(*sym)) {
        *sym = std::move(e);
        *element = static_cast<int>(g);
      }
    }
  };
  // The identity must be the plain map; manifests list it, but not necessarily first.
  const std::vector<int>* identity = nullptr;
  for (const auto& c : manifest.correct) {
    bool id = true;
    for (size_t i = 0; i < c.size(); ++i) id &= rows_b[c[i]] == manifest.points[i];
    if (id) identity = &c;
  }
  if (identity == nullptr) return absl::InvalidArgumentError("the manifest lists no identity map");

  // dense: manifest points.
  auto dense_errors = [&](const std::vector<int>& c) {
    std::vector<double> e;
    for (int i = 0; i < manifest.m(); ++i) {
      const VertexId image = corr.dense[a.landmarks[manifest.points[i]]];
      e.push_back(b.landmark_distances(image, rows_b[c[i]]) * scale);
    }
    return e;
  };
  best_of_group(dense_errors, &out.dense_plain, &out.dense_symmetric, &out.dense_group_element);
  out.dense_plain = dense_errors(*identity);

  // dense_landmarks: every landmark, identity or flip.
  std::vector<double> flipped;
  for (int r = 0; r < num_landmarks; ++r) {
    const VertexId image = corr.dense[a.landmarks[r]];
    out.landmarks_plain.push_back(b.landmark_distances(image, r) * scale);
    flipped.push_back(b.landmark_distances(image, flip[r]) * scale);
  }
  out.landmarks_flipped = MeanError(flipped) < MeanError(out.landmarks_plain);
  out.landmarks_symmetric = out.landmarks_flipped ? flipped : out.landmarks_plain;

  // sparse: each match through its nearest manifest point on A.
  std::vector<int> nearest;
  const double scale_a = 1.0 / std::sqrt(a.surface_area);
  for (VertexId s : corr.sparse_source) {
    int best = 0;
    for (int i = 1; i < manifest.m(); ++i) {
      if (a.landmark_distances(s, manifest.points[i]) <
          a.landmark_distances(s, manifest.points[best])) {
        best = i;
      }
    }
    nearest.push_back(best);
    out.sparse_source_offset.push_back(a.landmark_distances(s, manifest.points[best]) * scale_a);
  }
  out.sparse_confidence = corr.sparse_confidence;
  auto sparse_errors = [&](const std::vector<int>& c) {
    std::vector<double> e;
    for (size_t j = 0; j < nearest.size(); ++j) {
      e.push_back(b.landmark_distances(corr.sparse_target[j], rows_b[c[nearest[j]]]) * scale);
    }
    return e;
  };
  if (!nearest.empty()) {
    best_of_group(sparse_errors, &out.sparse_plain, &out.sparse_symmetric,
                  &out.sparse_group_element);
    out.sparse_plain = sparse_errors(*identity);
  }
  return out;
}

PairScore FailedPairScore(const Manifest& manifest, int num_landmarks) {
  PairScore s;
  s.dense_plain = s.dense_symmetric = std::vector<double>(manifest.m(), 1.0);
  s.landmarks_plain = s.landmarks_symmetric = std::vector<double>(num_landmarks, 1.0);
  s.sparse_plain = s.sparse_symmetric = std::vector<double>(manifest.m(), 1.0);
  return s;
}

void FigureSummary::Add(const std::vector<double>& p, const std::vector<double>& s) {
  plain.insert(plain.end(), p.begin(), p.end());
  symmetric.insert(symmetric.end(), s.begin(), s.end());
}

void ConfidenceCalibration::Add(const PairScore& score) {
  const size_t bins = kConfidenceBins.size() - 1;
  if (matches.empty()) {
    matches.assign(bins, 0);
    within.assign(bins, 0);
  }
  if (score.sparse_confidence.size() != score.sparse_symmetric.size() ||
      score.sparse_source_offset.size() != score.sparse_symmetric.size()) {
    return;  // a failed pair, or no confidences
  }
  for (size_t j = 0; j < score.sparse_symmetric.size(); ++j) {
    if (!(score.sparse_source_offset[j] <= 0.05)) {
      ++left_out;
      continue;
    }
    const double c = score.sparse_confidence[j];
    size_t bin = 0;
    while (bin + 1 < bins && c >= kConfidenceBins[bin + 1]) ++bin;
    ++matches[bin];
    within[bin] += score.sparse_symmetric[j] <= 0.10;
  }
}

int ConfidenceCalibration::Counted() const {
  int n = left_out;
  for (int m : matches) n += m;
  return n;
}

double ConfidenceCalibration::Fraction(int bin) const {
  return matches[bin] > 0 ? static_cast<double>(within[bin]) / matches[bin] : 0.0;
}

void DenseManifestSummary::Add(const PairScore& score) {
  ++pairs;
  dense.Add(score.dense_plain, score.dense_symmetric);
  dense_landmarks.Add(score.landmarks_plain, score.landmarks_symmetric);
  sparse.Add(score.sparse_plain, score.sparse_symmetric);
  confidence.Add(score);
}

std::string DenseManifestJson(const DenseManifestSummary& s,
                              const std::vector<double>& thresholds) {
  nlohmann::ordered_json j;
  j["name"] = s.name;
  j["mode"] = s.mode;
  j["pairs"] = s.pairs;
  j["failed_pairs"] = s.failed_pairs;
  j["thresholds"] = thresholds;
  auto figure = [&](const FigureSummary& f) {
    nlohmann::ordered_json o;
    o["within_plain"] = FractionWithin(f.plain, thresholds);
    o["within_symmetric"] = FractionWithin(f.symmetric, thresholds);
    return o;
  };
  j["dense"] = figure(s.dense);
  j["dense_landmarks"] = figure(s.dense_landmarks);
  j["sparse"] = figure(s.sparse);
  j["seconds_per_pair"] = s.seconds_per_pair;
  return j.dump();
}

std::string DenseErrorCurvesSvg(const std::vector<DenseManifestSummary>& summaries,
                                const std::string& title) {
  static const char* kColors[] = {"#1f77b4", "#d62728", "#2ca02c", "#ff7f0e",
                                  "#9467bd", "#8c564b", "#e377c2", "#17becf"};
  std::vector<double> t;
  for (int i = 0; i <= 50; ++i) t.push_back(0.25 * i / 50);
  std::vector<LineChart> charts(3);
  const char* names[] = {"dense: manifest points (group)", "dense: all landmarks (flip)",
                         "sparse matches (group)"};
  for (int f = 0; f < 3; ++f) {
    charts[f].title = names[f];
    charts[f].x_label = "geodesic error / sqrt(area)";
    charts[f].y_label = "fraction within";
    charts[f].y_min = 0;
    charts[f].y_max = 1;
    for (size_t i = 0; i < summaries.size(); ++i) {
      const DenseManifestSummary& s = summaries[i];
      const FigureSummary& fig = f == 0 ? s.dense : f == 1 ? s.dense_landmarks : s.sparse;
      if (fig.plain.empty()) continue;
      const std::string color = kColors[i % 8];
      charts[f].series.push_back({s.name, color, t, FractionWithin(fig.symmetric, t), false});
      charts[f].series.push_back({"", color, t, FractionWithin(fig.plain, t), true});
    }
  }
  return RenderLineChartsSvg(title + " (solid: with symmetry; dashed: plain)", charts);
}

}  // namespace fuzzygeo
