// Where the scoring pipeline gets per-mesh derived data, and the one place that assembles it:
//
//   mesh -> Laplace-Beltrami spectrum (core/spectral)            [spectral metrics, HKS]
//        -> distance solver (core/geodesic)                      [precomputed per metric]
//        -> distances of a point set (fields + pairwise, Eq. 1's d)
//        -> intersection configuration (Definition 4.2, core/ic)
//
// Each stage is computed at most once per (mesh, options, points) as the memo decides: the
// server memoises in its byte-budgeted, single-flight LRU cache and runs computations in its
// compute slots (server/cached_pipeline.h); benches, tests and in-process evaluation use
// InMemoryDerivedData. Keys all start with "<mesh id>|", so a mesh's entries can be dropped
// together. scorer_factory.h builds scorers from these stages.
//
// Thread-safe: stages may be requested from any number of threads; values are shared
// read-only (std::shared_ptr<const T>).
//
// Stopping. Every stage passes a stop condition to its kernel (the rule in
// core/util/stop_condition.h), but not necessarily the caller's: the memo decides under which
// condition a computation runs (GetOrCompute's `work`). InMemoryDerivedData runs it under the
// caller's; the server runs a computation shared by several requests until the last of them
// gives up (server/derived_cache.h).
#ifndef FUZZYGEO_CORE_PIPELINE_DERIVED_DATA_H_
#define FUZZYGEO_CORE_PIPELINE_DERIVED_DATA_H_

#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "absl/functional/function_ref.h"
#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"
#include "absl/types/span.h"
#include "core/features/hks_descriptor.h"
#include "core/geodesic/distance_solver.h"
#include "core/geodesic/fuzzy_geodesic.h"
#include "core/ic/intersection_configuration.h"
#include "core/mesh/mesh_data.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/util/stop_condition.h"

namespace fuzzygeo {

class DerivedData {
 public:
  virtual ~DerivedData() = default;

  // A value and the bytes it holds (for cache budgets).
  using Computed = absl::StatusOr<std::pair<std::shared_ptr<const void>, int64_t>>;
  // Computes a value, checking `work` (the memo's stop condition for this computation).
  using Compute = absl::FunctionRef<Computed(const StopCondition& work)>;

  // The cache kinds, as they appear in server statistics.
  static constexpr absl::string_view kSpectrum = "spectrum";
  static constexpr absl::string_view kSolver = "distance_solver";
  static constexpr absl::string_view kPointDistances = "point_distances";
  static constexpr absl::string_view kIc = "ic";

  // The Laplace-Beltrami spectrum (for the spectral metrics, HKS, feature points).
  absl::StatusOr<std::shared_ptr<const LaplaceBeltramiSpectrum>> Spectrum(
      const std::shared_ptr<const MeshData>& mesh, const SpectrumOptions& options,
      const StopCondition& stop);
  // The precomputed distance solver of options.method (the spectral methods share the
  // mesh's spectrum with the other stages).
  absl::StatusOr<std::shared_ptr<const DistanceSolver>> Solver(
      const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
      const StopCondition& stop);
  // Distance fields and pairwise distances of a point set. The points are validated first
  // (InvalidArgument for an empty set or an id out of range, FailedPrecondition for points on
  // different components), so bad points give their own error before any computation.
  absl::StatusOr<std::shared_ptr<const PointSetDistances>> PointDistances(
      const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& options,
      absl::Span<const VertexId> points, const StopCondition& stop);
  // IC_S (Definition 4.2) of a point set under `distance`.
  absl::StatusOr<std::shared_ptr<const IntersectionConfiguration>> Ic(
      const std::shared_ptr<const MeshData>& mesh, const DistanceOptions& distance,
      const IcOptions& ic, absl::Span<const VertexId> points, const StopCondition& stop);
  // #points x T multi-scale HKS descriptors, from the mesh's spectrum with
  // options.num_eigenpairs pairs (not memoised: cheap once the spectrum is there).
  absl::StatusOr<Eigen::MatrixXd> HksDescriptorsOf(const std::shared_ptr<const MeshData>& mesh,
                                                   absl::Span<const VertexId> points,
                                                   const HksDescriptorOptions& options,
                                                   const StopCondition& stop);

 protected:
  // Returns the value memoised under `key` (of cache kind `kind`), or runs `compute` and
  // memoises its result. `stop` is the caller's: it bounds the caller's wait, and the
  // implementation passes `compute` the condition the computation runs under. `mesh` is the
  // value's mesh; `units` the computation's size in a unit its cost grows in proportion to,
  // for estimates of its duration (the mesh's vertices, times the point count or the pairs of
  // pairs for the point-set stages).
  virtual absl::StatusOr<std::shared_ptr<const void>> GetOrCompute(
      absl::string_view kind, const std::string& key, const MeshData& mesh, double units,
      Compute compute, const StopCondition& stop) = 0;
  // The value memoised under `key`, or nullptr: computes nothing. A stage asks it before it
  // fetches its inputs, so that a memoised value never has them computed again (a distance
  // solver evicted from a budgeted cache, for point-set distances still cached). The default
  // knows of none: every lookup then goes through GetOrCompute.
  virtual std::shared_ptr<const void> Cached(absl::string_view kind, const std::string& key) {
    (void)kind;
    (void)key;
    return nullptr;
  }

 private:
  template <typename T>
  absl::StatusOr<std::shared_ptr<const T>> Get(absl::string_view kind, const std::string& key,
                                               const MeshData& mesh, double units,
                                               Compute compute, const StopCondition& stop) {
    absl::StatusOr<std::shared_ptr<const void>> v =
        GetOrCompute(kind, key, mesh, units, compute, stop);
    if (!v.ok()) return v.status();
    return std::static_pointer_cast<const T>(*std::move(v));
  }
};

// Memoises every stage in memory, without bound: for benches, tests and in-process evaluation
// over a known set of meshes. Concurrent requests for one key may compute it twice (the first
// stored value wins); use the server's cache for single-flight and budgets.
class InMemoryDerivedData final : public DerivedData {
 public:
  int64_t computations() const;  // values computed so far
  int64_t bytes() const;         // bytes held

 protected:
  absl::StatusOr<std::shared_ptr<const void>> GetOrCompute(
      absl::string_view kind, const std::string& key, const MeshData& mesh, double units,
      Compute compute, const StopCondition& stop) override;

 private:
  mutable std::mutex mu_;
  std::map<std::string, std::shared_ptr<const void>> values_;  // guarded by mu_
  int64_t computations_ = 0;                                   // guarded by mu_
  int64_t bytes_ = 0;                                          // guarded by mu_
};

// The key of a point set: its vertex ids in order, comma-separated.
std::string PointsCacheKey(absl::Span<const VertexId> points);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_PIPELINE_DERIVED_DATA_H_
