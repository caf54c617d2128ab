#include "tests/test_data.h"

#include <sys/stat.h>

#include <cstdlib>
#include <cstring>

namespace fuzzygeo::testing {
namespace {
bool IsDir(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0 && S_ISDIR(st.st_mode);
}
}  // namespace

std::string DataRoot() {
  const char* env = std::getenv("FUZZYGEO_DATA");
  return (env != nullptr && *env != '\0') ? std::string(env) : std::string(FUZZYGEO_DEFAULT_DATA_DIR);
}

std::string Shrec07Dir() { return DataRoot() + "/shrec07"; }

bool Shrec07Available() {
  return IsDir(Shrec07Dir() + "/meshes") && IsDir(Shrec07Dir() + "/gt");
}

bool InCi() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && (std::strcmp(ci, "true") == 0 || std::strcmp(ci, "1") == 0);
}

}  // namespace fuzzygeo::testing
