#!/usr/bin/env bash
# What trust costs and what the per-client limits protect: the benchmarks of
# docs/SECURITY.md's deployment choices, run in one session, each run
# against a fresh rotsyncd on 127.0.0.1 (bench/load/with_rotsyncd.sh), the
# configurations alternating within each round so that drift of the machine
# spreads over all of them; REPS rounds, medians reported.
#
#   bench/load/run_trust_benchmarks.sh [OUT] [PART...]     PART: a b c (default all)
#
#   a  SetTarget (unary): throughput (open loop far above what the machine
#      can do, --max-in-flight bounding the calls outstanding: what is sent
#      is what it can do) and push-to-visible p99 (1,000 pushes/s, below
#      saturation), each with
#        plain       plaintext, no authentication
#        token-warm  --auth-keys, one EdDSA token on every call (verified
#                    once, then from the cache)
#        token-cold  the same with --auth-cache-size 0: a signature check per
#                    call
#        tls-token   TLS (P-256 certificate) and tokens, warm cache
#   b  fan-out CPU per delivered update: 1 room x 1,000 turning objects, 100
#      subscribers, DURATION s (20 by default), plaintext and TLS (no tokens,
#      so that the difference is TLS's)
#   c  fairness: principal "player-a" (a game: 100 objects, 10 Sync
#      subscribers pushing 500 targets/s) alone, then with principal
#      "flooder" at the same time (PushTargets streams asking for FLOOD_RATE
#      targets/s, and FLOOD_STREAMS subscriber streams, beyond its limits),
#      on rotsyncd's DEFAULT per-client limits with --auth-keys: player-a's
#      frame rate and push-to-visible p99 both ways, and the server's
#      rate-limit counters. One setting differs from the defaults:
#      --limit-stream-throttle 10m (its maximum), so that the flooder's
#      PushTargets stream, held back to its 200,000 targets/s, stays open for
#      the whole run (by default the server ends a stream held back for 5 s
#      without a break, and the flood would stop there: a protection too,
#      but then player-a would be measured mostly without a flood). With
#      DURATION + WARMUP over about 9 minutes the flood ends early.
#
# The runs of a and b raise rotsyncd's per-client limits on purpose (they
# measure the cost of credentials, not the limits, and one principal makes
# every call): `raised` below. Part c keeps the default limits (but for the
# stream throttle, above): they are what it measures.
#
# Keys (rotsync token keygen/mint), tokens and certificates (openssl) are
# made at the start in OUT/creds. JSON reports are kept in OUT (one per run:
# a-<config>-<kind>-<round>.json, b-<config>-<round>.json,
# c-<alone|flooded>-<round>.json, c-flooder-<round>.json, and the server's
# rate-limit counters c-metrics-<round>.txt); the tables, from
# bench/load/summarize_trust.py, go to stdout and OUT/summary.md, the
# medians to OUT/summary.json.
#
# Environment: REPS (3), DURATION (20 s measured per run), WARMUP (2 s),
# THROUGHPUT_RATE (100000 targets/s asked), MAX_IN_FLIGHT (1000),
# LATENCY_RATE (1000), FLOOD_RATE (400000), FLOOD_STREAMS (1200),
# SERVER_CPUS (a taskset list for rotsyncd, as with_rotsyncd.sh),
# FLOODER_NICE (0; the flooder harness's nice value: on a machine this
# small, the flooder's own process, which spends a core making 400,000
# targets a second and dropping most of them in its own queue, competes for
# the CPU with rotsyncd and player-a's harness; in a deployment it runs on
# the attacker's machine. 19 gives it only what they leave idle, so that
# part c measures what the server does with the flood). Server and
# harnesses share the machine. With the defaults, about 35 minutes; a
# quick check that it all works:
#   REPS=1 DURATION=2 WARMUP=1 bench/load/run_trust_benchmarks.sh /tmp/trust
set -euo pipefail
root=$(cd "$(dirname "$0")/../.." && pwd)
bin=${ROTSYNC_BIN:-$root/build/bin}
with=("$root/bench/load/with_rotsyncd.sh")

# The second principal of part c, run inside with_rotsyncd.sh: see below.
if [[ ${1:-} == __fairness_round ]]; then
  shift
  exec_fairness_round=1
fi

REPS=${REPS:-3}
DURATION=${DURATION:-20}
WARMUP=${WARMUP:-2}
THROUGHPUT_RATE=${THROUGHPUT_RATE:-100000}
MAX_IN_FLIGHT=${MAX_IN_FLIGHT:-1000}
LATENCY_RATE=${LATENCY_RATE:-1000}
FLOOD_RATE=${FLOOD_RATE:-400000}
FLOOD_STREAMS=${FLOOD_STREAMS:-1200}
FLOODER_NICE=${FLOODER_NICE:-0}

