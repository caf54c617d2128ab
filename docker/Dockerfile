# fuzzygeo container: build on debian:bookworm, run on debian:bookworm-slim with only the
# runtime libraries, as a non-root user, with the mesh store on a volume (or in PostgreSQL,
# --store postgresql://...). The image also runs the cluster's nginx router (fuzzygeo-router).
#
#   podman build --format docker --network host -f docker/Dockerfile -t fuzzygeo .
#   podman run --rm --network host -v fuzzygeo-store:/var/lib/fuzzygeo/store fuzzygeo
# Arguments after the image name replace the default ones (listen address, store).
FROM debian:bookworm AS build
ENV DEBIAN_FRONTEND=noninteractive
WORKDIR /src
COPY scripts/install-deps.sh scripts/install-deps.sh
RUN scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
# ccache in a build cache mount: rebuilding the image after a source change recompiles only
# what changed.
RUN --mount=type=cache,target=/root/.ccache \
    CCACHE_BASEDIR=/src cmake -S . -B /build -G Ninja -DCMAKE_BUILD_TYPE=Release \
 && CCACHE_BASEDIR=/src cmake --build /build -j2 --target fuzzygeo-server fuzzygeo \
 && strip /build/server/fuzzygeo-server /build/client/fuzzygeo

FROM debian:bookworm-slim
ENV DEBIAN_FRONTEND=noninteractive
RUN printf '#!/bin/sh\nexit 101\n' > /usr/sbin/policy-rc.d && chmod +x /usr/sbin/policy-rc.d \
 && apt-get update \
 && apt-get install -y --no-install-recommends \
      libabsl20220623 libcholmod3 libgrpc++1.51 libgrpc29 libprotobuf32 \
      libspdlog1.10 libfmt9 libssl3 libopenblas0-pthread libpq5 nginx-core \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /var/lib/fuzzygeo --shell /usr/sbin/nologin fuzzygeo \
 && mkdir -p /var/lib/fuzzygeo/store && chown -R fuzzygeo:fuzzygeo /var/lib/fuzzygeo
COPY --from=build /build/server/fuzzygeo-server /build/client/fuzzygeo /usr/local/bin/
# The same image is the cluster's router (docker/compose.cluster.yaml): nginx from Debian and
# the config template, started by fuzzygeo-router.
COPY docker/nginx.conf.template docker/render-router-conf.sh /usr/local/share/fuzzygeo/
COPY docker/router-entrypoint.sh /usr/local/bin/fuzzygeo-router
USER fuzzygeo
VOLUME /var/lib/fuzzygeo/store
EXPOSE 50051
# FUZZYGEO_HEALTH_PORT: set it when the server listens on another port.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD fuzzygeo --server "127.0.0.1:${FUZZYGEO_HEALTH_PORT:-50051}" --timeout 4 health
ENTRYPOINT ["fuzzygeo-server"]
CMD ["--listen", "0.0.0.0:50051", "--store", "/var/lib/fuzzygeo/store"]
