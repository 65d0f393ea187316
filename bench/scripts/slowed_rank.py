#!/usr/bin/python3
"""Heterogeneous ranks: 2 ranks, rank 1 slowed F times (--slowdown 1=F), every strategy and chunk policy.

    bench/scripts/slowed_rank.py [--build DIR] [--width 256 --height 192 --spp 64] [--runs 3] [--factor 3]

Each configuration's render-phase makespan (median of --runs) is compared with the ideal: the serial
time divided by the sum of the rank speeds, serial / (1 + 1/F) (for F = 3: serial x 3/4). A perfect
balancer reaches 1.00. static_block cannot: the slow rank's block alone takes F x its share of the
serial time, so with a share s of the cost it needs F s (1 + 1/F) = (F + 1) s x ideal (2.0 for F = 3 and
s = 1/2; less when the slow rank's rows are the cheaper ones).
Every image's checksum must equal the serial one. Prints a table and writes bench/results/slowed_rank.json,
slowed_rank.csv, slowed_rank.png (and, when the pathtracer has --trace, gantt_slowed.png).
"""

import argparse
import sys
from pathlib import Path

from common import (CHUNK_POLICIES, CORES, RAW, RESULTS, chunk_spec, describe, find_build, find_pathtracer, log,
                    measure_all, pathtracer_options, snapshot, write_csv, write_json)

COLUMNS = ["label", "strategy", "chunk", "median_s", "ideal_s", "relative_to_ideal", "target", "meets_target",
           "chunks", "messages", "noisy", "runs_s"]
# Targets of the issue: the dynamic strategies within 1.15x of ideal; static_block is expected ~1.5x.
TARGET = 1.15
TARGETED = {"work_stealing", "adaptive", "master_worker"}


def configs_of(factor):
    out = [("static_block", None), ("static_cyclic", None), ("random", None)]
    out += [("master_worker", chunk_spec(c, 2)) for c in CHUNK_POLICIES]
    # Weighted factoring told the speeds in advance (weights 1 : 1/F): what a perfectly informed static
    # weighting gets; the adaptive policies have to learn the same from their measurements.
    out.append(("master_worker", chunk_spec("wf", 2, [factor, 1])))
    out += [("work_stealing", None), ("adaptive", None)]
    return out


def run(exe, width, height, spp, runs, factor=3.0, out_dir=RESULTS, trace=False, trace_dir=RAW, prefetch=None):
    """Measures every configuration; returns (serial Measurement, rows)."""
    image = ["--width", str(width), "--height", str(height), "--spp", str(spp)]
    log(f"== slowed rank: {width}x{height} at {spp} spp, 2 ranks, rank 1 slowed {factor:g}x, {runs} run(s) each")
    slowdown = ["--slowdown", f"1={factor:g}"] + (["--prefetch", str(prefetch)] if prefetch is not None else [])
    # The serial reference on each core, pinned; the faster core's median is the reference time.
    configs = [{"strategy": "serial", "threads": 1, "cpu": c} for c in range(CORES)]
    labels = [f"serial@cpu{c}" for c in range(CORES)]
    traces, first_run_extra = [], {}
    for strategy, chunk in configs_of(factor):
        label = strategy + (f"/{chunk}" if chunk else "")
        if trace and (chunk is None or chunk in ("fac2", "af")):
            path = Path(trace_dir) / f"trace_slowed_{label.replace('/', '_')}.json"
            path.parent.mkdir(parents=True, exist_ok=True)
            first_run_extra[len(configs)] = {"trace": path}
            traces.append((label, path))
        configs.append({"strategy": strategy, "chunk": chunk, "ranks": 2, "threads": 1, "extra": slowdown})
        labels.append(label)
    measurements = measure_all(exe, image, configs, runs, first_run_extra=first_run_extra,
                               progress=lambda i, m: log(f"   {describe(m.config):<50} {m.median_s:7.3f} s"
                                                         + ("  NOISY" if m.noisy else "")))
    reference = measurements[0].runs[0].checksum
    serial = min(measurements[:CORES], key=lambda m: m.median_s)
    serial_s = serial.median_s
    ideal_s = serial_s / (1.0 + 1.0 / factor)
    log(f"   serial {serial_s:.3f} s, ideal for 2 ranks {ideal_s:.3f} s")
    rows = []
    for label, m in zip(labels[CORES:], measurements[CORES:]):
        strategy = m.config["strategy"]
        row = m.summary()
        row.update(label=label, ideal_s=ideal_s, relative_to_ideal=m.median_s / ideal_s,
                   target=TARGET if strategy in TARGETED else None)
        row["meets_target"] = None if row["target"] is None else row["relative_to_ideal"] <= TARGET
        row.pop("extra", None)
        rows.append(row)
    data = {"image": image, "factor": factor, "slow_rank": 1, "ranks": 2, "serial_s": serial_s,
            "serial_per_core_s": {str(m.config["cpu"]): m.median_s for m in measurements[:CORES]},
            "serial_runs_s": [r.makespan_s for r in serial.runs], "serial_noisy": serial.noisy,
            "ideal_s": ideal_s, "checksum": reference, "rows": rows}
    write_json(Path(out_dir) / "slowed_rank.json", data)
    write_csv(Path(out_dir) / "slowed_rank.csv", rows, COLUMNS)
    return data, traces


def table(data):
    """The markdown table of a run()."""
    lines = [f"| configuration | makespan s | x ideal | target |",
             "|---|---:|---:|---|"]
    for r in data["rows"]:
        target = "" if r["target"] is None else (f"<= {r['target']}: " + ("met" if r["meets_target"] else "**missed**"))
        if r["strategy"] == "static_block":
            target = "expected ~1.5"
        lines.append(f"| {r['label']} | {r['median_s']:.3f}{' (noisy)' if r['noisy'] else ''} | "
                     f"{r['relative_to_ideal']:.2f} | {target} |")
    lines.append(f"| *ideal: serial {data['serial_s']:.3f} s / (1 + 1/{data['factor']:g})* | {data['ideal_s']:.3f} | 1.00 | |")
    return "\n".join(lines)


def plots(data, traces, out_dir):
    import plots as p
    height = int(data["image"][data["image"].index("--height") + 1])
    p.plot_slowed(data["rows"], Path(out_dir) / "slowed_rank.png",
                  f"2 ranks, rank 1 slowed {data['factor']:g}x: makespan / ideal (ideal = serial x 3/4)", TARGET)
    if traces:
        p.plot_gantt_grid(traces, Path(out_dir) / "gantt_slowed.png",
                          f"2 ranks, rank 1 slowed {data['factor']:g}x ({' '.join(data['image'][1::2])})", items=height)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=192)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--factor", type=float, default=3.0)
    parser.add_argument("--out", default=str(RESULTS))
    parser.add_argument("--prefetch", type=int, help="master_worker's --prefetch (default: the pathtracer's)")
    args = parser.parse_args()
    exe = snapshot(find_pathtracer(find_build(args.build)), Path(args.out) / "raw" / "bin")
    has_trace = "--trace" in pathtracer_options(exe)
    data, traces = run(exe, args.width, args.height, args.spp, args.runs, args.factor, Path(args.out), trace=has_trace,
                       prefetch=args.prefetch)
    print(table(data))
    plots(data, traces, Path(args.out))
    missed = [r["label"] for r in data["rows"] if r["meets_target"] is False]
    if missed:
        print(f"missed the {TARGET}x target: {', '.join(missed)}", file=sys.stderr)


if __name__ == "__main__":
    main()
