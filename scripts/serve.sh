#!/usr/bin/env bash
# The README's serve command: installs what is missing, builds, and starts the server on the
# embedded on-disk store ($FUZZYGEO_STORE, default ~/.local/share/fuzzygeo/store), listening on
# $FUZZYGEO_LISTEN (default 127.0.0.1:50051). Extra arguments go to fuzzygeo-server. Fails,
# with an error on stderr, when the build has no server binary.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/install-deps.sh
scripts/build.sh
BUILD_DIR=${BUILD_DIR:-build}
server="$BUILD_DIR/server/fuzzygeo-server"
if [ ! -x "$server" ]; then
  echo "serve: no server binary at $server after the build (was $BUILD_DIR configured with" \
    "-DFUZZYGEO_BUILD_SERVICE=OFF?); nothing to serve" >&2
  exit 1
fi
store=${FUZZYGEO_STORE:-$HOME/.local/share/fuzzygeo/store}
mkdir -p "$store"
exec "$server" --listen "${FUZZYGEO_LISTEN:-127.0.0.1:50051}" --store "$store" "$@"
