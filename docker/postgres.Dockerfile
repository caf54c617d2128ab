# PostgreSQL 15 from Debian for docker/compose.cluster.yaml (no registry needed: only the
# local debian:bookworm-slim base of ../shared/tools/container-base.sh and Debian's packages).
#   podman build --format docker --network host -f docker/postgres.Dockerfile -t fuzzygeo-postgres .
FROM debian:bookworm-slim
ENV DEBIAN_FRONTEND=noninteractive
RUN printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d \
 && apt-get update \
 && apt-get install -y --no-install-recommends postgresql-15 \
 && rm -rf /var/lib/apt/lists/* \
 && mkdir -p /var/lib/postgresql/fuzzygeo && chown postgres:postgres /var/lib/postgresql/fuzzygeo \
 && chmod 700 /var/lib/postgresql/fuzzygeo
COPY docker/postgres-entrypoint.sh /usr/local/bin/fuzzygeo-postgres
USER postgres
VOLUME /var/lib/postgresql/fuzzygeo
EXPOSE 5432
HEALTHCHECK --interval=5s --timeout=3s --start-period=10s --retries=5 \
  CMD pg_isready -h 127.0.0.1 -p "${PGPORT:-5432}" -U fuzzygeo -d fuzzygeo
ENTRYPOINT ["/usr/local/bin/fuzzygeo-postgres"]
