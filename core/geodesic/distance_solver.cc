#include "core/geodesic/distance_solver.h"

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/geodesic/dijkstra.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/heat_method.h"
#include "core/geodesic/spectral_distance.h"

namespace fuzzygeo {

absl::StatusOr<DistanceMethod> ParseDistanceMethod(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "dijkstra") return DistanceMethod::kDijkstra;
  if (n == "heat") return DistanceMethod::kHeat;
  if (n == "diffusion") return DistanceMethod::kDiffusion;
  if (n == "biharmonic") return DistanceMethod::kBiharmonic;
  return absl::InvalidArgumentError(absl::StrCat(
      "unknown distance method '", name, "': expected dijkstra, heat, diffusion or biharmonic"));
}

absl::StatusOr<HeatBoundary> ParseHeatBoundary(absl::string_view name) {
  const std::string n = absl::AsciiStrToLower(name);
  if (n == "neumann") return HeatBoundary::kNeumann;
  if (n == "averaged") return HeatBoundary::kAveraged;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown heat boundary condition '", name, "': expected averaged or neumann"));
}

absl::string_view HeatBoundaryName(HeatBoundary boundary) {
  return boundary == HeatBoundary::kNeumann ? "neumann" : "averaged";
}

bool IsSpectralDistance(DistanceMethod method) {
  return method == DistanceMethod::kDiffusion || method == DistanceMethod::kBiharmonic;
}

absl::string_view DistanceMethodName(DistanceMethod method) {
  switch (method) {
    case DistanceMethod::kDijkstra: return "dijkstra";
    case DistanceMethod::kHeat: return "heat";
    case DistanceMethod::kDiffusion: return "diffusion";
    case DistanceMethod::kBiharmonic: return "biharmonic";
  }
  return "?";
}

std::string DistanceOptions::CacheKey() const {
  if (method == DistanceMethod::kDijkstra) return "dijkstra";
  if (method == DistanceMethod::kDiffusion) {
    return absl::StrFormat("diffusion:k=%d:t=%.17g", spectral_eigenpairs, diffusion_time_factor);
  }
  if (method == DistanceMethod::kBiharmonic) {
    return absl::StrFormat("biharmonic:k=%d", spectral_eigenpairs);
  }
  // %.17g: factors that differ in any digit must not share a cache entry. ":idt": sources whose
  // heat flow is negative somewhere are solved on the intrinsic Delaunay triangulation
  // (heat_method.h); fields cached on disk before that must not be served.
  return absl::StrFormat("heat:t=%.17g:%s:%s:idt", heat_time_factor,
                         CholeskyBackendName(heat_backend), HeatBoundaryName(heat_boundary));
}

absl::StatusOr<Eigen::MatrixXd> DistanceSolver::Distances(absl::Span<const VertexId> sources,
                                                          const StopCondition& stop) const {
  if (absl::Status s = ValidateVertexIds(data_->mesh, sources, "sources"); !s.ok()) return s;
  return ComputeDistances(sources, stop);
}

absl::StatusOr<std::shared_ptr<const DistanceSolver>> CreateDistanceSolver(
    std::shared_ptr<const MeshData> data, const DistanceOptions& options,
    std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum, const StopCondition& stop) {
  if (data == nullptr) return absl::InvalidArgumentError("no mesh");
  switch (options.method) {
    case DistanceMethod::kDijkstra: {
      auto solver = DijkstraDistanceSolver::Create(std::move(data));
      if (!solver.ok()) return solver.status();
      return std::shared_ptr<const DistanceSolver>(*std::move(solver));
    }
    case DistanceMethod::kHeat: {
      auto solver = HeatDistanceSolver::Create(std::move(data), options, stop);
      if (!solver.ok()) return solver.status();
      return std::shared_ptr<const DistanceSolver>(*std::move(solver));
    }
    case DistanceMethod::kDiffusion:
    case DistanceMethod::kBiharmonic: {
      if (spectrum == nullptr) {
        if (options.spectral_eigenpairs < 2) {
          return absl::InvalidArgumentError(absl::StrCat(
              "spectral_eigenpairs = ", options.spectral_eigenpairs, " must be at least 2"));
        }
        SpectrumOptions so;
        so.num_eigenpairs = options.spectral_eigenpairs;
        absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> s =
            LaplaceBeltramiSpectrum::Compute(data, so, stop);
        if (!s.ok()) return s.status();
        spectrum = *std::move(s);
      } else if (spectrum->mesh_data().id != data->id) {
        return absl::InvalidArgumentError("the spectrum belongs to another mesh");
      }
      auto solver = SpectralDistanceSolver::Create(std::move(spectrum), options);
      if (!solver.ok()) return solver.status();
      return std::shared_ptr<const DistanceSolver>(*std::move(solver));
    }
  }
  return absl::InvalidArgumentError("unknown distance method");
}

}  // namespace fuzzygeo
