#!/bin/sh
# The breaking check must fail on a breaking change: a copy of proto/ with
# a field renumbered and another removed (not reserved) is checked against
# the released proto, as ctest buf_breaking checks the real one.
set -eu
buf=$1
proto=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp -r "$proto/." "$tmp/"
file=$tmp/rotsync/v1/rotsync.proto
sed -i 's/^  float x = 1;$/  float x = 9;/' "$file"
sed -i '/^  uint64 missed_ticks = 6;$/d' "$file"
grep -q '  float x = 9;' "$file" || { echo "renumbering did not apply" >&2; exit 1; }
cd "$tmp"
if out=$("$buf" breaking --against released/v1.0.0 2>&1); then
  echo "buf breaking accepted a renumbered and a removed field:" >&2
  echo "$out" >&2
  exit 1
fi
echo "$out" | grep -q 'name "x" on message "Quaternion"' || { echo "renumbering not reported: $out" >&2; exit 1; }
echo "$out" | grep -q 'name "missed_ticks"' || { echo "removal not reported: $out" >&2; exit 1; }
echo "breaking changes reported:"
echo "$out"
