# rotsyncd, a rotsync-load run against it, and optionally Prometheus.
#
#   docker compose -f docker/compose.yaml up -d rotsyncd      # the server
#   docker compose -f docker/compose.yaml --profile load up load
#   docker compose -f docker/compose.yaml --profile monitoring up -d
#
# (podman-compose takes the same commands.) The ports are published on
# 127.0.0.1 only; publish them on other addresses deliberately.
#
# Tokens are required. At first start the image generates a development key
# pair in the `rotsync-keys` volume (docker/README.md); mint a token with it:
#   docker compose -f docker/compose.yaml exec rotsyncd rotsync token mint \
#     --key /var/lib/rotsync/dev-backend.jwk --sub my-backend --role backend --ttl 1h
# For production, mount your own JWK Set at /var/lib/rotsync/keys.jwks.
name: rotsync

services:
  rotsyncd:
    image: localhost/rotsync:latest
    build:
      context: ..
      dockerfile: docker/Dockerfile
    # Inside the container rotsyncd listens on 0.0.0.0 (the image's CMD).
    ports:
      - "127.0.0.1:50051:50051"   # gRPC
      - "127.0.0.1:9464:9464"     # Prometheus metrics at /metrics
    # SIGTERM: health turns NOT_SERVING, streams end with UNAVAILABLE,
    # calls in flight finish, then exit 0 (within --shutdown-grace-ms).
    stop_signal: SIGTERM
    stop_grace_period: 15s
    ulimits:
      nofile: {soft: 65536, hard: 65536}   # one descriptor per connection
    restart: unless-stopped
    volumes:
      - rotsync-keys:/var/lib/rotsync   # the key set (and the development key)
    # The image's HEALTHCHECK (rotsync health) marks it healthy.

  # A bounded load run: 1 room, 1,000 objects (a quarter turning), 20
  # subscribers, 30 s; the report goes to stdout (and /tmp/load.json).
  load:
    image: localhost/rotsync:latest
    profiles: [load]
    # A backend token minted with the development key, then the run.
    entrypoint: ["/bin/sh", "-c"]
    command:
      - >-
        token=$$(rotsync token mint --key /var/lib/rotsync/dev-backend.jwk
        --sub compose-load --role backend --ttl 10m) || exit 1;
        export ROTSYNC_TOKEN="$$token"; exec rotsync-load
        --server=rotsyncd:50051 --metrics=rotsyncd:9464 --rooms=1 --objects=1000
        --turning=0.25 --subscribers=20 --duration=30 --json=/tmp/load.json
    volumes:
      - rotsync-keys:/var/lib/rotsync:ro
    depends_on:
      rotsyncd:
        condition: service_healthy
    restart: "no"

  prometheus:
    image: docker.io/prom/prometheus:latest
    profiles: [monitoring]
    volumes:
      - ./prometheus.yml:/etc/prometheus/prometheus.yml:ro
    ports:
      - "127.0.0.1:9090:9090"
    depends_on:
      - rotsyncd

volumes:
  rotsync-keys:
