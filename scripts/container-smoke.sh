#!/usr/bin/env bash
# Builds the container image with podman, starts it, and runs the CLI inside it against the
# server: a health check, two uploads and a `rank` call. Uses the SHREC'07 data read-only from
# $FUZZYGEO_DATA (default ../shared/data) when present, else generated meshes.
# Usage (as root): scripts/container-smoke.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -f ../shared/tools/container-base.sh ]; then bash ../shared/tools/container-base.sh >/dev/null; fi
port=${SMOKE_PORT:-50061}
name=fuzzygeo-smoke
podman build --format docker --network host -f docker/Dockerfile -t fuzzygeo .
podman rm -f "$name" >/dev/null 2>&1 || true
data=${FUZZYGEO_DATA:-$(cd .. && pwd)/shared/data}
mount=()
if [ -d "$data/shrec07/meshes" ]; then mount=(-v "$data:/data:ro"); fi
podman run -d --name "$name" --network host -e FUZZYGEO_HEALTH_PORT="$port" "${mount[@]}" fuzzygeo \
  --listen "127.0.0.1:$port" --store /var/lib/fuzzygeo/store
trap 'podman logs "$name" 2>&1 | tail -20; podman rm -f "$name" >/dev/null' EXIT
cli() { podman exec "$name" fuzzygeo --server "127.0.0.1:$port" "$@"; }
for i in $(seq 1 50); do cli --timeout 2 health >/dev/null 2>&1 && break; sleep 0.2; done
cli health
# The image's HEALTHCHECK, run by hand (podman's timers need systemd, which this host lacks).
podman healthcheck run "$name" && echo "container healthcheck: healthy"
if [ ${#mount[@]} -gt 0 ]; then
  a=/data/shrec07/meshes/121.off; b=/data/shrec07/meshes/122.off
  pa=$(awk 'NR==3||NR==5||NR==7||NR==9||NR==11||NR==13||NR==15||NR==17 {print $1}' "$data/shrec07/gt/121.vts" | paste -sd,)
  pb=$(awk 'NR==3||NR==5||NR==7||NR==9||NR==11||NR==13||NR==15||NR==17 {print $1}' "$data/shrec07/gt/122.vts" | paste -sd,)
else
  echo "container-smoke: no SHREC'07 data; using generated meshes" >&2
  podman exec "$name" sh -c 'printf "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n" > /tmp/t.off'
  a=/tmp/t.off; b=/tmp/t.off; pa=0,1,2,3; pb=0,1,2,3
fi
cli upload "$a" "$b"
cli --json rank "$a" "$b" --src-points "$pa" --dst-points "$pb" --top 3
echo "container-smoke: OK"
