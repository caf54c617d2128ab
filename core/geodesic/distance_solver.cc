#include "core/geodesic/distance_solver.h"

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/geodesic/dijkstra.h"
#include "core/geodesic/heat_method.h"

namespace fuzzygeo {

absl::StatusOr<DistanceMethod> ParseDistanceMethod(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "dijkstra") return DistanceMethod::kDijkstra;
  if (n == "heat") return DistanceMethod::kHeat;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown distance method '", name, "': expected dijkstra or heat"));
}

absl::string_view DistanceMethodName(DistanceMethod method) {
  switch (method) {
    case DistanceMethod::kDijkstra: return "dijkstra";
    case DistanceMethod::kHeat: return "heat";
  }
  return "?";
}

std::string DistanceOptions::CacheKey() const {
  if (method == DistanceMethod::kDijkstra) return "dijkstra";
  return absl::StrFormat("heat:t=%g:%s", heat_time_factor, CholeskyBackendName(heat_backend));
}

absl::StatusOr<Eigen::MatrixXd> DistanceSolver::Distances(
    absl::Span<const VertexId> sources) const {
  if (absl::Status s = ValidateVertexIds(data_->mesh, sources, "sources"); !s.ok()) return s;
  return ComputeDistances(sources);
}

absl::StatusOr<std::shared_ptr<const DistanceSolver>> CreateDistanceSolver(
    std::shared_ptr<const MeshData> data, const DistanceOptions& options) {
  if (data == nullptr) return absl::InvalidArgumentError("no mesh");
  switch (options.method) {
    case DistanceMethod::kDijkstra: {
      auto solver = DijkstraDistanceSolver::Create(std::move(data));
      if (!solver.ok()) return solver.status();
      return std::shared_ptr<const DistanceSolver>(*std::move(solver));
    }
    case DistanceMethod::kHeat: {
      auto solver = HeatDistanceSolver::Create(std::move(data), options);
      if (!solver.ok()) return solver.status();
      return std::shared_ptr<const DistanceSolver>(*std::move(solver));
    }
  }
  return absl::InvalidArgumentError("unknown distance method");
}

}  // namespace fuzzygeo
