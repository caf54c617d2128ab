#!/usr/bin/env bash
# Runs docker/compose.cluster.yaml's services with plain `podman run` (the same images, ports,
# volume and commands), checks them through the router, and removes them again: health, two
# uploads, a ranking, a replica killed and the ranking again. For hosts whose podman-compose
# cannot run it: Debian 12's podman-compose 1.0.3 adds --net to network_mode: host services,
# which podman refuses ("cannot set multiple networks without bridge network mode").
# Usage (as root): scripts/container-cluster.sh [--keep]     --keep leaves the cluster running
set -euo pipefail
cd "$(dirname "$0")/.."
if [ -f ../shared/tools/container-base.sh ]; then bash ../shared/tools/container-base.sh >/dev/null; fi
podman build --format docker --network host -f docker/Dockerfile -t fuzzygeo .
podman build --format docker --network host -f docker/postgres.Dockerfile -t fuzzygeo-postgres .
store=postgresql://fuzzygeo@127.0.0.1:55432/fuzzygeo
names=(fg-postgres fg-replica1 fg-replica2 fg-replica3 fg-router)
podman rm -f "${names[@]}" >/dev/null 2>&1 || true
cleanup() {
  for n in "${names[@]}"; do podman logs "$n" 2>&1 | tail -3 | sed "s/^/$n: /"; done
  podman rm -f -t 15 "${names[@]}" >/dev/null 2>&1 || true
}
[ "${1:-}" = --keep ] || trap cleanup EXIT
podman run -d --name fg-postgres --network host -e PGPORT=55432 \
  -v fuzzygeo-postgres:/var/lib/postgresql/fuzzygeo localhost/fuzzygeo-postgres >/dev/null
for _ in $(seq 1 100); do podman healthcheck run fg-postgres >/dev/null 2>&1 && break; sleep 0.3; done
podman healthcheck run fg-postgres && echo "postgres: healthy"
for i in 1 2 3; do
  podman run -d --name "fg-replica$i" --network host -e "FUZZYGEO_HEALTH_PORT=5007$i" \
    localhost/fuzzygeo --listen "127.0.0.1:5007$i" --store "$store" --cache-bytes 1073741824 >/dev/null
done
podman run -d --name fg-router --network host -e FUZZYGEO_HEALTH_PORT=50070 \
  --entrypoint /usr/local/bin/fuzzygeo-router localhost/fuzzygeo \
  127.0.0.1:50070 127.0.0.1:50071 127.0.0.1:50072 127.0.0.1:50073 >/dev/null
cli() { podman exec fg-replica1 fuzzygeo --server 127.0.0.1:50070 "$@"; }
for _ in $(seq 1 100); do cli --timeout 2 health >/dev/null 2>&1 && break; sleep 0.3; done
for n in fg-replica1 fg-replica2 fg-replica3 fg-router; do
  podman healthcheck run "$n" >/dev/null && echo "$n: healthy"
done
podman exec fg-replica1 sh -c 'printf "OFF\n4 4 0\n0 0 0\n1 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n" > /tmp/t.off; printf "OFF\n4 4 0\n0 0 0\n2 0 0\n0 1 0\n0 0 1\n3 0 2 1\n3 0 1 3\n3 0 3 2\n3 1 2 3\n" > /tmp/u.off'
cli upload /tmp/t.off /tmp/u.off
for i in 1 2 3; do
  echo "replica $i lists $(podman exec fg-replica1 fuzzygeo --server 127.0.0.1:5007$i list | tail -1)"
done
cli --json rank /tmp/t.off /tmp/u.off --src-points 0,1,2,3 --dst-points 0,1,2,3 --top 2
podman kill fg-replica2 >/dev/null && echo "replica 2 killed"
cli --json rank /tmp/t.off /tmp/u.off --src-points 0,1,2,3 --dst-points 0,1,2,3 --top 2
cli list | tail -1
echo "container-cluster: OK"
