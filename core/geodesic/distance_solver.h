// Geodesic distance fields from many sources behind one interface, selectable by name.
//
//   dijkstra   shortest paths on the mesh's edge graph with Euclidean edge lengths (what the
//              paper uses); exact on the graph, 5-8% longer than surface geodesics on average.
//   heat       the heat method (Crane, Weischedel, Wardetzky 2013); see heat_method.h.
//   diffusion  diffusion distance at one time t, from the Laplace-Beltrami spectrum;
//   biharmonic biharmonic distance (Lipman, Rustamov, Funkhouser 2010), likewise; both in
//              spectral_distance.h (units, time and truncation documented there).
//
// A solver is built once per mesh and answers queries from any number of threads (every
// query method is const and allocates its own scratch), so the server caches it.
#ifndef FUZZYGEO_CORE_GEODESIC_DISTANCE_SOLVER_H_
#define FUZZYGEO_CORE_GEODESIC_DISTANCE_SOLVER_H_

#include <memory>
#include <string>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/mesh/mesh_data.h"
#include "core/util/sparse_cholesky.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

class LaplaceBeltramiSpectrum;  // core/spectral/laplace_beltrami.h

enum class DistanceMethod { kDijkstra, kHeat, kDiffusion, kBiharmonic };

// The heat method's boundary condition for its heat flow step on meshes with boundary
// (heat_method.h). Closed meshes are unaffected.
enum class HeatBoundary {
  kNeumann,   // zero normal derivative: heat reflects off the boundary
  kAveraged,  // the mean of the Neumann and Dirichlet (u = 0) solutions (Crane et al., Sec. 3.2)
};

absl::StatusOr<HeatBoundary> ParseHeatBoundary(absl::string_view name);
absl::string_view HeatBoundaryName(HeatBoundary boundary);

// Whether the method is computed from a Laplace-Beltrami spectrum (diffusion, biharmonic).
bool IsSpectralDistance(DistanceMethod method);

absl::StatusOr<DistanceMethod> ParseDistanceMethod(absl::string_view name);
absl::string_view DistanceMethodName(DistanceMethod method);

struct DistanceOptions {
  DistanceMethod method = DistanceMethod::kHeat;
  // Heat method only. Time step t = heat_time_factor * mean_edge_length^2 (Crane et al.'s
  // recommendation is 1; see heat_method.h for the measured trade-off).
  double heat_time_factor = 1.0;
  // Heat method only: the sparse factorisation used for both linear systems.
  CholeskyBackend heat_backend = CholeskyBackend::kCholmod;
  // Heat method only: the boundary condition of the heat flow step (costs one more
  // factorisation and solve on meshes with boundary).
  HeatBoundary heat_boundary = HeatBoundary::kAveraged;
  // Heat method only: right-hand sides solved together per batch (bounds memory at
  // about 8 * (#V + 3 #F) * batch bytes).
  int heat_batch = 32;
  // Diffusion and biharmonic only: k, the Laplace-Beltrami eigenpairs used (the constant mode
  // included; its term is zero). 100: biharmonic distances change by < 1% of the diameter from
  // k = 100 to 200 on the SHREC'07 meshes (bench/beyond_bench).
  int spectral_eigenpairs = 100;
  // Diffusion only: the time t = diffusion_time_factor / lambda_2 on the unit-area mesh. 1 ranks
  // the SHREC'07 manifests best of 0.1, 1 (README); smaller times are more local.
  double diffusion_time_factor = 1.0;

  // A short stable key for caches, e.g. "heat:t=1:cholmod", "biharmonic:k=100".
  std::string CacheKey() const;
};

class DistanceSolver {
 public:
  virtual ~DistanceSolver() = default;

  // Distances in the mesh's length unit: a #V x k matrix whose column j holds d(., sources[j]).
  // Vertices on another connected component than the source get +infinity.
  // InvalidArgument if a source is out of range. `stop` is checked between units of work
  // (Dijkstra and the spectral methods: sources; the heat method: the solves and face passes
  // of each batch), never inside a triangular solve.
  absl::StatusOr<Eigen::MatrixXd> Distances(absl::Span<const VertexId> sources,
                                            const StopCondition& stop = {}) const;

  virtual DistanceMethod method() const = 0;
  // Bytes held by the solver beyond the MeshData it shares, for cache accounting.
  virtual size_t MemoryBytes() const = 0;
  const MeshData& mesh_data() const { return *data_; }
  const std::shared_ptr<const MeshData>& mesh_data_ptr() const { return data_; }

 protected:
  explicit DistanceSolver(std::shared_ptr<const MeshData> data) : data_(std::move(data)) {}
  // Sources are valid here. Must be thread-safe. Returns the first failed check of `stop`.
  virtual absl::StatusOr<Eigen::MatrixXd> ComputeDistances(absl::Span<const VertexId> sources,
                                                           const StopCondition& stop) const = 0;

 private:
  std::shared_ptr<const MeshData> data_;
};

// Builds (precomputes / factors) the solver selected by options.method. The spectral methods
// compute the Laplace-Beltrami spectrum with options.spectral_eigenpairs pairs (and otherwise
// SpectrumOptions' defaults) unless `spectrum` is given (e.g. from a cache; it must belong to
// `data`'s mesh and have at least that many pairs). Other methods ignore `spectrum`. `stop` is
// checked between the stages of the precomputation (not inside a factorisation).
absl::StatusOr<std::shared_ptr<const DistanceSolver>> CreateDistanceSolver(
    std::shared_ptr<const MeshData> data, const DistanceOptions& options = {},
    std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum = nullptr,
    const StopCondition& stop = {});

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_DISTANCE_SOLVER_H_
