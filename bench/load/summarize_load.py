#!/usr/bin/env python3
"""Prints the Markdown tables of docs/BENCHMARKS.md ("Load benchmarks") from
the JSON reports bench/load/run_load_benchmarks.sh wrote into OUT."""
import json
import os
import sys

TICK_HZ = 60.0


def load(out, name):
    path = os.path.join(out, name + ".json")
    if not os.path.exists(path):
        return None
    with open(path) as f:
        return json.load(f)


def ns_per_update(r):
    v = (r.get("cpu") or {}).get("server_ns_per_object_update")
    return f"{v:.1f} ns" if v is not None else "-"


def cores(r, key):
    v = (r.get("cpu") or {}).get(key)
    return f"{v / r['duration_s']:.2f}" if v is not None else "-"


def held(r):
    fps = r["frames_per_second_per_subscriber"]
    ok = (fps["min"] >= 0.95 * r["tick_hz"] and r["gap_ms"]["p99"] <= 2000 / r["tick_hz"]
          and not r["errors"])
    return "yes" if ok else "no"


def fanout_row(label, r):
    fps = r["frames_per_second_per_subscriber"]
    return (f"| {label} | {r['object_updates_per_second']:,.0f} | {fps['mean']:.2f} / {fps['min']:.2f}"
            f" | {r['gap_ms']['p99']:.1f} ms | {r['missed_ticks']} | {ns_per_update(r)}"
            f" | {cores(r, 'server_s')} | {cores(r, 'client_s')} | {held(r)} |")


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "bench-load-out"
    floor = load(out, "floor")
    if floor:
        writes = floor["frames"] / floor["duration_s"]
        per_write = floor["cpu"]["server_s"] / floor["frames"] * 1e6
        print(f"Write floor: {writes:,.0f} empty frames/s to {floor['subscribers']} streams, "
              f"server {per_write:.1f} us of CPU per write "
              f"({cores(floor, 'server_s')} core), harness {cores(floor, 'client_s')} core\n")
    print("| load | object updates/s | achieved Hz (mean / min) | gap p99 | missed ticks"
          " | server CPU per update | server cores | harness cores | objective held |")
    print("|---|---:|---:|---:|---:|---:|---:|---:|---|")
    for s in (10, 100, 400, 800):
        r = load(out, f"fanout-{s}")
        if r:
            print(fanout_row(f"1 room x 1,000, {s} subscribers", r))
    r = load(out, "rooms-100x100x10")
    if r:
        print(fanout_row("100 rooms x 100, 10 subscribers each", r))
    sweep = load(out, "bigroom-sweep")
    if sweep:
        print("\nBig room sweep (10 subscribers, all objects turning):\n")
        print("| objects | object updates/s | achieved Hz (mean / min) | gap p99 | missed ticks"
              " | server CPU per update | server cores | harness cores | objective held |")
        print("|---|---:|---:|---:|---:|---:|---:|---:|---|")
        for step in sweep["sweep"]["steps"]:
            rep = step["report"]
            print(fanout_row(f"{rep['objects']:,}", rep))
        print(f"\nLast load that held: {sweep['sweep'].get('last_held')}")
    print("\n| push mode | pushes sent | seen moving | push-to-visible p50 | p90 | p99 | max |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for mode in ("setTarget", "push", "sync"):
        r = load(out, f"latency-{mode}")
        if r:
            p = r["push_to_visible_ms"]
            print(f"| {mode} | {r['pushes']['sent']} | {r['pushes']['visible']} | {p['p50']:.2f} ms"
                  f" | {p['p90']:.2f} ms | {p['p99']:.2f} ms | {p['max']:.2f} ms |")
    for name, what, count_key in (("streams-10000", "stream", "subscribers"),
                                  ("objects-1000000", "object", "objects")):
        r = load(out, name)
        if r:
            m = r["server_memory"]
            n = r[count_key]
            per = (m["rss_bytes"] - m["rss_before_bytes"]) / n
            print(f"\n{name}: {n:,} {what}s, server resident {m['rss_before_bytes'] / 2**20:.1f}"
                  f" -> {m['rss_bytes'] / 2**20:.1f} MiB (peak {m['peak_rss_bytes'] / 2**20:.1f}):"
                  f" {per:,.0f} bytes per {what}; missed ticks {r['missed_ticks']};"
                  f" server {cores(r, 'server_s')} core, errors {r['errors'] or 'none'}")


if __name__ == "__main__":
    main()
