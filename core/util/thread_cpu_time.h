// The calling thread's CPU time (CLOCK_THREAD_CPUTIME_ID): what a computation itself costs,
// without the time its thread waited for a core (a low priority, a busy machine).
#ifndef FUZZYGEO_CORE_UTIL_THREAD_CPU_TIME_H_
#define FUZZYGEO_CORE_UTIL_THREAD_CPU_TIME_H_

#include <time.h>

namespace fuzzygeo {

inline double ThreadCpuSeconds() {
  timespec t{};
  ::clock_gettime(CLOCK_THREAD_CPUTIME_ID, &t);
  return static_cast<double>(t.tv_sec) + 1e-9 * static_cast<double>(t.tv_nsec);
}

}  // namespace fuzzygeo

#endif  // FUZZYGEO_CORE_UTIL_THREAD_CPU_TIME_H_
