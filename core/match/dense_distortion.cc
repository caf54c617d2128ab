#include "core/match/dense_distortion.h"

#include <cmath>
#include <cstdint>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/match/dense_sampling.h"

namespace fuzzygeo {

absl::StatusOr<DistortionSamples> SampleForDistortion(const DistanceSolver& source, int samples,
                                                      const StopCondition& stop) {
  if (samples < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("distortion samples = ", samples, " must be at least 2"));
  }
  const VertexId first = 0;
  absl::StatusOr<VertexSamples> s =
      FarthestPointSamples(source.mesh_data(), samples, {&first, 1}, stop);
  if (!s.ok()) return s.status();
  DistortionSamples out;
  out.source = &source;
  out.vertices = std::move(s->vertices);
  absl::StatusOr<Eigen::MatrixXd> d = source.Distances(out.vertices, stop);
  if (!d.ok()) return d.status();
  out.distances = *std::move(d);
  return out;
}

absl::StatusOr<double> GeodesicDistortion(const DistortionSamples& source,
                                          const DistanceSolver& target,
                                          absl::Span<const VertexId> map,
                                          const StopCondition& stop) {
  const MeshData& a = source.source->mesh_data();
  const MeshData& b = target.mesh_data();
  if (static_cast<int>(map.size()) != a.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat("the map has ", map.size(),
                                                   " entries but the source has ",
                                                   a.num_vertices(), " vertices"));
  }
  const std::vector<VertexId>& xs = source.vertices;
  std::vector<VertexId> images;
  images.reserve(xs.size());
  for (VertexId x : xs) {
    const VertexId y = map[x];
    if (y < 0 || y >= b.num_vertices()) {
      return absl::InvalidArgumentError(absl::StrCat("map[", x, "] = ", y,
                                                     " is not a vertex of the target (",
                                                     b.num_vertices(), " vertices)"));
    }
    images.push_back(y);
  }
  const Eigen::MatrixXd& da = source.distances;
  absl::StatusOr<Eigen::MatrixXd> db = target.Distances(images, stop);
  if (!db.ok()) return db.status();
  const double unit_a = std::sqrt(a.stats.surface_area);
  const double unit_b = std::sqrt(b.stats.surface_area);
  double sum = 0;
  int64_t pairs = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    for (size_t j = i + 1; j < xs.size(); ++j) {
      // Each distance from both ends: the heat method is not exactly symmetric.
      const double dij_a = 0.5 * (da(xs[j], i) + da(xs[i], j)) / unit_a;
      const double dij_b = 0.5 * ((*db)(images[j], i) + (*db)(images[i], j)) / unit_b;
      if (!std::isfinite(dij_a) || !std::isfinite(dij_b)) continue;
      sum += std::abs(dij_a - dij_b);
      ++pairs;
    }
  }
  return pairs == 0 ? 0.0 : sum / static_cast<double>(pairs);
}

absl::StatusOr<double> GeodesicDistortion(const DistanceSolver& source,
                                          const DistanceSolver& target,
                                          absl::Span<const VertexId> map, int samples,
                                          const StopCondition& stop) {
  absl::StatusOr<DistortionSamples> s = SampleForDistortion(source, samples, stop);
  if (!s.ok()) return s.status();
  return GeodesicDistortion(*s, target, map, stop);
}

}  // namespace fuzzygeo
