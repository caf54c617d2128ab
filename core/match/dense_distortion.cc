#include "core/match/dense_distortion.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "absl/status/status.h"
#include "absl/strings/str_cat.h"
#include "core/match/dense_sampling.h"

namespace fuzzygeo {

absl::StatusOr<double> GeodesicDistortion(const DistanceSolver& source,
                                          const DistanceSolver& target,
                                          absl::Span<const VertexId> map, int samples,
                                          const StopCondition& stop) {
  const MeshData& a = source.mesh_data();
  const MeshData& b = target.mesh_data();
  if (samples < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("distortion samples = ", samples, " must be at least 2"));
  }
  if (static_cast<int>(map.size()) != a.num_vertices()) {
    return absl::InvalidArgumentError(absl::StrCat("the map has ", map.size(),
                                                   " entries but the source has ",
                                                   a.num_vertices(), " vertices"));
  }
  const VertexId first = 0;
  absl::StatusOr<VertexSamples> s = FarthestPointSamples(a, samples, {&first, 1}, stop);
  if (!s.ok()) return s.status();
  const std::vector<VertexId>& xs = s->vertices;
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
  absl::StatusOr<Eigen::MatrixXd> da = source.Distances(xs, stop);
  if (!da.ok()) return da.status();
  absl::StatusOr<Eigen::MatrixXd> db = target.Distances(images, stop);
  if (!db.ok()) return db.status();
  const double unit_a = std::sqrt(a.stats.surface_area);
  const double unit_b = std::sqrt(b.stats.surface_area);
  double sum = 0;
  int64_t pairs = 0;
  for (size_t i = 0; i < xs.size(); ++i) {
    for (size_t j = i + 1; j < xs.size(); ++j) {
      // Each distance from both ends: the heat method is not exactly symmetric.
      const double dij_a = 0.5 * ((*da)(xs[j], i) + (*da)(xs[i], j)) / unit_a;
      const double dij_b = 0.5 * ((*db)(images[j], i) + (*db)(images[i], j)) / unit_b;
      if (!std::isfinite(dij_a) || !std::isfinite(dij_b)) continue;
      sum += std::abs(dij_a - dij_b);
      ++pairs;
    }
  }
  return pairs == 0 ? 0.0 : sum / static_cast<double>(pairs);
}

}  // namespace fuzzygeo
