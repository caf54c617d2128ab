// The correspondence benchmark's error measure (Kim, Lipman, Funkhouser 2011), used by the
// automatic mode of `fuzzygeo eval`: for each matched pair (a, b), take the ground-truth
// landmark nearest to a on A; the error is the geodesic distance on B from b to that landmark's
// position on B, divided by sqrt(area of B). "Allowing the symmetric flip" also scores the
// pair's matches against the flipped labelling and keeps the better of the two for the pair.
#ifndef FUZZYGEO_CORE_EVAL_BENCHMARK_ERROR_H_
#define FUZZYGEO_CORE_EVAL_BENCHMARK_ERROR_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "absl/status/statusor.h"
#include "absl/strings/string_view.h"

namespace fuzzygeo {

// flip[k] = the landmark that k maps to under the category's intrinsic symmetry (k itself for
// self-symmetric landmarks), from gt/<category>.sym.info: a line of two ids is a left/right
// pair; a longer line is an orbit in cyclic order, which the flip reverses (a reflection);
// single ids and blank lines are fixed points. InvalidArgument names the line for bad ids.
absl::StatusOr<std::vector<int>> ParseSymmetryFlip(absl::string_view text, int num_landmarks,
                                                   absl::string_view name);
absl::StatusOr<std::vector<int>> ReadSymmetryFlip(const std::string& path, int num_landmarks);

struct MatchErrors {
  std::vector<double> plain;      // one per match, in units of sqrt(area of B)
  std::vector<double> symmetric;  // the same under the better of {identity, flip} for the pair
};

// dist_a(i, k): geodesic distance on A from match i's point to landmark k (m x L);
// dist_b(i, k): on B from match i's image to landmark k (m x L).
MatchErrors BenchmarkErrors(const Eigen::MatrixXd& dist_a, const Eigen::MatrixXd& dist_b,
                            double area_b, const std::vector<int>& flip);

// Fraction of errors at or below each threshold.
std::vector<double> FractionWithin(const std::vector<double>& errors,
                                   const std::vector<double>& thresholds);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_BENCHMARK_ERROR_H_