# Player-a's load in part c, the same alone and flooded.
player_a=(--rooms 1 --objects 100 --subscribers 10 --latency-subscribers 10 --connections 2
          --push-mode sync --push-rate 500 --room-prefix player-a-)

if [[ -n ${exec_fairness_round:-} ]]; then
  # One round of part c, with ROTSYNC_SERVER, ROTSYNC_METRICS, ROTSYNC_PID
  # set by with_rotsyncd.sh: player-a alone, then the flooder starts, and
  # once its streams are up player-a runs again; the flooder is then
  # stopped (SIGINT: it ends its measured time, tears down and exits).
  out=$1 round=$2 creds=$3
  common=(--server "$ROTSYNC_SERVER" --metrics "$ROTSYNC_METRICS" --server-pid "$ROTSYNC_PID"
          --duration "$DURATION" --warmup "$WARMUP")
  "$bin/rotsync-load" "${common[@]}" "${player_a[@]}" --token-file "$creds/player-a.token" \
    --no-progress --json "$out/c-alone-$round.json" >"$out/c-alone-$round.txt" 2>&1 ||
    echo "c-alone-$round: rotsync-load exited $? (see $out/c-alone-$round.txt)" >&2
  # The flooder: its own principal, asking for far more than its limits.
  # It runs until it is stopped; its errors (streams and targets refused)
  # are the point, so its exit status is not checked.
  nice -n "$FLOODER_NICE" "$bin/rotsync-load" --server "$ROTSYNC_SERVER" --metrics "" \
    --duration 86400 --warmup 0 --token-file "$creds/flooder.token" \
    --rooms 1 --objects 1000 --subscribers "$FLOOD_STREAMS" --latency-subscribers 0 \
    --connections 8 --push-mode push --push-rate "$FLOOD_RATE" --room-prefix flooder- \
    --json "$out/c-flooder-$round.json" >"$out/c-flooder-$round.txt" 2>&1 &
  flooder=$!
  # Up once it prints its first progress line (after its streams opened).
  for _ in $(seq 1 600); do
    grep -q 'frames/s' "$out/c-flooder-$round.txt" 2>/dev/null && break
    kill -0 "$flooder" 2>/dev/null || break
    sleep 0.1
  done
  grep -q 'frames/s' "$out/c-flooder-$round.txt" ||
    { echo "c-flooder-$round did not start:" >&2; tail -5 "$out/c-flooder-$round.txt" >&2; }
  "$bin/rotsync-load" "${common[@]}" "${player_a[@]}" --token-file "$creds/player-a.token" \
    --no-progress --json "$out/c-flooded-$round.json" >"$out/c-flooded-$round.txt" 2>&1 ||
    echo "c-flooded-$round: rotsync-load exited $? (see $out/c-flooded-$round.txt)" >&2
  python3 - "$ROTSYNC_METRICS" "$out/c-metrics-$round.txt" <<'EOF' || true
import sys, urllib.request
text = urllib.request.urlopen(f"http://{sys.argv[1]}/metrics", timeout=5).read().decode()
keep = [l for l in text.splitlines()
        if l.startswith(("rotsync_rate_limited_total", "rotsync_auth_failures_total",
                         "rotsync_open_streams"))]
open(sys.argv[2], "w").write("\n".join(keep) + "\n")
EOF
  kill -INT "$flooder" 2>/dev/null || true
  wait "$flooder" || true
  exit 0
fi

