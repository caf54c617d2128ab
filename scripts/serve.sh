#!/usr/bin/env bash
# The README's serve command: installs what is missing, builds, and starts the server on the
# embedded on-disk store ($FUZZYGEO_STORE, default ~/.local/share/fuzzygeo/store), listening on
# $FUZZYGEO_LISTEN (default 127.0.0.1:50051). Extra arguments go to fuzzygeo-server.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
if [ -x "$BUILD_DIR/server/fuzzygeo-server" ]; then
  store=${FUZZYGEO_STORE:-$HOME/.local/share/fuzzygeo/store}
  mkdir -p "$store"
  exec "$BUILD_DIR/server/fuzzygeo-server" --listen "${FUZZYGEO_LISTEN:-127.0.0.1:50051}" \
    --store "$store" "$@"
fi
echo "serve: the server is not part of this build yet; running the core demo instead" >&2
exec "$BUILD_DIR/bench/geodesic_bench" --quick
