// Runs independent work items on a few threads (benchmark pairs, uploads); the first error
// stops handing out new items.
#ifndef FUZZYGEO_CORE_UTIL_PARALLEL_FOR_H_
#define FUZZYGEO_CORE_UTIL_PARALLEL_FOR_H_

#include <functional>

#include "absl/status/status.h"

namespace fuzzygeo {

// fn(i) for every i in [0, n) on min(jobs, n) threads (at least one); returns the first error.
absl::Status ParallelFor(int n, int jobs, const std::function<absl::Status(int)>& fn);

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_PARALLEL_FOR_H_
