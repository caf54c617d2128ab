# The fuzzygeo cluster: PostgreSQL (the shared mesh store, on a volume), three replicas of
# fuzzygeo-server, and nginx routing each mesh's calls to one replica (consistent hash on the
# x-fuzzygeo-mesh metadata key; docker/nginx.conf.template). The same topology as the loopback
# cluster of scripts/cluster.sh.
#
#   podman build --format docker --network host -f docker/Dockerfile -t fuzzygeo .
#   podman build --format docker --network host -f docker/postgres.Dockerfile -t fuzzygeo-postgres .
#   podman-compose -f docker/compose.cluster.yaml up -d      (or: docker compose ... up -d)
#   fuzzygeo --server 127.0.0.1:50070 health
#   podman-compose -f docker/compose.cluster.yaml down
#
# Host networking, every service on its own loopback port (router 50070, replicas 50071-50073,
# PostgreSQL 55432): the build machines this was made on have no working container DNS, and a
# host-network file runs the same under podman and docker. To expose the router, change its
# listen address; keep PostgreSQL and the replicas on loopback (they trust local callers).
x-replica: &replica
  image: localhost/fuzzygeo
  network_mode: host
  depends_on:
    postgres:
      condition: service_healthy
  stop_grace_period: 15s
  restart: unless-stopped

services:
  postgres:
    image: localhost/fuzzygeo-postgres
    network_mode: host
    environment:
      PGPORT: "55432"
    volumes:
      - fuzzygeo-postgres:/var/lib/postgresql/fuzzygeo
    healthcheck:
      test: ["CMD", "pg_isready", "-h", "127.0.0.1", "-p", "55432", "-U", "fuzzygeo", "-d", "fuzzygeo"]
      interval: 5s
      timeout: 3s
      retries: 10
    stop_grace_period: 30s
    restart: unless-stopped

  replica1:
    <<: *replica
    environment:
      FUZZYGEO_HEALTH_PORT: "50071"
    command: ["--listen", "127.0.0.1:50071", "--store",
              "postgresql://fuzzygeo@127.0.0.1:55432/fuzzygeo", "--cache-bytes", "1073741824"]
  replica2:
    <<: *replica
    environment:
      FUZZYGEO_HEALTH_PORT: "50072"
    command: ["--listen", "127.0.0.1:50072", "--store",
              "postgresql://fuzzygeo@127.0.0.1:55432/fuzzygeo", "--cache-bytes", "1073741824"]
  replica3:
    <<: *replica
    environment:
      FUZZYGEO_HEALTH_PORT: "50073"
    command: ["--listen", "127.0.0.1:50073", "--store",
              "postgresql://fuzzygeo@127.0.0.1:55432/fuzzygeo", "--cache-bytes", "1073741824"]

  router:
    image: localhost/fuzzygeo
    network_mode: host
    entrypoint: ["/usr/local/bin/fuzzygeo-router"]
    command: ["127.0.0.1:50070", "127.0.0.1:50071", "127.0.0.1:50072", "127.0.0.1:50073"]
    environment:
      FUZZYGEO_HEALTH_PORT: "50070"  # the image's health check, through the router
    depends_on:
      - replica1
      - replica2
      - replica3
    restart: unless-stopped

volumes:
  fuzzygeo-postgres: {}
