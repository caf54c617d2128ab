// Spectral distances from the Laplace-Beltrami spectrum (core/spectral/laplace_beltrami.h),
// the metrics the paper's Section 3 suggests fuzzy geodesics could be built on:
//
//   diffusion   d_t(x, y)^2 = sum_{i >= 2} exp(-2 lambda_i t) (phi_i(x) - phi_i(y))^2
//               (Coifman, Lafon, "Diffusion maps", 2006), at one time t;
//   biharmonic  d_B(x, y)^2 = sum_{i >= 2} (phi_i(x) - phi_i(y))^2 / lambda_i^2
//               (Lipman, Rustamov, Funkhouser, "Biharmonic Distance", ACM TOG 2010, Eq. 4).
//
// Both are Euclidean distances between spectral embeddings e(x) = (w_i phi_i(x))_{i >= 2}, so
// they are metrics (pseudo-metrics once truncated) by construction: symmetric, zero on the
// diagonal, triangle inequality. Neither is a path metric, so "shortest paths" of their fuzzy
// geodesics are wider (biharmonic is close to geodesic at mid range, Lipman et al. Fig. 6;
// diffusion saturates for points further apart than about sqrt(t)).
//
// Units. The spectrum is at unit area (eigenvalues lambda^ = A lambda, eigenfunctions
// phi^ = sqrt(A) phi). The biharmonic distance is returned in the mesh's length unit:
// d_B = sqrt(A) * (the same sum over the unit-area pairs). The diffusion distance has no length
// unit (it is a difference of heat distributions); it is returned as sqrt(A) times its
// unit-area value, which scales like a length when the mesh is scaled (so sigma as a fraction
// of the point set's diameter, and IC, are scale-free with it as with the others). Its time is
// t = diffusion_time_factor / lambda^_2 on the unit-area mesh, the convention of the HKS time
// (heat_kernel_signature.h): the slowest non-constant mode has decayed to exp(-factor).
//
// Truncation. Only the first k = spectral_eigenpairs pairs are used. The squared distance's
// tail beyond k is bounded by 2 max|phi^|^2 sum_{i > k} w_i^2, with (Weyl) lambda^_i ~ 4 pi i:
// about 2 max|phi^|^2 / (16 pi^2 k) for biharmonic, and exp(-2 lambda^_k t) / (1 - exp(-8 pi
// t)) times the same for diffusion; weight_of_last_pair() reports w_k / w_2 for logs.
// bench/beyond_bench measures the effect of k on the distances and on the fields.
#ifndef FUZZYGEO_CORE_GEODESIC_SPECTRAL_DISTANCE_H_
#define FUZZYGEO_CORE_GEODESIC_SPECTRAL_DISTANCE_H_

#include <memory>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "core/spectral/laplace_beltrami.h"
#include "core/geodesic/distance_solver.h"

namespace fuzzygeo {

// Stateful: holds the #V x (k - 1) embedding; each query is O(#V k) per source. Thread-safe.
class SpectralDistanceSolver final : public DistanceSolver {
 public:
  // options.method must be kDiffusion or kBiharmonic; uses options.spectral_eigenpairs (the
  // first k pairs of `spectrum`, which must have at least that many) and, for diffusion,
  // options.diffusion_time_factor. InvalidArgument for other options or a spectrum with too
  // few pairs; FailedPrecondition when lambda_2 is not positive.
  static absl::StatusOr<std::shared_ptr<const SpectralDistanceSolver>> Create(
      std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum, const DistanceOptions& options);

  DistanceMethod method() const override { return method_; }
  size_t MemoryBytes() const override;
  // Diffusion only: the unit-area time t used (0 for biharmonic).
  double diffusion_time() const { return time_; }
  // w_k / w_2: the relative weight of the last pair kept (see Truncation above).
  double weight_of_last_pair() const { return last_weight_; }
  // Row x is e(x), scaled so that distances are |e(x) - e(y)| (#V x (k - 1)).
  const Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>& embedding()
      const {
    return embedding_;
  }

 private:
  SpectralDistanceSolver(std::shared_ptr<const MeshData> data, DistanceMethod method)
      : DistanceSolver(std::move(data)), method_(method) {}
  absl::StatusOr<Eigen::MatrixXd> ComputeDistances(absl::Span<const VertexId> sources,
                                                   const StopCondition& stop) const override;

  DistanceMethod method_;
  double time_ = 0;
  double last_weight_ = 0;
  Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> embedding_;
};

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_GEODESIC_SPECTRAL_DISTANCE_H_