out=${1:-bench-trust-out}
shift || true
only=("$@")
want() { [[ ${#only[@]} -eq 0 ]] || [[ " ${only[*]} " == *" $1 "* ]]; }
mkdir -p "$out"
out=$(cd "$out" && pwd)
creds="$out/creds"
rm -rf "$creds"
mkdir -m 700 "$creds"

# --- credentials, made once for the session ------------------------------------
"$bin/rotsync" token keygen --alg EdDSA --kid bench --private "$creds/bench.jwk" \
  --jwks "$creds/keys.jwks" >/dev/null
mint() {  # mint FILE SUB
  "$bin/rotsync" token mint --key "$creds/bench.jwk" --sub "$2" --role backend --all-rooms \
    --ttl 12h --iss rotsync-bench >"$creds/$1"
  chmod 600 "$creds/$1"
}
mint bench.token bench
mint player-a.token player-a
mint flooder.token flooder
(
  cd "$creds"
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -days 2 \
    -subj /CN=rotsync-bench-ca -keyout ca.key -out ca.pem \
    -addext basicConstraints=critical,CA:TRUE -addext keyUsage=critical,keyCertSign 2>/dev/null
  printf 'basicConstraints=CA:FALSE\nextendedKeyUsage=serverAuth\nsubjectAltName=DNS:localhost,IP:127.0.0.1\n' >server.ext
  openssl req -new -newkey ec -pkeyopt ec_paramgen_curve:P-256 -nodes -subj /CN=localhost \
    -keyout server.key -out server.csr 2>/dev/null
  openssl x509 -req -in server.csr -CA ca.pem -CAkey ca.key -CAcreateserial -days 2 \
    -extfile server.ext -out server.pem 2>/dev/null
)

# Per-client limits raised for parts a and b: one principal makes every
# call there, and these parts measure credentials, not limits.
raised=(--limit-rpcs-per-s 100000000 --limit-rpc-burst 100000000
        --limit-targets-per-s 100000000 --limit-target-burst 100000000
        --limit-updates-per-s 1000000000 --limit-update-burst 1000000000
        --limit-streams 100000 --limit-rooms 100000)
auth=(--auth-keys "$creds/keys.jwks")
tls_server=(--tls-cert "$creds/server.pem" --tls-key "$creds/server.key")

# One harness run against a fresh server: run NAME "SERVER FLAGS" HARNESS FLAGS...
run() {
  local name=$1 server_flags=$2
  shift 2
  echo "== $name" >&2
  ROTSYNCD_FLAGS="$server_flags" "${with[@]}" bash -c \
    '"$0" --server "$ROTSYNC_SERVER" --metrics "$ROTSYNC_METRICS" --server-pid "$ROTSYNC_PID" \
       --no-progress "$@"' "$bin/rotsync-load" "$@" --json "$out/$name.json" \
    >"$out/$name.txt" 2>&1 ||
    { echo "$name failed:" >&2; tail -5 "$out/$name.txt" >&2; }
}

# Server flags and harness credentials of part a's configurations.
a_server() {
  case $1 in
    plain) echo "${raised[*]}" ;;
    token-warm) echo "${raised[*]} ${auth[*]}" ;;
    token-cold) echo "${raised[*]} ${auth[*]} --auth-cache-size 0" ;;
    tls-token) echo "${raised[*]} ${auth[*]} ${tls_server[*]}" ;;
  esac
}
a_client() {
  case $1 in
    plain) ;;
    token-warm | token-cold) echo "--token-file $creds/bench.token" ;;
    tls-token) echo "--token-file $creds/bench.token --tls-ca $creds/ca.pem" ;;
  esac
}

times=(--duration "$DURATION" --warmup "$WARMUP")
for round in $(seq 1 "$REPS"); do
  if want a; then
    for config in plain token-warm token-cold tls-token; do
      # shellcheck disable=SC2046
      run "a-$config-throughput-$round" "$(a_server $config)" $(a_client $config) \
        --objects 1000 --subscribers 1 --latency-subscribers 1 --connections 4 \
        --push-mode setTarget --push-rate "$THROUGHPUT_RATE" --max-in-flight "$MAX_IN_FLIGHT" \
        "${times[@]}"
      # shellcheck disable=SC2046
      run "a-$config-latency-$round" "$(a_server $config)" $(a_client $config) \
        --objects 1000 --subscribers 10 --latency-subscribers 10 --connections 2 \
        --push-mode setTarget --push-rate "$LATENCY_RATE" "${times[@]}"
    done
  fi
  if want b; then
    for config in plain tls; do
      flags="${raised[*]}"
      client=()
      if [[ $config == tls ]]; then
        flags="$flags ${tls_server[*]}"
        client=(--tls-ca "$creds/ca.pem")
      fi
      # As run_load_benchmarks.sh's fan-out: all 1,000 objects keep turning
      # (one random target each at 0.05 rad/s, plus 1,000 pushes/s).
      run "b-$config-$round" "$flags" "${client[@]}" \
        --objects 1000 --subscribers 100 --connections 8 \
        --start-turning --speed 0.05 --push-rate 1000 "${times[@]}"
    done
  fi
  if want c; then
    echo "== c-$round (alone, then flooded)" >&2
    ROTSYNCD_FLAGS="${auth[*]} --limit-stream-throttle 10m" \
      "${with[@]}" "$0" __fairness_round "$out" "$round" "$creds" ||
      echo "c-$round failed" >&2
  fi
done

python3 "$root/bench/load/summarize_trust.py" "$out" | tee "$out/summary.md"
echo "reports in $out (medians: $out/summary.json)" >&2
