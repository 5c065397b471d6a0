#!/usr/bin/env python3
"""Prints the bandwidth table of docs/BENCHMARKS.md from the JSON reports of
bench/load/run_bandwidth_benchmarks.sh: per case, frames per second per
subscriber, framed bytes per object update, kbit/s per subscriber, and the
ratio to PROTO at 60 Hz with the same objects turning (and retargeted, for
the retarget- cases).

    bench/load/summarize_bandwidth.py OUT
"""
import json
import pathlib
import sys

# Glenn Fiedler, "Snapshot Compression": 901 cubes at 60 Hz in under 0.25
# Mbit/s, as bytes per cube per tick.
GAFFER_BYTES_PER_OBJECT_TICK = 0.25e6 / 8 / 60 / 901


def main(out):
    rows = {}
    for path in sorted(pathlib.Path(out).glob("*.json")):
        rows[path.stem] = json.loads(path.read_text())
    print("| case | turning | frames/s per subscriber | bytes per object update "
          "| bytes per object per tick | kbit/s per subscriber | vs PROTO 60 Hz |")
    print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
    for name, r in rows.items():
        turning = r["turning_objects"] / max(1, r["objects"])
        prefix = "retarget-" if name.startswith("retarget-") else ""
        base = rows.get(prefix + "proto-t" + name.rsplit("-t", 1)[1])
        ratio = (base["kbit_per_s_per_subscriber"] / r["kbit_per_s_per_subscriber"]
                 if base and r["kbit_per_s_per_subscriber"] else 0)
        per_object_tick = (r["wire_bytes"] / max(1, r["subscribers"]) / r["duration_s"]
                           / r["tick_hz"] / max(1, r["objects"]))
        print(f"| {name} | {turning:.0%} | {r['frames_per_second_per_subscriber']['mean']:.1f} "
              f"| {r['wire_bytes_per_update']:.2f} | {per_object_tick:.3f} "
              f"| {r['kbit_per_s_per_subscriber']:.0f} | {ratio:.1f}x |")
    print(f"\nGaffer's snapshot compression: {GAFFER_BYTES_PER_OBJECT_TICK:.3f} bytes per "
          "object per tick (901 cubes, 60 Hz, < 0.25 Mbit/s).")


if __name__ == "__main__":
    main(sys.argv[1] if len(sys.argv) > 1 else "bench-bandwidth-out")
