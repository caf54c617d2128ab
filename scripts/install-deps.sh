#!/usr/bin/env bash
# Installs every Debian 12 package the build, the tests and the benchmarks need.
# Idempotent: does nothing (and needs no network) when everything is already installed.
# Usage (as root, or with sudo available): scripts/install-deps.sh [--fuzz]
#   --fuzz  also clang 14 with its libFuzzer and sanitizer runtimes and llvm-symbolizer, for
#           scripts/fuzz.sh (not needed by the build or the tests, so CI does not install it)
set -euo pipefail
export DEBIAN_FRONTEND=noninteractive
pkgs=(
  build-essential cmake ninja-build ccache pkg-config git
  libgrpc++-dev protobuf-compiler-grpc libprotobuf-dev protobuf-compiler
  # The official gRPC protos: reflection v1 and v1alpha, which the server serves itself.
  grpc-proto
  libeigen3-dev libopenmesh-dev libabsl-dev libspdlog-dev libfmt-dev
  libgtest-dev libgmock-dev libbenchmark-dev
  libspectra-dev libcli11-dev libsuitesparse-dev libtbb-dev libssl-dev nlohmann-json3-dev
  # openssl: the access tests make their certificates with it.
  openssl
  # Thread-safe OpenBLAS (the pthread build) for CHOLMOD: 2-3x faster multi-source solves
  # than the reference BLAS. (The serial build is not safe for concurrent callers.)
  libopenblas0-pthread
  # The viewer page (core/io/correspondence_page.h) inlines three.js from libjs-three; its test
  # renders the page in headless Chromium and reads the PNG screenshot with libpng.
  libjs-three chromium libpng-dev
  # The Python client (client/python) and its tests; the stubs come from protobuf-compiler-grpc.
  python3 python3-grpcio python3-protobuf python3-numpy python3-pytest
  # Scale-out (issue 14): libpq for the PostgreSQL mesh store; PostgreSQL and nginx (grpc_pass,
  # the consistent hash upstream) for the loopback cluster of the tests (scripts/cluster.sh).
  libpq-dev postgresql nginx-core
)
# Node for the test-only second-language client (tests/node); a node already on the PATH (e.g.
# from another repository) is used as it is rather than replaced.
command -v node >/dev/null || pkgs+=(nodejs)
command -v npm >/dev/null || pkgs+=(npm)
if [ "${1:-}" = "--fuzz" ]; then
  pkgs+=(clang-14 libclang-rt-14-dev llvm-14)
fi
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q 'install ok installed' || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#pkgs[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  SUDO=""
  if [ "$(id -u)" != 0 ]; then SUDO=sudo; fi
  $SUDO apt-get update -qq
  # The postgresql and nginx packages start system services on install (a cluster on port
  # 5432, a web server on port 80); the tests start their own on free ports, so keep those off.
  if [ ! -e /usr/sbin/policy-rc.d ]; then
    printf '#!/bin/sh\nexit 101\n' | $SUDO tee /usr/sbin/policy-rc.d >/dev/null
    $SUDO chmod +x /usr/sbin/policy-rc.d
    trap '$SUDO rm -f /usr/sbin/policy-rc.d' EXIT
  fi
  $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
# The Node test's two npm packages, at the versions of its package-lock.json (test only).
node_test="$(dirname "$0")/../tests/node"
if [ ! -d "$node_test/node_modules/@grpc/grpc-js" ]; then
  echo "install-deps: npm ci in tests/node"
  npm ci --prefix "$node_test" --no-audit --no-fund --loglevel=error
fi
