#!/usr/bin/env python3
"""The tables of bench/load/run_trust_benchmarks.sh, from the JSON reports it
kept in OUT: medians over the rounds (with the rounds' spread), printed as
Markdown; the medians also go to OUT/summary.json.

    bench/load/summarize_trust.py OUT
"""
import glob
import json
import os
import re
import statistics
import sys


def load(path):
    try:
        with open(path) as f:
            return json.load(f)
    except (OSError, ValueError):
        return None


def rounds(out, stem):
    """The reports OUT/STEM-<round>.json, in round order."""
    found = []
    for path in glob.glob(os.path.join(out, glob.escape(stem) + "-*.json")):
        m = re.fullmatch(re.escape(stem) + r"-(\d+)\.json", os.path.basename(path))
        if m:
            r = load(path)
            if r is not None:
                found.append((int(m.group(1)), r))
    return [r for _, r in sorted(found, key=lambda x: x[0])]


def med(values):
    values = [v for v in values if v is not None]
    return statistics.median(values) if values else None


def spread(values):
    values = [v for v in values if v is not None]
    return (min(values), max(values)) if values else (None, None)


def fmt(v, f="{:,.0f}"):
    return "-" if v is None else f.format(v)


def cell(values, f="{:,.0f}"):
    """median (min-max) of the rounds."""
    m = med(values)
    lo, hi = spread(values)
    if m is None:
        return "-"
    if len([v for v in values if v is not None]) < 2:
        return fmt(m, f)
    return f"{fmt(m, f)} ({fmt(lo, f)}-{fmt(hi, f)})"


def errors(r):
    return sum((r.get("errors") or {}).values())


def cpu(r, key):
    return (r.get("cpu") or {}).get(key)


