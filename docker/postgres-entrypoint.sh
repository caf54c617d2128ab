#!/bin/sh
# The database container of docker/compose.cluster.yaml: PostgreSQL from Debian, as the
# postgres user. On first start (an empty volume) creates the cluster with the role and the
# database fuzzygeo; the replicas create their schema themselves.
# Environment: PGPORT (default 5432), PGLISTEN (default 127.0.0.1).
set -eu
data=/var/lib/postgresql/fuzzygeo
bin=$(ls -d /usr/lib/postgresql/*/bin | sort -V | tail -1)
if [ ! -s "$data/PG_VERSION" ]; then
  # trust: the compose file keeps the database on the host's loopback interface. A database
  # reachable from elsewhere needs passwords (scram-sha-256) and TLS; see the README.
  "$bin/initdb" -D "$data" -A trust -U fuzzygeo
  "$bin/pg_ctl" -D "$data" -w -o "-c listen_addresses='' -c unix_socket_directories=/tmp" start
  "$bin/createdb" -h /tmp -U fuzzygeo fuzzygeo
  "$bin/pg_ctl" -D "$data" -w stop
fi
exec "$bin/postgres" -D "$data" -p "${PGPORT:-5432}" -c listen_addresses="${PGLISTEN:-127.0.0.1}" \
  -c unix_socket_directories=/tmp
