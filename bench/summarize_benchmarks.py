#!/usr/bin/python3
"""Turns the JSON of rotsync_math_benchmark into the tables of
docs/BENCHMARKS.md (medians, ratios against the baseline of the same run).

  taskset -c 1 build/bin/rotsync_math_benchmark --benchmark_repetitions=5 \
      --benchmark_report_aggregates_only=true \
      --benchmark_out=bench.json --benchmark_out_format=json
  bench/summarize_benchmarks.py bench.json
"""
import json
import sys


def load(path):
    with open(path) as f:
        data = json.load(f)
    runs = {}
    for b in data["benchmarks"]:
        agg = b.get("aggregate_name", "")
        name = b.get("run_name", b["name"])
        if agg in ("", "median"):
            runs.setdefault(name, {})["median"] = b
        elif agg == "cv":
            runs.setdefault(name, {})["cv"] = b
    return data["context"], runs


def ns(run, counter="per_object"):
    return run["median"][counter] * 1e9


def cv(run, counter="per_object"):
    c = run.get("cv")
    return c[counter] * 100 if c and counter in c else float("nan")


def main():
    context, runs = load(sys.argv[1])
    print(f"host {context.get('host_name')}, {context.get('num_cpus')} CPUs "
          f"at {context.get('mhz_per_cpu')} MHz, {context.get('date')}")
    print()
    print("| objects | TurnSet::step() | glm::slerp step | double "
          "rotate_towards | TurnSet vs glm | TurnSet vs double | memory "
          "ceiling |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for n in (1000, 10000, 100000, 1000000):
        t = runs.get(f"BM_TurnSetStep/{n}")
        g = runs.get(f"BM_GlmSlerpStep/{n}")
        d = runs.get(f"BM_DoubleRotateTowards/{n}")
        c = runs.get(f"BM_StreamCeiling/{n}")
        if not (t and g and d):
            continue
        ceiling = f"{ns(c):.2f} ns" if c else "-"
        print(f"| {n:,} | {ns(t):.2f} ns (cv {cv(t):.1f}%) | "
              f"{ns(g):.1f} ns (cv {cv(g):.1f}%) | "
              f"{ns(d):.1f} ns (cv {cv(d):.1f}%) | "
              f"{ns(g) / ns(t):.1f}x faster | {ns(d) / ns(t):.1f}x faster | "
              f"{ceiling} |")
    print()
    print("| room | moving | per tick | per moving object | per room object "
          "| new turns per tick |")
    print("|---|---:|---:|---:|---:|---:|")
    for name, run in sorted(runs.items()):
        if not name.startswith("BM_Room/"):
            continue
        m = run["median"]
        per_tick_us = m["cpu_time"] * {"ns": 1e-3, "us": 1, "ms": 1e3}[
            m["time_unit"]]
        print(f"| {name} | {m['moving']:,.0f} | {per_tick_us:,.1f} us | "
              f"{ns(run, 'per_moving_object'):.2f} ns | "
              f"{ns(run, 'per_room_object'):.3f} ns | "
              f"{m['new_turns_per_tick']:.1f} |")
    print()
    print("| room (parts timed) | step | copy back | scan + erase | new turns |")
    print("|---|---:|---:|---:|---:|")
    for name, run in sorted(runs.items()):
        if not name.startswith("BM_RoomPhases/"):
            continue
        m = run["median"]
        print(f"| {name} | {m['step_ns']:.2f} ns | {m['copy_ns']:.2f} ns | "
              f"{m['erase_ns']:.2f} ns | {m['add_ns']:.2f} ns |")
    print()
    print("| accuracy | steps checked | TurnSet max error | TurnSet max norm "
          "error | glm baseline max error |")
    print("|---|---:|---:|---:|---:|")
    for name, run in sorted(runs.items()):
        if "Accuracy" not in name:
            continue
        m = run["median"]
        print(f"| {name} | {m['steps_checked']:,.0f} | "
              f"{m['max_err_rad']:.2e} rad | {m['max_norm_err']:.2e} | "
              f"{m['glm_max_err_rad']:.2e} rad |")


if __name__ == "__main__":
    main()
