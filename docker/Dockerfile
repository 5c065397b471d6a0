# rotsync's container image: rotsyncd, with the rotsync CLI (its health
# check) and rotsync-load.
#
#   docker build -f docker/Dockerfile -t rotsync .        (from the checkout)
#   podman build --format docker -f docker/Dockerfile -t rotsync .
#
# Stage 1 builds on debian:bookworm with the packages ./scripts/deps installs
# and runs every test (./scripts/test, the README's command); the image is
# only produced if they pass. Stage 2 has the runtime libraries only and
# runs rotsyncd as an unprivileged user.

FROM debian:bookworm AS build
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
# package lists change, not for every source change.
COPY scripts/deps scripts/deps
COPY package.json package-lock.json ./
COPY client/node/package.json client/node/package-lock.json client/node/
RUN ./scripts/deps
COPY . .
# The README's test command, without its container check (that check is
# what runs this build): builds, then runs every test (servers on
# 127.0.0.1 inside the build); the image exists only if they pass.
RUN ROTSYNC_BUILD_DIR=/build ./scripts/test --no-container

FROM debian:bookworm
ENV DEBIAN_FRONTEND=noninteractive
# The shared libraries rotsyncd, rotsync and rotsync-load link (ldd), by
# their Debian 12 package names; their own dependencies come with them.
RUN apt-get update -q && apt-get install -y -q --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libabsl20220623 libspdlog1.10 libfmt9 \
      libprometheus-cpp-core1.0 libprometheus-cpp-pull1.0 libcivetweb1 \
    && rm -rf /var/lib/apt/lists/* /var/cache/apt/* /var/log/apt /var/log/dpkg.log
RUN useradd --system --uid 10001 --user-group --no-create-home \
      --home-dir /nonexistent --shell /usr/sbin/nologin rotsync
COPY --from=build /build/bin/rotsyncd /build/bin/rotsync /build/bin/rotsync-load /usr/local/bin/
USER rotsync:rotsync
# gRPC and Prometheus metrics (http://HOST:9464/metrics).
EXPOSE 50051 9464
# The gRPC health service, asked through the CLI: exit 0 only for SERVING
# (rotsyncd turns NOT_SERVING as it begins to shut down).
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 \
  CMD ["rotsync", "health", "--server", "127.0.0.1:50051"]
# Exec form: rotsyncd is PID 1 and receives SIGTERM itself (it drains its
# streams, then exits 0). Listening on 0.0.0.0 inside the container, by
# flag; replace CMD to pass other flags (rotsyncd --help).
ENTRYPOINT ["rotsyncd"]
CMD ["--listen", "0.0.0.0:50051", "--metrics-listen", "0.0.0.0:9464"]
