#!/usr/bin/env bash
# Configures and builds fuzzygeo in ./build (Release, Ninja, ccache, 2 jobs).
# Extra arguments are passed to the CMake configure step, e.g. -DFUZZYGEO_SANITIZE=ON.
set -euo pipefail
cd "$(dirname "$0")/.."
export CCACHE_BASEDIR="$PWD"          # fresh clones in other folders still hit the cache
export CCACHE_NOHASHDIR=1
BUILD_DIR=${BUILD_DIR:-build}
cmake -S . -B "$BUILD_DIR" -G Ninja -DCMAKE_BUILD_TYPE=${BUILD_TYPE:-Release} "$@" >/dev/null
cmake --build "$BUILD_DIR" -j "${JOBS:-2}"
