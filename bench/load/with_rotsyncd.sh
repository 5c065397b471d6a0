#!/usr/bin/env bash
# Starts build/bin/rotsyncd on 127.0.0.1 (free ports), runs the given command
# with ROTSYNC_SERVER, ROTSYNC_METRICS and ROTSYNC_PID set to the server's
# gRPC address, metrics address and process id, then stops the server with
# SIGTERM. SERVER_CPUS (a taskset list, e.g. 0) pins the server; extra
# server flags go in ROTSYNCD_FLAGS. Used by the load benchmarks
# (docs/BENCHMARKS.md); exits with the command's status.
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${ROTSYNC_BIN:-$root/build/bin}
ready=$(mktemp)
trap 'rm -f "$ready"' EXIT
pin=()
[[ -n ${SERVER_CPUS:-} ]] && pin=(taskset -c "$SERVER_CPUS")
# shellcheck disable=SC2086
"${pin[@]}" "$bin/rotsyncd" --listen 127.0.0.1:0 --metrics-listen 127.0.0.1:0 \
  --log-level warn ${ROTSYNCD_FLAGS:-} >"$ready" &
server=$!
for _ in $(seq 1 200); do
  grep -q '"event":"ready"' "$ready" 2>/dev/null && break
  kill -0 "$server" 2>/dev/null || { echo "rotsyncd exited before it was ready" >&2; exit 1; }
  sleep 0.05
done
line=$(grep '"event":"ready"' "$ready") || { echo "rotsyncd not ready after 10 s" >&2; kill "$server"; exit 1; }
export ROTSYNC_SERVER=$(sed -E 's/.*"listen":"([^"]+)".*/\1/' <<<"$line")
export ROTSYNC_METRICS=$(sed -E 's/.*"metrics_listen":"([^"]+)".*/\1/' <<<"$line")
export ROTSYNC_PID=$server
status=0
"$@" || status=$?
kill -TERM "$server"
wait "$server" || true
exit "$status"
