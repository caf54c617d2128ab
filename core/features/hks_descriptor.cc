#include "core/features/hks_descriptor.h"

#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/mesh/mesh_data.h"

namespace fuzzygeo {

std::string HksDescriptorOptions::CacheKey() const {
  return absl::StrFormat("T=%d:lo=%.17g:hi=%.17g:k=%d", num_times, min_time_factor,
                         max_time_factor, num_eigenpairs);
}

absl::StatusOr<std::vector<double>> HksDescriptorTimes(const LaplaceBeltramiSpectrum& spectrum,
                                                       const HksDescriptorOptions& options) {
  if (options.num_times < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("num_times = ", options.num_times, " must be at least 1"));
  }
  const double lo = options.min_time_factor, hi = options.max_time_factor;
  if (!(lo > 0) || !std::isfinite(lo)) {
    return absl::InvalidArgumentError(
        absl::StrCat("min_time_factor = ", lo, " must be a positive finite number"));
  }
  if (!(hi >= lo) || !std::isfinite(hi)) {
    return absl::InvalidArgumentError(absl::StrCat("max_time_factor = ", hi,
                                                   " must be finite and >= min_time_factor = ",
                                                   lo));
  }
  const double lambda2 = spectrum.eigenvalues()[1];
  if (!(lambda2 > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("lambda_2 = ", lambda2, " is not positive: no HKS time scale"));
  }
  const int n = options.num_times;
  std::vector<double> times(n);
  for (int j = 0; j < n; ++j) {
    const double s = n == 1 ? 0.0 : static_cast<double>(j) / (n - 1);
    times[j] = lo * std::pow(hi / lo, s) / lambda2;
  }
  return times;
}

absl::StatusOr<Eigen::MatrixXd> HksDescriptors(const LaplaceBeltramiSpectrum& spectrum,
                                               absl::Span<const VertexId> points,
                                               const HksDescriptorOptions& options) {
  absl::StatusOr<std::vector<double>> times = HksDescriptorTimes(spectrum, options);
  if (!times.ok()) return times.status();
  if (absl::Status s = ValidateVertexIds(spectrum.mesh_data().mesh, points, "points"); !s.ok()) {
    return s;
  }
  const Eigen::VectorXd& lambda = spectrum.eigenvalues();
  const Eigen::MatrixXd& phi = spectrum.eigenvectors();
  const int k = spectrum.num_eigenpairs(), T = static_cast<int>(times->size());
  Eigen::MatrixXd out(static_cast<int>(points.size()), T);
  for (int j = 0; j < T; ++j) {
    const Eigen::ArrayXd w = (-lambda.array() * (*times)[j]).exp();
    const double trace = w.sum();
    for (size_t i = 0; i < points.size(); ++i) {
      double hks = 0.0;
      for (int e = 0; e < k; ++e) hks += w[e] * phi(points[i], e) * phi(points[i], e);
      // HKS >= exp(-lambda_1 t) phi_1^2 = 1 (the constant mode), so the log is finite.
      out(static_cast<int>(i), j) = std::log(hks / trace);
    }
  }
  return out;
}

Eigen::MatrixXd HksDescriptorDistances(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b) {
  Eigen::MatrixXd d(a.rows(), b.rows());
  const double inv_t = a.cols() > 0 ? 1.0 / static_cast<double>(a.cols()) : 0.0;
  for (int i = 0; i < a.rows(); ++i) {
    for (int j = 0; j < b.rows(); ++j) d(i, j) = std::sqrt((a.row(i) - b.row(j)).squaredNorm() * inv_t);
  }
  return d;
}

}  // namespace fuzzygeo
