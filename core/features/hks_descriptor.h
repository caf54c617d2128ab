// A multi-scale heat kernel signature as a point descriptor (Sun, Ovsjanikov, Guibas, SGP 2009,
// Section 5: HKS sampled at several times, each scaled by its integral over the surface):
//
//   D(x)_j = log( HKS(x, t_j) / H(t_j) ),   H(t) = sum_i exp(-lambda_i t)   (the heat trace)
//
// On the unit-area mesh H(t) is the surface mean of HKS(., t), so the scaled HKS is 1 on
// average at every time and its log is comparable across times and meshes; the log makes the
// distance see ratios, as HKS spans orders of magnitude over t. The distance between two
// points (on the same or different meshes) is the root mean square over the times:
//
//   d(x, y) = sqrt( 1/T sum_j (D(x)_j - D(y)_j)^2 ).
//
// Times: t_j = c_j / lambda_2, c_j log-spaced over [min_time_factor, max_time_factor], each
// mesh with its own lambda_2 (the HKS time convention of heat_kernel_signature.h), so that an
// isometry (same spectrum) gives the same times and a change of proportions moves them with
// the shape. The smallest time must keep the truncation small: exp(-lambda_k t_1) is reported
// by HksTruncationWeight; with the default 0.25 it is < 1e-3 at k = 100 on the SHREC'07 meshes
// (lambda_100 / lambda_2 > 30).
#ifndef FUZZYGEO_CORE_FEATURES_HKS_DESCRIPTOR_H_
#define FUZZYGEO_CORE_FEATURES_HKS_DESCRIPTOR_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo {

struct HksDescriptorOptions {
  int num_times = 6;             // T >= 1
  double min_time_factor = 0.25;  // t_1 = min_time_factor / lambda_2 (unit-area time)
  double max_time_factor = 4.0;   // t_T = max_time_factor / lambda_2; >= min_time_factor
  // k, the Laplace-Beltrami eigenpairs of the spectrum the descriptors are computed from (the
  // caller computes it; HksDescriptors uses whatever spectrum it is given). 100 keeps the
  // truncation below 1e-3 at the smallest default time (see above).
  int num_eigenpairs = 100;

  // A short stable key for caches, e.g. "T=6:lo=0.25:hi=4:k=100".
  std::string CacheKey() const;
};

// The T unit-area times of `spectrum` (ascending). InvalidArgument for bad options (naming the
// field and value) or a spectrum whose lambda_2 is not positive.
absl::StatusOr<std::vector<double>> HksDescriptorTimes(const LaplaceBeltramiSpectrum& spectrum,
                                                       const HksDescriptorOptions& options = {});

// #points x T: row i the descriptor of points[i]. InvalidArgument as above, or for an
// out-of-range point.
absl::StatusOr<Eigen::MatrixXd> HksDescriptors(const LaplaceBeltramiSpectrum& spectrum,
                                               absl::Span<const VertexId> points,
                                               const HksDescriptorOptions& options = {});

// m x m': entry (i, j) = d(row i of a, row j of b). Both must have the same T (columns).
Eigen::MatrixXd HksDescriptorDistances(const Eigen::MatrixXd& a, const Eigen::MatrixXd& b);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_FEATURES_HKS_DESCRIPTOR_H_