def part_a(out, summary):
    configs = ["plain", "token-warm", "token-cold", "tls-token"]
    rows = []
    for c in configs:
        thr = rounds(out, f"a-{c}-throughput")
        lat = rounds(out, f"a-{c}-latency")
        if not thr and not lat:
            continue
        # Calls that completed OK during the measured time: a saturated
        # open loop is behind its schedule, so pushes.sent (those due in the
        # window) says nothing here.
        done = [r["pushes"].get("set_targets_completed_in_window") for r in thr]
        rate = [n / r["duration_s"] if n is not None and r["duration_s"] else None
                for n, r in zip(done, thr)]
        us_per_call = [cpu(r, "server_s") * 1e6 / n
                       if cpu(r, "server_s") is not None and n else None
                       for n, r in zip(done, thr)]
        harness = [cpu(r, "client_s") / r["duration_s"] if cpu(r, "client_s") is not None
                   else None for r in thr]
        p99 = [r["push_to_visible_ms"]["p99"] if r["push_to_visible_ms"]["count"] else None
               for r in lat]
        p50 = [r["push_to_visible_ms"]["p50"] if r["push_to_visible_ms"]["count"] else None
               for r in lat]
        errs = sum(errors(r) for r in thr + lat)
        summary["a"][c] = {"setTarget_per_s": med(rate), "server_cpu_us_per_setTarget": med(us_per_call),
                           "harness_cores": med(harness), "push_to_visible_p50_ms": med(p50),
                           "push_to_visible_p99_ms": med(p99), "errors": errs,
                           "rounds": max(len(thr), len(lat))}
        rows.append(f"| {c} | {cell(rate)} | {cell(us_per_call, '{:.1f}')} µs"
                    f" | {cell(harness, '{:.2f}')} | {cell(p50, '{:.2f}')} ms"
                    f" | {cell(p99, '{:.2f}')} ms | {errs} |")
    if rows:
        print("## a. SetTarget: throughput and push-to-visible\n")
        print("Median (min-max) of the rounds. Throughput: unary SetTarget calls completed per"
              " second, open loop far above capacity; server CPU per call from /proc."
              " Push-to-visible at a steady rate below saturation.\n")
        print("| config | SetTarget/s | server CPU per call | harness cores"
              " | push-to-visible p50 | p99 | errors |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        print("\n".join(rows))
        base = summary["a"].get("plain", {}).get("setTarget_per_s")
        if base:
            print()
            for c in configs[1:]:
                v = summary["a"].get(c, {}).get("setTarget_per_s")
                if v:
                    print(f"- {c}: {100 * (v / base - 1):+.1f}% SetTarget/s against plain")
        print()


def part_b(out, summary):
    rows = []
    for c in ["plain", "tls"]:
        rs = rounds(out, f"b-{c}")
        if not rs:
            continue
        ns = [cpu(r, "server_ns_per_object_update") for r in rs]
        ups = [r["object_updates_per_second"] for r in rs]
        fps = [r["frames_per_second_per_subscriber"]["mean"] for r in rs]
        fps_min = [r["frames_per_second_per_subscriber"]["min"] for r in rs]
        cores = [cpu(r, "server_s") / r["duration_s"] if cpu(r, "server_s") is not None
                 else None for r in rs]
        missed = [r.get("missed_ticks") for r in rs]
        errs = sum(errors(r) for r in rs)
        summary["b"][c] = {"server_ns_per_update": med(ns), "updates_per_s": med(ups),
                           "fps_mean": med(fps), "fps_min": med(fps_min),
                           "server_cores": med(cores), "missed_ticks": med(missed),
                           "errors": errs, "rounds": len(rs)}
        rows.append(f"| {c} | {cell(ns, '{:.1f}')} ns | {cell(ups)} | {cell(fps, '{:.2f}')}"
                    f" / {cell(fps_min, '{:.2f}')} | {cell(cores, '{:.2f}')}"
                    f" | {cell(missed)} | {errs} |")
    if rows:
        print("## b. Fan-out: server CPU per delivered update\n")
        print("1 room x 1,000 turning objects, 100 subscribers.\n")
        print("| config | server CPU per update | updates/s | frames/s per subscriber"
              " (mean / min) | server cores | missed ticks | errors |")
        print("|---|---:|---:|---:|---:|---:|---:|")
        print("\n".join(rows))
        p = summary["b"].get("plain", {}).get("server_ns_per_update")
        t = summary["b"].get("tls", {}).get("server_ns_per_update")
        if p and t:
            print(f"\n- TLS: {100 * (t / p - 1):+.1f}% server CPU per delivered update")
        print()


def metric_lines(out, rnd):
    path = os.path.join(out, f"c-metrics-{rnd}.txt")
    try:
        with open(path) as f:
            return [l for l in f.read().splitlines() if l and not l.startswith("#")]
    except OSError:
        return []


def part_c(out, summary):
    alone = rounds(out, "c-alone")
    flooded = rounds(out, "c-flooded")
    flooder = rounds(out, "c-flooder")
    if not alone and not flooded:
        return
    print("## c. Fairness: player-a alone, and with a flooder\n")
    print("rotsyncd's default per-client limits; player-a: 100 objects, 10 Sync subscribers"
          " pushing 500 targets/s; the flooder: another principal asking for far more targets"
          " and streams than its limits.\n")
    print("| player-a | frames/s per subscriber (mean / min) | gap p99"
          " | push-to-visible p50 | p99 | pushes seen | errors |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for name, rs in (("alone", alone), ("flooded", flooded)):
        if not rs:
            continue
        fps = [r["frames_per_second_per_subscriber"]["mean"] for r in rs]
        fps_min = [r["frames_per_second_per_subscriber"]["min"] for r in rs]
        gap = [r["gap_ms"]["p99"] for r in rs]
        p50 = [r["push_to_visible_ms"]["p50"] if r["push_to_visible_ms"]["count"] else None
               for r in rs]
        p99 = [r["push_to_visible_ms"]["p99"] if r["push_to_visible_ms"]["count"] else None
               for r in rs]
        seen = [100 * r["pushes"]["visible"] / r["pushes"]["sent"] if r["pushes"]["sent"]
                else None for r in rs]
        errs = sum(errors(r) for r in rs)
        summary["c"][name] = {"fps_mean": med(fps), "fps_min": med(fps_min),
                              "gap_p99_ms": med(gap), "push_to_visible_p50_ms": med(p50),
                              "push_to_visible_p99_ms": med(p99),
                              "pushes_seen_pct": med(seen), "errors": errs, "rounds": len(rs)}
        print(f"| {name} | {cell(fps, '{:.2f}')} / {cell(fps_min, '{:.2f}')}"
              f" | {cell(gap, '{:.1f}')} ms | {cell(p50, '{:.2f}')} ms"
              f" | {cell(p99, '{:.2f}')} ms | {cell(seen, '{:.1f}')}% | {errs} |")
    if flooder:
        sent = [r["pushes"]["sent"] / r["duration_s"] if r["duration_s"] else None
                for r in flooder]
        subs = [r["subscribers"] for r in flooder]
        errs = {}
        for r in flooder:
            for k, v in (r.get("errors") or {}).items():
                errs[k] = errs.get(k, 0) + v
        summary["c"]["flooder"] = {"targets_sent_per_s": med(sent), "subscribers_asked": med(subs),
                                   "errors": errs, "rounds": len(flooder)}
        print(f"\nFlooder (median of rounds): {fmt(med(sent))} targets/s written by the harness"
              f" (the server reads at most its --limit-targets-per-s), {fmt(med(subs))}"
              f" subscriber streams asked for; its errors over all rounds: {errs or 'none'}")
    lines = [l for rnd in range(1, 100) for l in metric_lines(out, rnd)]
    if lines:
        limited = {}
        for l in lines:
            m = re.match(r'rotsync_rate_limited_total\{limit="([^"]+)"\}\s+([0-9.e+]+)', l)
            if m:
                limited[m.group(1)] = limited.get(m.group(1), 0) + float(m.group(2))
        summary["c"]["server_rate_limited_total"] = limited
        print(f"\nServer: rotsync_rate_limited_total summed over the rounds: "
              f"{', '.join(f'{k} {v:,.0f}' for k, v in sorted(limited.items())) or 'none'}")
    print()


def main():
    out = sys.argv[1] if len(sys.argv) > 1 else "bench-trust-out"
    summary = {"a": {}, "b": {}, "c": {}}
    part_a(out, summary)
    part_b(out, summary)
    part_c(out, summary)
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=2)
        f.write("\n")


if __name__ == "__main__":
    main()
