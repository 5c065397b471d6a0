#!/usr/bin/env bash
# The bandwidth table of docs/BENCHMARKS.md ("Bytes per player"): one room
# of OBJECTS objects (1,000), every object (or TURNING of them) turning for
# the whole run (--start-turning at a low speed, so none arrives), SUBS
# subscribers, once per encoding: PROTO, COMPACT at 0.3 and 0.06 degrees,
# COMPACT and PROTO at 20 frames a second (--frame-interval-ticks 3),
# SEGMENTS; then "retarget-" cases, where each turning object gets a new
# target about once a second, for PROTO, COMPACT and SEGMENTS. Each
# case starts a fresh rotsyncd on 127.0.0.1 (with_rotsyncd.sh); JSON reports
# go to OUT (default bench-bandwidth-out/), and
# bench/load/summarize_bandwidth.py OUT prints the table. About 5 minutes.
#   bench/load/run_bandwidth_benchmarks.sh [OUT]
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
out=${1:-bench-bandwidth-out}
mkdir -p "$out"
objects=${OBJECTS:-1000}
subs=${SUBS:-10}
duration=${DURATION:-10}
# The set-up creates every object with its own call; the streams' object
# updates exceed the anonymous principal's default budget at 10 x 1,000 x 60.
limits=(--limit-rpcs-per-s 1000000 --limit-rpc-burst 1000000
        --limit-targets-per-s 100000000 --limit-target-burst 100000000
        --limit-updates-per-s 1000000000 --limit-update-burst 1000000000)
run() {
  local name=$1; shift
  echo "== $name" >&2
  ROTSYNCD_FLAGS="${limits[*]}" "$root/bench/load/with_rotsyncd.sh" bash -c \
    '"$0" --server "$ROTSYNC_SERVER" --metrics "$ROTSYNC_METRICS" --server-pid "$ROTSYNC_PID" \
       --no-progress "$@"' "$root/build/bin/rotsync-load" \
    --objects "$objects" --subscribers "$subs" --latency-subscribers 1 \
    --duration "$duration" --warmup 2 \
    "$@" --json "$out/$name.json" >"$out/$name.txt" 2>&1 ||
    { echo "$name failed:" >&2; tail -5 "$out/$name.txt" >&2; }
}
# Steady: every turning object turns for the whole run, no new targets.
case_run() {
  local name=$1 turning=$2; shift 2
  run "$name" --turning "$turning" --start-turning --speed 0.05 --push-rate 0 "$@"
}
# Retargeted: each turning object gets a new random target about once a
# second (at 1 rad/s, so most are still turning when it comes).
retarget_run() {
  local name=$1 turning=$2; shift 2
  local rate
  rate=$(python3 -c "print(round($objects * $turning))")
  run "retarget-$name" --turning "$turning" --start-turning --speed 1 --push-rate "$rate" "$@"
}
for turning in 1.0 0.1; do
  t=${turning/./}
  case_run "proto-t$t" "$turning" --encoding proto
  case_run "compact-0.3-t$t" "$turning" --encoding compact
  case_run "compact-0.06-t$t" "$turning" --encoding compact --max-error-deg 0.06
  case_run "compact-0.3-20hz-t$t" "$turning" --encoding compact --frame-interval-ticks 3
  case_run "proto-20hz-t$t" "$turning" --encoding proto --frame-interval-ticks 3
  case_run "segments-0.3-t$t" "$turning" --encoding segments
  retarget_run "proto-t$t" "$turning" --encoding proto
  retarget_run "compact-0.3-t$t" "$turning" --encoding compact
  retarget_run "compact-0.3-20hz-t$t" "$turning" --encoding compact --frame-interval-ticks 3
  retarget_run "segments-0.3-t$t" "$turning" --encoding segments
  retarget_run "segments-0.06-t$t" "$turning" --encoding segments --max-error-deg 0.06
  retarget_run "segments-0.3-20hz-t$t" "$turning" --encoding segments --frame-interval-ticks 3
done
