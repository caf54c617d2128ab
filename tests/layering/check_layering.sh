#!/usr/bin/env bash
# Checks the include graph against the floors of core/CMakeLists.txt (see ARCHITECTURE.md).
# Usage: check_layering.sh REPO_ROOT. Prints every violation; exits 1 if there is one.
set -euo pipefail
cd "$1"
# Each folder of core/ and the folders of core/ it may include (besides itself).
declare -A allowed=(
  [util]=""
  [mesh]="util"
  [io]="util mesh"
  [spectral]="util mesh"
  [geodesic]="util mesh spectral"
  [features]="util mesh io spectral geodesic"
  [ic]="util mesh spectral geodesic"
  [search]="util mesh spectral geodesic ic"
  [pipeline]="util mesh io spectral geodesic features ic search"
  [eval]="util mesh io spectral geodesic features ic search pipeline"
)
bad=0
say() { echo "layering: $*"; bad=1; }
for dir in core/*/; do
  floor=$(basename "$dir")
  [[ -v allowed[$floor] ]] || { say "core/$floor is not a known floor (add it to this script and ARCHITECTURE.md)"; continue; }
  while IFS=: read -r file _ inc; do
    target=$(sed -E 's#.*"core/([a-z_]+)/.*#\1#' <<<"$inc")
    [[ "$target" == "$floor" || " ${allowed[$floor]} " == *" $target "* ]] ||
      say "$file includes core/$target/ (core/$floor may use only: ${allowed[$floor]:-nothing})"
  done < <(grep -rn '#include "core/' "$dir" || true)
  if grep -rnE '#include ["<](fuzzygeo/v1/|grpc|google/protobuf)' "$dir"; then
    say "core/$floor includes generated protobuf or gRPC code (core links neither)"
  fi
done
if grep -rn '#include "core/eval/' server/; then say "server/ includes evaluation code (core/eval)"; fi
if grep -rn --exclude-dir=layering '#include "bench/' core/ tests/ server/ client/; then say "bench/ code is included outside bench/"; fi
for f in server/*.cc server/*.h; do
  n=$(wc -l <"$f")
  ((n <= 500)) || say "$f has $n lines (the limit is about 500: split it by RPC group or job)"
done
((bad == 0)) && echo "layering: ok"
exit $bad
