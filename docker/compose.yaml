# docker compose -f docker/compose.yaml up   (or podman-compose)
services:
  fuzzygeo:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: fuzzygeo
    ports:
      - "50051:50051"
    volumes:
      - fuzzygeo-store:/var/lib/fuzzygeo/store
    command: ["--listen", "0.0.0.0:50051", "--store", "/var/lib/fuzzygeo/store",
              "--cache-bytes", "2147483648", "--log-level", "info"]
    stop_grace_period: 15s
    restart: unless-stopped
volumes:
  fuzzygeo-store: {}
