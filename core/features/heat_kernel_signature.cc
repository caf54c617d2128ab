#include "core/features/heat_kernel_signature.h"

#include <cmath>
#include <numbers>

#include "absl/strings/str_cat.h"

namespace fuzzygeo {
namespace {

absl::Status ValidateTime(double t, const std::string& field) {
  if (!(t > 0) || !std::isfinite(t)) {
    return absl::InvalidArgumentError(
        absl::StrCat(field, " = ", t, " must be a positive finite time (unit-area HKS time)"));
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<double> HksTime(const LaplaceBeltramiSpectrum& spectrum, double time_factor) {
  if (!(time_factor > 0) || !std::isfinite(time_factor)) {
    return absl::InvalidArgumentError(
        absl::StrCat("time_factor = ", time_factor, " must be a positive finite number"));
  }
  const double lambda2 = spectrum.eigenvalues()[1];
  if (!(lambda2 > 0)) {
    return absl::InvalidArgumentError(
        absl::StrCat("lambda_2 = ", lambda2, " is not positive: no HKS time scale"));
  }
  return time_factor / lambda2;
}

double HksTruncationWeight(const LaplaceBeltramiSpectrum& spectrum, double t) {
  return std::exp(-spectrum.eigenvalues()[spectrum.num_eigenpairs() - 1] * t);
}

absl::StatusOr<Eigen::VectorXd> HeatKernelSignature(const LaplaceBeltramiSpectrum& spectrum,
                                                    double t) {
  if (absl::Status s = ValidateTime(t, "t"); !s.ok()) return s;
  const Eigen::MatrixXd& phi = spectrum.eigenvectors();
  const Eigen::VectorXd& lambda = spectrum.eigenvalues();
  Eigen::VectorXd hks = Eigen::VectorXd::Zero(phi.rows());
  for (int i = 0; i < phi.cols(); ++i) {
    hks += std::exp(-lambda[i] * t) * phi.col(i).cwiseAbs2();
  }
  return hks;
}

absl::StatusOr<Eigen::MatrixXd> HeatKernelSignature(const LaplaceBeltramiSpectrum& spectrum,
                                                    absl::Span<const double> times) {
  if (times.empty()) return absl::InvalidArgumentError("times is empty");
  const int k = spectrum.num_eigenpairs();
  Eigen::MatrixXd weights(k, static_cast<int>(times.size()));
  for (size_t j = 0; j < times.size(); ++j) {
    if (absl::Status s = ValidateTime(times[j], absl::StrCat("times[", j, "]")); !s.ok()) {
      return s;
    }
    weights.col(j) = (-spectrum.eigenvalues().array() * times[j]).exp().matrix();
  }
  // One GEMM: (#V x k) squared eigenvectors times (k x T) weights.
  return Eigen::MatrixXd(spectrum.eigenvectors().array().square().matrix() * weights);
}

absl::StatusOr<std::vector<double>> LogSpacedHksTimes(const LaplaceBeltramiSpectrum& spectrum,
                                                      int count) {
  if (count < 1) {
    return absl::InvalidArgumentError(absl::StrCat("count = ", count, " must be at least 1"));
  }
  const Eigen::VectorXd& lambda = spectrum.eigenvalues();
  const double c = 4 * std::numbers::ln10;
  const double t_max = c / lambda[1];
  const double t_min = c / lambda[lambda.size() - 1];
  if (!(t_max > 0) || !std::isfinite(t_max)) {
    return absl::InvalidArgumentError("lambda_2 is not positive: no HKS time range");
  }
  std::vector<double> times(count);
  for (int j = 0; j < count; ++j) {
    const double s = count == 1 ? 1.0 : static_cast<double>(j) / (count - 1);
    times[j] = t_min * std::pow(t_max / t_min, s);
  }
  return times;
}

}  // namespace fuzzygeo
