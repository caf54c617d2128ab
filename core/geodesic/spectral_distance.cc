#include "core/geodesic/spectral_distance.h"

#include <cmath>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {

absl::StatusOr<std::shared_ptr<const SpectralDistanceSolver>> SpectralDistanceSolver::Create(
    std::shared_ptr<const LaplaceBeltramiSpectrum> spectrum, const DistanceOptions& options) {
  if (spectrum == nullptr) return absl::InvalidArgumentError("no spectrum");
  if (options.method != DistanceMethod::kDiffusion &&
      options.method != DistanceMethod::kBiharmonic) {
    return absl::InvalidArgumentError(absl::StrCat("method = ", DistanceMethodName(options.method),
                                                   " is not a spectral distance"));
  }
  const int k = options.spectral_eigenpairs;
  if (k < 2) {
    return absl::InvalidArgumentError(
        absl::StrCat("spectral_eigenpairs = ", k, " must be at least 2 (the constant mode and one more)"));
  }
  if (spectrum->num_eigenpairs() < k) {
    return absl::InvalidArgumentError(
        absl::StrCat("spectral_eigenpairs = ", k, " but the spectrum has only ",
                     spectrum->num_eigenpairs(), " pairs"));
  }
  const Eigen::VectorXd& lambda = spectrum->eigenvalues();
  if (!(lambda[1] > 0)) {
    return absl::FailedPreconditionError(absl::StrCat(
        "lambda_2 = ", lambda[1], " is not positive: the spectrum has no non-constant mode"));
  }
  std::shared_ptr<SpectralDistanceSolver> solver(
      new SpectralDistanceSolver(spectrum->mesh_data_ptr(), options.method));
  Eigen::VectorXd w(k - 1);
  if (options.method == DistanceMethod::kDiffusion) {
    const double f = options.diffusion_time_factor;
    if (!(f > 0) || !std::isfinite(f)) {
      return absl::InvalidArgumentError(absl::StrCat(
          "diffusion_time_factor = ", f, " must be a positive finite number"));
    }
    solver->time_ = f / lambda[1];
    for (int i = 1; i < k; ++i) w[i - 1] = std::exp(-lambda[i] * solver->time_);
  } else {
    for (int i = 1; i < k; ++i) w[i - 1] = 1.0 / lambda[i];
  }
  solver->last_weight_ = w[k - 2] / w[0];
  const double scale = std::sqrt(spectrum->surface_area());
  solver->embedding_ =
      spectrum->eigenvectors().middleCols(1, k - 1) * (scale * w).asDiagonal();
  return std::shared_ptr<const SpectralDistanceSolver>(std::move(solver));
}

size_t SpectralDistanceSolver::MemoryBytes() const {
  return sizeof(*this) + static_cast<size_t>(embedding_.size()) * sizeof(double);
}

absl::StatusOr<Eigen::MatrixXd> SpectralDistanceSolver::ComputeDistances(
    absl::Span<const VertexId> sources, const StopCondition& stop) const {
  const int nv = static_cast<int>(embedding_.rows()), d = static_cast<int>(embedding_.cols());
  Eigen::MatrixXd out(nv, static_cast<int>(sources.size()));
  for (size_t j = 0; j < sources.size(); ++j) {
    // One source is #V * k flops: ~10 ms at 100k vertices and k = 100.
    if (absl::Status s = stop.Check(); !s.ok()) {
      return StoppedIn(absl::StrCat("the spectral distances, after ", j, " of ", sources.size(),
                                    " sources"),
                       s);
    }
    const double* es = embedding_.data() + static_cast<size_t>(sources[j]) * d;
    double* col = out.col(static_cast<int>(j)).data();
    // Differences, not |e|^2 + |e_s|^2 - 2 e.e_s: exact zero at the source and bitwise
    // symmetry, and no cancellation for nearby points.
    for (int x = 0; x < nv; ++x) {
      const double* ex = embedding_.data() + static_cast<size_t>(x) * d;
      double sum = 0.0;
      for (int i = 0; i < d; ++i) {
        const double diff = ex[i] - es[i];
        sum += diff * diff;
      }
      col[x] = std::sqrt(sum);
    }
  }
  return out;
}

}  // namespace fuzzygeo
