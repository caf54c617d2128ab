#include "core/features/feature_points.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/features/persistence.h"
#include "core/io/field_io.h"

namespace fuzzygeo {

std::string FeatureOptions::CacheKey() const {
  return absl::StrFormat("m=%d:t=%.17g:tf=%.17g:sep=%.17g:%s", count, time, time_factor,
                         min_separation, distance.CacheKey());
}

absl::StatusOr<FeaturePoints> DetectFeaturePoints(const LaplaceBeltramiSpectrum& spectrum,
                                                  const FeatureOptions& options,
                                                  const DistanceSolver* distances,
                                                  const StopCondition& stop) {
  auto stopped = [&](const char* after) -> absl::Status {
    absl::Status s = stop.Check();
    return s.ok() ? s : StoppedIn(absl::StrCat("feature detection, after ", after), s);
  };
  if (options.count < 0) {
    return absl::InvalidArgumentError(
        absl::StrCat("count = ", options.count, " must be 0 (every maximum) or positive"));
  }
  if (!(options.time >= 0) || !std::isfinite(options.time)) {
    return absl::InvalidArgumentError(absl::StrCat(
        "time = ", options.time, " must be 0 (time_factor / lambda_2) or a positive time"));
  }
  if (!(options.min_separation >= 0) || !std::isfinite(options.min_separation)) {
    return absl::InvalidArgumentError(absl::StrCat("min_separation = ", options.min_separation,
                                                   " must be a non-negative finite number"));
  }
  const MeshData& data = spectrum.mesh_data();
  if (distances != nullptr && distances->mesh_data().id != data.id) {
    return absl::InvalidArgumentError("the distance solver belongs to another mesh");
  }

  FeaturePoints out;
  if (options.time > 0) {
    out.time = options.time;
  } else {
    absl::StatusOr<double> t = HksTime(spectrum, options.time_factor);
    if (!t.ok()) return t.status();
    out.time = *t;
  }
  out.truncation_weight = HksTruncationWeight(spectrum, out.time);
  absl::StatusOr<Eigen::VectorXd> hks = HeatKernelSignature(spectrum, out.time);
  if (!hks.ok()) return hks.status();
  out.hks_field = *std::move(hks);
  if (absl::Status s = stopped("the HKS field"); !s.ok()) return s;

  // Vertices in no face have eigenvector entries 0 and no neighbours: each would be a
  // one-vertex component with a maximum of infinite persistence. Keep them out.
  Eigen::VectorXd filtered = out.hks_field;
  const MeshTopology& topology = data.topology;
  for (int v = 0; v < data.num_vertices(); ++v) {
    if (topology.offsets[v + 1] == topology.offsets[v]) {
      filtered[v] = -std::numeric_limits<double>::infinity();
    }
  }
  absl::StatusOr<std::vector<PersistentMaximum>> maxima = PersistentMaxima(filtered, topology);
  if (!maxima.ok()) return maxima.status();
  if (absl::Status s = stopped("the persistence pass"); !s.ok()) return s;
  out.num_maxima = static_cast<int>(maxima->size());
  const size_t want = options.count == 0 ? maxima->size() : static_cast<size_t>(options.count);

  std::shared_ptr<const DistanceSolver> own_solver;
  Eigen::VectorXd nearest;  // geodesic distance to the nearest chosen point
  const double separation = options.min_separation * std::sqrt(spectrum.surface_area());
  if (separation > 0) {
    if (distances == nullptr) {
      absl::StatusOr<std::shared_ptr<const DistanceSolver>> s =
          CreateDistanceSolver(spectrum.mesh_data_ptr(), options.distance, nullptr, stop);
      if (!s.ok()) return s.status();
      own_solver = *std::move(s);
      distances = own_solver.get();
    }
    nearest.setConstant(data.num_vertices(), std::numeric_limits<double>::infinity());
  }
  for (const PersistentMaximum& m : *maxima) {
    if (out.vertices.size() >= want) break;
    if (separation > 0) {
      if (nearest[m.vertex] < separation) continue;
      const VertexId source[] = {m.vertex};
      absl::StatusOr<Eigen::MatrixXd> d = distances->Distances(source, stop);
      if (!d.ok()) return d.status();
      nearest = nearest.cwiseMin(d->col(0));
    }
    out.vertices.push_back(m.vertex);
    out.hks.push_back(m.value);
    out.persistence.push_back(m.persistence);
  }
  return out;
}

std::string EncodeFeaturePointsPly(const MeshData& data, const FeaturePoints& features,
                                   double marker_radius) {
  VertexColors colors = ColorizeField(features.hks_field);
  PaintVertexDisks(data, features.vertices, marker_radius, {230, 20, 20}, &colors);
  return EncodeFieldPly(data.mesh, features.hks_field, colors);
}

}  // namespace fuzzygeo
