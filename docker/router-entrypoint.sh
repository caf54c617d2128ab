#!/usr/bin/env bash
# The router container's entry point: renders docker/nginx.conf.template for the replicas given
# and runs nginx in the foreground.
# Usage: fuzzygeo-router LISTEN_HOST:PORT REPLICA_HOST:PORT...   ($FUZZYGEO_BALANCE: hash or
# round-robin, default hash)
set -euo pipefail
listen=$1
shift
prefix=${FUZZYGEO_ROUTER_PREFIX:-/tmp/fuzzygeo-router}
mkdir -p "$prefix"
/usr/local/share/fuzzygeo/render-router-conf.sh --template /usr/local/share/fuzzygeo/nginx.conf.template \
  --listen "$listen" --prefix "$prefix" --balance "${FUZZYGEO_BALANCE:-hash}" "$@" >"$prefix/nginx.conf"
exec nginx -e "$prefix/error.log" -c "$prefix/nginx.conf" -p "$prefix" -g 'daemon off;'
