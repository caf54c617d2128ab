#include "core/match/sparse_features.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/features/feature_points.h"

namespace fuzzygeo {
namespace {

// Distance fields are solved in batches this large, with a stop check between batches (a batch
// of 8 heat solves on 25k vertices takes ~15 ms).
constexpr int kDistanceBatch = 8;

}  // namespace

std::string SparseFeatureOptions::CacheKey() const {
  return absl::StrCat("sf:t=", hks_time_factor, ":n=", max_candidates, ":sep=", min_separation,
                      ":hks=", descriptor.num_times, ",", descriptor.min_time_factor, ",",
                      descriptor.max_time_factor, ":vs=", verify_samples,
                      ":dq=", absl::StrJoin(distance_quantiles, ","));
}

size_t SparseFeatures::MemoryBytes() const {
  return sizeof(*this) + vertices.size() * (sizeof(VertexId) + 2 * sizeof(double)) +
         sizeof(double) * distance_quantiles.size() +
         sizeof(double) *
             (descriptors.size() + distances.fields.size() + distances.pairwise.size()) +
         sizeof(VertexId) * distances.points.size() +
         sizeof(double) * (samples.weights.size() + samples.profiles.size());
}

absl::StatusOr<SparseFeatures> ComputeSparseFeatures(const LaplaceBeltramiSpectrum& spectrum,
                                                     const DistanceSolver& solver,
                                                     const SparseFeatureOptions& options,
                                                     const StopCondition& stop) {
  if (options.max_candidates < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("max_candidates = ", options.max_candidates, " must be at least 1"));
  }
  for (size_t i = 0; i < options.distance_quantiles.size(); ++i) {
    const double q = options.distance_quantiles[i];
    if (!(q > 0 && q < 1) || (i > 0 && !(q > options.distance_quantiles[i - 1]))) {
      return absl::InvalidArgumentError(
          absl::StrCat("distance_quantiles[", i, "] = ", q, " must be in (0, 1) and ascending"));
    }
  }
  if (options.verify_samples < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("verify_samples = ", options.verify_samples, " must be >= 0"));
  }
  if (!(options.min_separation >= 0) || !std::isfinite(options.min_separation)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_separation = ", options.min_separation, " must be a finite number >= 0"));
  }
  if (!(options.hks_time_factor > 0) || !std::isfinite(options.hks_time_factor)) {
    return absl::InvalidArgumentError(absl::StrCat("hks_time_factor = ", options.hks_time_factor,
                                                   " must be a positive finite number"));
  }
  const MeshData& data = spectrum.mesh_data();
  if (solver.mesh_data().id != data.id) {
    return absl::InvalidArgumentError("the distance solver belongs to another mesh");
  }
  if (absl::Status s = stop.Check(); !s.ok()) return s;

  FeatureOptions fo;
  fo.count = options.max_candidates;
  fo.time_factor = options.hks_time_factor;
  fo.min_separation = options.min_separation;
  absl::StatusOr<FeaturePoints> f = DetectFeaturePoints(spectrum, fo, &solver);
  if (!f.ok()) return f.status();
  if (f->vertices.empty()) {
    return absl::FailedPreconditionError("the HKS field has no local maximum");
  }
  SparseFeatures out;
  out.vertices = f->vertices;
  out.hks = f->hks;
  out.num_maxima = f->num_maxima;
  out.hks_time = f->time;
  out.surface_area = spectrum.surface_area();
  // The range over the vertices that have a value of their own (those in a face).
  double lo = std::numeric_limits<double>::infinity(), hi = -lo;
  for (int v = 0; v < data.num_vertices(); ++v) {
    if (data.topology.offsets[v + 1] == data.topology.offsets[v]) continue;
    lo = std::min(lo, f->hks_field[v]);
    hi = std::max(hi, f->hks_field[v]);
  }
  const double range = hi > lo ? hi - lo : 1.0;
  for (double p : f->persistence) out.persistence.push_back(std::isinf(p) ? 1.0 : p / range);

  absl::StatusOr<Eigen::MatrixXd> descriptors =
      HksDescriptors(spectrum, out.vertices, options.descriptor);
  if (!descriptors.ok()) return descriptors.status();
  out.descriptors = *std::move(descriptors);

  if (absl::Status s = ValidatePointSet(data, out.vertices, "feature points"); !s.ok()) return s;
  const int n = out.size();
  PointSetDistances& d = out.distances;
  d.points = out.vertices;
  d.fields.resize(data.num_vertices(), n);
  for (int start = 0; start < n; start += kDistanceBatch) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    const int count = std::min(kDistanceBatch, n - start);
    absl::StatusOr<Eigen::MatrixXd> fields =
        solver.Distances(absl::MakeConstSpan(out.vertices).subspan(start, count));
    if (!fields.ok()) return fields.status();
    d.fields.middleCols(start, count) = *fields;
  }
  // Symmetrised as ComputePointSetDistances does (the heat method is symmetric only
  // approximately).
  d.pairwise.resize(n, n);
  for (int i = 0; i < n; ++i) {
    d.pairwise(i, i) = 0.0;
    for (int j = i + 1; j < n; ++j) {
      d.pairwise(i, j) = d.pairwise(j, i) =
          0.5 * (d.fields(out.vertices[j], i) + d.fields(out.vertices[i], j));
    }
  }
  out.distance_quantiles = DistanceQuantiles(
      d.fields, data.vertex_areas, options.distance_quantiles, 1.0 / std::sqrt(out.surface_area));
  if (options.verify_samples > 0) {
    if (absl::Status s = stop.Check(); !s.ok()) return s;
    out.samples = SampleFields(data, d.fields, options.verify_samples);
  }
  return out;
}

Eigen::MatrixXd DistanceQuantiles(const Eigen::MatrixXd& fields, const Eigen::VectorXd& areas,
                                  absl::Span<const double> levels, double scale) {
  const int n = static_cast<int>(fields.cols());
  Eigen::MatrixXd out(n, static_cast<int>(levels.size()));
  std::vector<std::pair<double, double>> values;  // (distance, area)
  for (int j = 0; j < n; ++j) {
    values.clear();
    double total = 0;
    for (int v = 0; v < fields.rows(); ++v) {
      if (areas[v] > 0 && std::isfinite(fields(v, j))) {
        values.push_back({fields(v, j), areas[v]});
        total += areas[v];
      }
    }
    std::sort(values.begin(), values.end());
    double cumulative = 0;
    size_t k = 0;
    for (size_t q = 0; q < levels.size(); ++q) {
      while (k + 1 < values.size() && cumulative + values[k].second < levels[q] * total) {
        cumulative += values[k].second;
        ++k;
      }
      out(j, static_cast<int>(q)) = values.empty() ? 0.0 : values[k].first * scale;
    }
  }
  return out;
}

PointSetDistances CandidateSubset(const SparseFeatures& features, int count) {
  PointSetDistances d;
  d.points.assign(features.distances.points.begin(), features.distances.points.begin() + count);
  d.fields = features.distances.fields.leftCols(count);
  d.pairwise = features.distances.pairwise.topLeftCorner(count, count);
  return d;
}

}  // namespace fuzzygeo
