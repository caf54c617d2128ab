#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test (ctest).
# CI (.ci/run) calls exactly this. Tests that need the SHREC'07 data read it from
# $FUZZYGEO_DATA (default ../shared/data); with CI=true a missing data folder is a failure.
#
# Twice: the Release build in ./build, then the unit and integration tests again built with
# AddressSanitizer, LeakSanitizer and UndefinedBehaviorSanitizer (GCC, -O2 -g1, no benchmarks)
# in ./build-asan, where any finding fails the test that triggered it. Both builds use ccache,
# so a CI run with a warm cache mostly runs tests. FUZZYGEO_SKIP_ASAN=1 skips the second pass
# (for a quick local run; CI never sets it).
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir "${BUILD_DIR:-build}" -j 2 --output-on-failure
if [ "${FUZZYGEO_SKIP_ASAN:-0}" = 1 ]; then
  echo "test.sh: FUZZYGEO_SKIP_ASAN=1: sanitizer build skipped"
  exit 0
fi
# halt_on_error/-fno-sanitize-recover: the first finding ends the process with an error, so
# the test fails; the server processes the integration tests start inherit these options.
export ASAN_OPTIONS=detect_leaks=1:strict_init_order=1
export UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1
export LSAN_OPTIONS=suppressions="$PWD/tests/sanitizers/lsan.supp":print_suppressions=0
BUILD_DIR=build-asan BUILD_TYPE=RelWithDebInfo scripts/build.sh -DFUZZYGEO_SANITIZE=ON \
  -DFUZZYGEO_BUILD_BENCH=OFF -DCMAKE_CXX_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG" \
  -DCMAKE_C_FLAGS_RELWITHDEBINFO="-O2 -g1 -DNDEBUG"
# Sanitized code runs 2-5x slower: tests/CMakeLists.txt gives each test 1800 s instead of 600.
ctest --test-dir build-asan -j 2 --output-on-failure
