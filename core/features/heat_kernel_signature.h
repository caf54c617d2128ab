// The heat kernel signature (Sun, Ovsjanikov, Guibas, "A Concise and Provably Informative
// Multi-Scale Signature Based on Heat Diffusion", SGP 2009, Eq. 4):
//
//   HKS(x, t) = k_t(x, x) = sum_i exp(-lambda_i t) phi_i(x)^2
//
// the heat remaining at x after time t from a unit source at x, summed here over the k
// eigenpairs of a LaplaceBeltramiSpectrum. Both lambda and phi are at unit area, so t is
// dimensionless and comparable across meshes; the constant mode contributes exactly 1.
//
// Time scale. Small t sees local curvature, large t the global shape; the fuzzy-geodesics paper
// (Sun, Chen, Funkhouser 2010, "Point feature detection") takes the maxima of HKS at "one large
// time scale". Here that scale is t = time_factor / lambda_2, lambda_2 the first non-zero
// eigenvalue: the slowest non-constant mode has decayed to exp(-time_factor) of its weight, so
// the same factor selects a comparable scale on every shape. For reference, SOG09 sample
// t in [4 ln 10 / lambda_k, 4 ln 10 / lambda_2], i.e. time_factor up to 4 ln 10 = 9.2.
//
// Truncation. Modes beyond k are dropped. The weight of the last kept mode, exp(-lambda_k t),
// bounds the relative size of what is dropped up to the mode density (Weyl: lambda_i ~ 4 pi i
// at unit area, so the tail is about exp(-lambda_k t) / (1 - exp(-4 pi t))).
// bench/features_bench measures the effect of k on the field directly.
#ifndef FUZZYGEO_CORE_FEATURES_HEAT_KERNEL_SIGNATURE_H_
#define FUZZYGEO_CORE_FEATURES_HEAT_KERNEL_SIGNATURE_H_

#include <Eigen/Core>
#include <vector>

#include "absl/status/statusor.h"
#include "absl/types/span.h"
#include "core/spectral/laplace_beltrami.h"

namespace fuzzygeo {

// time_factor of the default feature time t = time_factor / lambda_2 (see above; chosen on the
// SHREC'07 Octopus, Human and Ant meshes by bench/features_shrec07, which reports the others).
inline constexpr double kDefaultHksTimeFactor = 1.0;

// t = time_factor / lambda_2. InvalidArgument unless time_factor > 0 and finite, or when
// lambda_2 is not positive.
absl::StatusOr<double> HksTime(const LaplaceBeltramiSpectrum& spectrum,
                               double time_factor = kDefaultHksTimeFactor);

// exp(-lambda_k t): the relative weight of the last eigenpair used at time t.
double HksTruncationWeight(const LaplaceBeltramiSpectrum& spectrum, double t);

// HKS(., t), #V. InvalidArgument unless t > 0 and finite (unit-area time).
absl::StatusOr<Eigen::VectorXd> HeatKernelSignature(const LaplaceBeltramiSpectrum& spectrum,
                                                    double t);

// HKS at several times, #V x T (column j at times[j]). InvalidArgument naming the first bad
// entry ("times[2] = -1 ...") or an empty list.
absl::StatusOr<Eigen::MatrixXd> HeatKernelSignature(const LaplaceBeltramiSpectrum& spectrum,
                                                    absl::Span<const double> times);

// SOG09's sampling: `count` times spaced logarithmically over
// [4 ln 10 / lambda_k, 4 ln 10 / lambda_2], ascending. InvalidArgument if count < 1.
absl::StatusOr<std::vector<double>> LogSpacedHksTimes(const LaplaceBeltramiSpectrum& spectrum,
                                                      int count);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_FEATURES_HEAT_KERNEL_SIGNATURE_H_
