#!/usr/bin/env bash
# The README's test command: installs what is missing, builds, and runs every test (ctest).
# CI (.ci/run) calls exactly this. Tests that need the SHREC'07 data read it from
# $FUZZYGEO_DATA (default ../shared/data); with CI=true a missing data folder is a failure.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
ctest --test-dir "${BUILD_DIR:-build}" -j 2 --output-on-failure
