# rotsync's container image: rotsyncd, with the rotsync CLI (its health
# check) and rotsync-load.
#
#   docker build -f docker/Dockerfile -t rotsync .        (from the checkout)
#   podman build --format docker -f docker/Dockerfile -t rotsync .
#
# The programs come from one of two stages, chosen by the build argument
# ROTSYNC_PROGRAMS:
#   source (the default)  builds them on debian:bookworm with the packages
#                         `scripts/deps --build` installs;
#   host                  takes them from docker/host-bin/ in the context:
#                         docker/verify puts there the programs the host
#                         just built (on Debian 12 too) and tested, so CI
#                         does not compile the same tree twice.
# Neither runs the tests: ./scripts/test does, before docker/verify. The
# runtime stage has the runtime libraries only and runs rotsyncd as an
# unprivileged user, with tokens required (a development key pair is
# generated at first start when none is given: docker/entrypoint.sh).
ARG ROTSYNC_PROGRAMS=source

FROM debian:bookworm AS build-source
ENV DEBIAN_FRONTEND=noninteractive
# Certificates of a TLS-intercepting proxy between this build and npm, if
# any: *.crt files put in docker/extra-ca/ (docker/verify copies the
# host's there). Build stage only; npm reads the system bundle through
# NODE_EXTRA_CA_CERTS.
ENV NODE_EXTRA_CA_CERTS=/etc/ssl/certs/ca-certificates.crt
COPY docker/extra-ca/ /usr/local/share/ca-certificates/
# git: cmake's project(); everything else comes from scripts/deps.
RUN apt-get update -q && apt-get install -y -q --no-install-recommends \
      ca-certificates git && update-ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# The packages first, in a layer of their own: it is rebuilt only when the
# package list changes, not for every source change.
COPY scripts/deps scripts/deps
RUN ./scripts/deps --build
COPY . .
RUN ROTSYNC_BUILD_DIR=/build ./scripts/build -DROTSYNC_BUILD_TESTS=OFF \
      -DROTSYNC_BUILD_BENCHMARKS=OFF \
    && mkdir /programs && cp /build/bin/rotsyncd /build/bin/rotsync /build/bin/rotsync-load /programs/

FROM scratch AS build-host
COPY docker/host-bin/ /programs/

FROM build-${ROTSYNC_PROGRAMS} AS programs

FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
# The shared libraries rotsyncd, rotsync and rotsync-load link (ldd), by
# their Debian 12 package names; their own dependencies come with them.
RUN apt-get update -q && apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libabsl20220623 libspdlog1.10 libfmt9 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libcivetweb1 libssl3 \
    && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log
RUN useradd --system --uid 10001 --user-group --no-create-home \
      --home-dir /nonexistent --shell /usr/sbin/nologin rotsync \
    && install -d -o rotsync -g rotsync -m 0700 /var/lib/rotsync
COPY --from=programs /programs/ /usr/local/bin/
COPY docker/entrypoint.sh /usr/local/bin/rotsync-entrypoint
USER rotsync:rotsync
# Tokens are required: the key set rotsyncd verifies them with. Mount your
# own JWK Set here (or set ROTSYNC_AUTH_KEYS to another path); when the file
# is missing at start, the entrypoint generates a development key pair in
# /var/lib/rotsync (docker/README.md says how to mint tokens with it).
ENV ROTSYNC_AUTH_KEYS=/var/lib/rotsync/keys.jwks
VOLUME /var/lib/rotsync
# gRPC and Prometheus metrics (http://HOST:9464/metrics).
EXPOSE 50051 9464
# The gRPC health service, asked through the CLI: exit 0 only for SERVING
# (rotsyncd turns NOT_SERVING as it begins to shut down).
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD ["rotsync", "health", "--server", "127.0.0.1:50051"]
# Exec form, and the entrypoint execs rotsyncd: it is PID 1 and receives
# SIGTERM itself (it drains its streams, then exits 0). Listening on
# 0.0.0.0 inside the container, by flag (allowed because tokens are
# required); replace CMD to pass other flags (rotsyncd --help).
ENTRYPOINT ["rotsync-entrypoint"]
CMD ["--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9464"]
