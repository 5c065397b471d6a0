#!/usr/bin/env bash
# The load benchmarks of docs/BENCHMARKS.md ("Load benchmarks"): each starts
# a fresh rotsyncd on 127.0.0.1 (bench/load/with_rotsyncd.sh) and runs
# build/bin/rotsync-load against it; server and harness share the machine
# (no pinning). JSON reports go to OUT (default bench-load-out/), then
# bench/load/summarize_load.py OUT prints the tables. About 10 minutes.
#   bench/load/run_load_benchmarks.sh [OUT] [NAME...]   (NAME: floor fanout
#   rooms bigroom latency streams objects; default all)
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-bench-load-out}
shift || true
only=("$@")
mkdir -p "$out"
with=("$root/bench/load/with_rotsyncd.sh")
load="$root/build/bin/rotsync-load"

want() { [[ ${#only[@]} -eq 0 ]] || [[ " ${only[*]} " == *" $1 "* ]]; }

# One harness run against a fresh server: run NAME [server flags --] harness flags
run() {
  local name=$1; shift
  local server_flags=()
  if [[ " $* " == *" -- "* ]]; then
    while [[ $1 != -- ]]; do server_flags+=("$1"); shift; done
    shift
  fi
  echo "== $name" >&2
  ROTSYNCD_FLAGS="${server_flags[*]:-}" "${with[@]}" bash -c \
    '"$0" --server "$ROTSYNC_SERVER" --metrics "$ROTSYNC_METRICS" --server-pid "$ROTSYNC_PID" \
       --no-progress "$@"' "$load" "$@" --json "$out/$name.json" >"$out/$name.txt" 2>&1 ||
    { echo "$name failed:" >&2; tail -5 "$out/$name.txt" >&2; }
}

# rotsyncd limits every principal (docs/SECURITY.md, "Limits"). These runs
# carry no token, so the harness is the one anonymous principal, and gets
# the defaults every anonymous caller shares: 1,000 calls a second (burst
# 2,000), 200,000 targets a second (burst 200,000), 1,000,000 object
# updates a second written to its streams (burst 1,000,000), 100 open
# streams, 100 rooms. Each benchmark below that needs more starts rotsyncd with those
# limits raised on purpose (the arrays here), because it measures the tick
# engine and the fan-out, not the limits; run_trust_benchmarks.sh measures
# what the limits and the credentials cost and protect.
#   calls:   set-up creates every object with its own CreateObject call,
#            thousands within a second or two, and setTarget pushes are one
#            unary call each (1,000 a second here, on top of the set-up).
calls=(--limit-rpcs-per-s 1000000 --limit-rpc-burst 1000000)
#   streams: more than 1,000 subscriber streams, or exactly 1,000 (at the
#            limit, where any extra stream would be refused).
streams=(--limit-streams 100000)
#   rooms:   100 rooms is the default limit itself.
rooms=(--limit-rooms 100000)
#   targets: --start-turning sends one target per object at once, up to
#            200,000 (the burst) in the big-room sweep, with pushes on top.
targets=(--limit-targets-per-s 100000000 --limit-target-burst 100000000)
#   updates: the fan-out runs write millions of object updates a second to
#            the harness's streams (800 subscribers x 1,000 objects x 60 Hz
#            is 48 million).
updates=(--limit-updates-per-s 1000000000 --limit-update-burst 1000000000)

# All 1,000 objects keep turning through the run: one random target each
# at the start, at 0.05 rad/s (a 90-degree turn takes 31 s), plus the pushes.
turning=(--start-turning --speed 0.05 --push-rate 1000 --duration 10 --warmup 2)

if want floor; then
  # Baseline: gRPC's cost per write with nearly no bytes: 1,000 idle
  # streams, each sent an empty frame every 100 ms (10,000 writes/s).
  run floor --idle-frame-interval-ms 100 "${streams[@]}" "${updates[@]}" -- \
    --objects 10 --turning 0 --subscribers 1000 --connections 8 --push-rate 0 \
    --duration 10 --warmup 2
fi
if want fanout; then
  for s in 10 100 400 800; do
    run "fanout-$s" "${calls[@]}" "${updates[@]}" -- \
      --objects 1000 --subscribers "$s" --connections 8 "${turning[@]}"
  done
fi
if want rooms; then
  run rooms-100x100x10 --tick-threads 2 "${calls[@]}" "${streams[@]}" "${rooms[@]}" "${updates[@]}" -- \
    --rooms 100 --objects 100 --subscribers 10 --connections 8 "${turning[@]}"
fi
if want bigroom; then
  run bigroom-sweep --max-objects-per-room 1000000 "${calls[@]}" "${targets[@]}" "${updates[@]}" -- \
    --objects 12500 --subscribers 10 --connections 2 --latency-subscribers 1 \
    --start-turning --speed 0.05 --push-rate 1000 --duration 5 --warmup 2 \
    --sweep objects --sweep-factor 2 --sweep-max 200000
fi
if want latency; then
  for mode in setTarget push sync; do
    run "latency-$mode" "${calls[@]}" "${updates[@]}" -- --objects 1000 --subscribers 10 --connections 2 \
      --latency-subscribers 10 --push-rate 1000 --push-mode "$mode" --duration 10 --warmup 2
  done
fi
if want streams; then
  # 10,000 streams start within a second: over the call burst too.
  run streams-10000 "${calls[@]}" "${streams[@]}" "${updates[@]}" -- \
    --objects 10 --turning 0 --subscribers 10000 --connections 20 \
    --push-rate 0 --duration 5 --warmup 2
fi
if want objects; then
  run objects-1000000 --max-objects-per-room 1000000 "${calls[@]}" "${updates[@]}" -- \
    --objects 1000000 --turning 0 --subscribers 0 --push-rate 0 --duration 2 --warmup 0
fi
echo "reports in $out; tables: bench/load/summarize_load.py $out" >&2
