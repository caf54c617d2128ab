// Where tests find the licensed SHREC'07 data (never copied into the repository).
#ifndef FUZZYGEO_TESTS_TEST_DATA_H_
#define FUZZYGEO_TESTS_TEST_DATA_H_

#include <string>

#include <gtest/gtest.h>

namespace fuzzygeo::testing {

// $FUZZYGEO_DATA if set, else the build's default (../shared/data beside the checkout).
std::string DataRoot();
// DataRoot() + "/shrec07", and whether it holds meshes/ and gt/.
std::string Shrec07Dir();
bool Shrec07Available();
// CI=true in the environment: missing data is then a failure, not a skip.
bool InCi();

}  // namespace fuzzygeo::testing

// Skips the test with a clear message when the data is absent, or fails when running in CI.
#define FUZZYGEO_REQUIRE_SHREC07()                                                       \
  do {                                                                                   \
    if (!::fuzzygeo::testing::Shrec07Available()) {                                      \
      if (::fuzzygeo::testing::InCi()) {                                                 \
        FAIL() << "SHREC'07 data not found at " << ::fuzzygeo::testing::Shrec07Dir()     \
               << " (CI=true: the data must be present; set FUZZYGEO_DATA)";             \
      } else {                                                                           \
        GTEST_SKIP() << "SHREC'07 data not found at " << ::fuzzygeo::testing::Shrec07Dir() \
                     << "; set FUZZYGEO_DATA to the folder holding shrec07/";            \
      }                                                                                  \
    }                                                                                    \
  } while (0)

#endif  // FUZZYGEO_TESTS_TEST_DATA_H_
