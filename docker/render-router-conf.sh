#!/usr/bin/env bash
# Writes an nginx config for the fuzzygeo router from docker/nginx.conf.template.
# Usage: render-router-conf.sh --listen HOST:PORT --prefix DIR [--balance hash|round-robin]
#                              [--template FILE] [--fail-timeout S] REPLICA_HOST:PORT...
# Prints the config on stdout. Default balance: hash (all calls naming one mesh go to one
# replica).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
template=$here/nginx.conf.template
listen="" prefix="" balance=hash fail_timeout=2
while (($#)); do
  case "$1" in
    --listen) listen=$2; shift 2 ;;
    --prefix) prefix=$2; shift 2 ;;
    --balance) balance=$2; shift 2 ;;
    --template) template=$2; shift 2 ;;
    --fail-timeout) fail_timeout=$2; shift 2 ;;
    --) shift; break ;;
    -*) echo "render-router-conf: unknown option $1" >&2; exit 2 ;;
    *) break ;;
  esac
done
if [ -z "$listen" ] || [ -z "$prefix" ] || (($# == 0)); then
  echo "usage: $0 --listen HOST:PORT --prefix DIR [--balance hash|round-robin] REPLICA..." >&2
  exit 2
fi
case "$balance" in
  hash) balance_line='hash $fuzzygeo_route consistent;' ;;
  round-robin) balance_line='# round robin (the default of an upstream)' ;;
  *) echo "render-router-conf: --balance must be hash or round-robin, not '$balance'" >&2; exit 2 ;;
esac
servers=""
for r in "$@"; do
  servers+="server $r max_fails=1 fail_timeout=${fail_timeout}s;"$'\n    '
done
user_line=""
if [ "$(id -u)" = 0 ]; then user_line="user nobody nogroup;"; fi
while IFS= read -r line; do
  if [[ "$line" =~ ^[[:space:]]*# ]]; then printf '%s\n' "$line"; continue; fi
  line=${line//@PREFIX@/$prefix}
  line=${line//@LISTEN@/$listen}
  line=${line//@BALANCE@/$balance_line}
  line=${line//@SERVERS@/$servers}
  line=${line//@USER@/$user_line}
  printf '%s\n' "$line"
done <"$template"
