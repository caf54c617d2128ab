// Pieces of the correspondence benchmark (Kim, Lipman, Funkhouser 2011) shared by its scorers
// (core/eval/dense_benchmark.h): the category's symmetric flip of the landmarks, and the
// fraction of errors within thresholds.
#ifndef FUZZYGEO_CORE_EVAL_BENCHMARK_ERROR_H_
#define FUZZYGEO_CORE_EVAL_BENCHMARK_ERROR_H_

#include <string>
#include <vector>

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

// Fraction of errors at or below each threshold.
std::vector<double> FractionWithin(const std::vector<double>& errors,
                                   const std::vector<double>& thresholds);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_EVAL_BENCHMARK_ERROR_H_
