// The libFuzzer entry point of one harness: FUZZYGEO_FUZZ_ENTRY names the call into
// fuzz_targets.h (set per executable in CMakeLists.txt). A violated property aborts, so that
// libFuzzer keeps the input as a crash.
#include <cstdio>
#include <cstdlib>

#include "tests/fuzz/fuzz_targets.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const absl::string_view bytes(reinterpret_cast<const char*>(data), size);
  const absl::Status status = fuzzygeo::fuzz::FUZZYGEO_FUZZ_ENTRY;
  if (!status.ok()) {
    std::fprintf(stderr, "%s\n", status.ToString().c_str());
    std::abort();
  }
  return 0;
}
