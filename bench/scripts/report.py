#!/usr/bin/python3
"""The strategy comparison on this machine, in one command: measures, checks and plots.

    bench/scripts/report.py [--quick] [--build DIR] [--runs N] [--width W --height H --spp N]
                            [--max-ranks 4] [--skip PART,...]

Parts (each can be skipped with --skip):
  sweep    serial reference and OpenMP (serial strategy, 1 and 2 threads); every strategy at 1 and 2
           ranks, master_worker with every chunk policy at 2 ranks (at 1 rank with ss, fac2 and af,
           or all with --all-policies); every strategy (master_worker with fac2) at 3..--max-ranks
           ranks, oversubscribed on this 2-core machine and marked so.
           The first 2-rank run of each strategy records --trace (Gantt charts), a 1-rank and a 2-rank
           run record --costs (the cost map), when the pathtracer has those options.
  slowed   2 ranks, rank 1 slowed 3x (slowed_rank.py) at 256x192, 64 spp.
  micro    the microbenchmarks: scheduling overhead per chunk at 2 ranks (wq_overhead_bench) and the
           single-thread render rate (bench_pathtracer --benchmark_filter=Render).

Every render's checksum must equal the serial image's (the script stops otherwise). Times are the
render phase (--stats wall_s of the slowest rank), medians of --runs runs; before each run the script
waits (up to 3 minutes) until other users' processes use less than 0.25 cores, and a run during which
they used more is repeated (up to 2 times) and flagged noisy if that does not help.

Writes into bench/results/ (--quick: bench/results/quick/): sweep.json/.csv, slowed_rank.json/.csv,
overhead.json/.csv, render_bench.json, machine.json, tables.md and the PNG plots; traces, cost files
and the rendered image go to raw/ below it (not committed). The full report takes ~20 minutes on two
cores; --quick (tiny images, 1 run, no waiting for a quiet machine) well under one minute.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

import common
from common import (CHUNK_POLICIES, CORES, DEFAULT_CHUNK, RESULTS, STRATEGIES, chunk_spec, describe, find_build,
                    find_pathtracer, log, machine, measure_all, mpi_env, pathtracer_options, wait_for_quiet,
                    write_csv, write_json)
import slowed_rank

SWEEP_COLUMNS = ["label", "strategy", "chunk", "ranks", "threads", "oversubscribed", "median_s", "speedup",
                 "efficiency", "efficiency_per_rank", "chunks", "messages", "noisy", "runs_s"]


def label_of(strategy, policy):
    return strategy + (f"/{policy}" if policy else "")


# At one rank a chunk policy changes only how many messages rank 0 sends itself; these three span
# the range (one row per chunk, the default, the adaptive one). --all-policies measures all of them.
ONE_RANK_POLICIES = ["ss", DEFAULT_CHUNK, "af"]


def sweep_configs(ranks, all_policies=False):
    """(strategy, chunk policy name, --chunk argument) at a rank count: every chunk policy of
    master_worker at 2 to `cores` ranks (at 1 rank ONE_RANK_POLICIES, or all), its default beyond;
    wf gets equal weights."""
    configs = []
    for strategy in STRATEGIES:
        if strategy != "master_worker":
            configs.append((strategy, None, None))
        elif ranks <= CORES:
            policies = CHUNK_POLICIES if ranks > 1 or all_policies else ONE_RANK_POLICIES
            configs += [(strategy, c, chunk_spec(c, ranks)) for c in policies]
        else:
            configs.append((strategy, DEFAULT_CHUNK, DEFAULT_CHUNK))
    return configs


def run_sweep(exe, args, out, raw, features):
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
    prefetch = ["--prefetch", str(args.prefetch)] if args.prefetch is not None else []
    log(f"== sweep: {args.width}x{args.height} at {args.spp} spp, {args.runs} run(s) each, round-robin")
    # Configs 0..cores-1: the serial renderer on one thread pinned to each core; the fastest core's
    # median is the reference time, config 0's image the reference of every checksum. Then OpenMP.
    configs = [{"strategy": "serial", "threads": 1, "cpu": c} for c in range(CORES)]
    labels = [f"serial@cpu{c}" for c in range(CORES)]
    configs += [{"strategy": "serial", "threads": t} for t in range(2, CORES + 1)]
    labels += [f"openmp/{t}t" for t in range(2, CORES + 1)]
    first_run_extra = {0: {"output": raw / "image.png"}}
    traces, costs = {}, {}
    for ranks in range(1, args.max_ranks + 1):
        for strategy, policy, chunk in sweep_configs(ranks, args.all_policies or args.quick):
            label = label_of(strategy, policy)
            name = f"{label}_np{ranks}".replace("/", "_")
            extra = {}
            if "--trace" in features and ranks == min(2, args.max_ranks) and policy in (None, DEFAULT_CHUNK):
                extra["trace"] = traces[strategy] = raw / f"trace_{name}.json"
            if "--costs" in features and (ranks, strategy, policy) in ((1, "static_cyclic", None),
                                                                        (2, "master_worker", DEFAULT_CHUNK)):
                extra["costs"] = costs[ranks] = raw / f"costs_{name}.csv"
            if extra:
                first_run_extra[len(configs)] = extra
            configs.append({"strategy": strategy, "chunk": chunk, "ranks": ranks, "threads": 1, "extra": prefetch})
            labels.append(label)

    def progress(i, m):
        over = m.config.get("ranks", 1) > CORES
        log(f"   {describe(m.config):<40} {m.median_s:7.3f} s" + ("  (oversubscribed)" if over else "")
            + ("  NOISY" if m.noisy else ""))

    measurements = measure_all(exe, image, configs, args.runs, first_run_extra=first_run_extra, progress=progress)
    reference = measurements[0].runs[0].checksum
    pinned = measurements[:CORES]
    serial = min(pinned, key=lambda m: m.median_s)
    serial_s = serial.median_s
    openmp, rows = [], []
    for label, m in zip(labels, measurements):
        row = m.summary()
        ranks, threads = m.config.get("ranks"), m.config["threads"]
        workers = min(ranks or threads, CORES)
        row.update(label=label, ranks=ranks or 1, oversubscribed=(ranks or 1) > CORES, speedup=serial_s / m.median_s,
                   efficiency=serial_s / (m.median_s * workers),
                   efficiency_per_rank=serial_s / (m.median_s * (ranks or threads)))
        if m.config.get("cpu") is not None and m is not serial:
            continue  # the slower core's serial time is in serial_per_core_s
        (rows if ranks else openmp).append(row)
    data = {"image": image, "cores": CORES, "serial_s": serial_s, "serial_runs_s": [r.makespan_s for r in serial.runs],
            "serial_per_core_s": {str(m.config["cpu"]): m.median_s for m in pinned},
            "serial_noisy": serial.noisy, "checksum": reference, "openmp": openmp, "rows": rows,
            "traces": {k: str(v) for k, v in traces.items()}, "costs": {k: str(v) for k, v in costs.items()}}
    write_json(out / "sweep.json", data)
    write_csv(out / "sweep.csv", openmp + rows, SWEEP_COLUMNS)
    return data


def sweep_plots(data, out, raw):
    import plots
    size = " ".join(data["image"][1::2])
    w, h, spp = data["image"][1], data["image"][3], data["image"][5]
    title = f"{w}x{h} at {spp} spp, 1 thread per rank; serial {data['serial_s']:.2f} s"
    default = [r for r in data["rows"] if r["chunk"] in (None, DEFAULT_CHUNK)]
    plots.plot_scaling(default, data["openmp"], data["serial_s"], out / "time_vs_ranks.png",
                       out / "efficiency_vs_ranks.png", title)
    policies = [r for r in data["rows"] if r["ranks"] <= CORES]
    plots.plot_chunk_policies(policies, data["serial_s"], out / "chunk_policies.png", title)
    height = int(h)
    traces = data.get("traces", {})
    for strategy, path in traces.items():
        plots.plot_gantt(path, out / f"gantt_{strategy}.png", f"{strategy}, 2 ranks, {w}x{h} at {spp} spp", items=height)
    if traces:
        plots.plot_gantt_grid([(s, p) for s, p in traces.items()], out / "gantt_2ranks.png",
                              f"Every strategy at 2 ranks ({w}x{h} at {spp} spp)", items=height)
    costs = data.get("costs", {})
    image = raw / "image.png"
    for ranks, path in costs.items():
        name = "cost_map.png" if int(ranks) == 1 else f"cost_map_{ranks}ranks.png"
        what = "1 rank (static_cyclic)" if int(ranks) == 1 else f"{ranks} ranks (master_worker/{DEFAULT_CHUNK})"
        plots.plot_cost_map(path, out / name, f"Time per row, {w}x{h} at {spp} spp, {what}",
                            image_path=image if image.exists() else None)


def sweep_tables(data):
    serial_s = data["serial_s"]
    ranks = sorted({r["ranks"] for r in data["rows"]})
    per_core = ", ".join(f"core {c}: {t:.3f} s" for c, t in data.get("serial_per_core_s", {}).items())
    lines = [f"Serial {serial_s:.3f} s ({' '.join(data['image'])}, 1 thread, pinned, the faster core; {per_core}). "
             "Time in s (median), speedup, efficiency = serial / (time x min(P, cores)); * = oversubscribed, "
             "(n) = noisy.", "",
             "| configuration | " + " | ".join(f"P={p}{'*' if p > CORES else ''}" for p in ranks) + " |",
             "|---|" + "---:|" * len(ranks)]
    labels = []
    for r in data["rows"]:
        if r["label"] not in labels:
            labels.append(r["label"])
    for label in labels:
        cells = []
        for p in ranks:
            row = next((r for r in data["rows"] if r["label"] == label and r["ranks"] == p), None)
            cells.append("" if row is None else
                         f"{row['median_s']:.2f} / {row['speedup']:.2f}x / {row['efficiency']:.2f}" + (" (n)" if row["noisy"] else ""))
        lines.append(f"| {label} | " + " | ".join(cells) + " |")
    for row in data["openmp"]:
        what = "serial, 1 thread (the reference)" if row["threads"] == 1 else f"OpenMP, {row['threads']} threads"
        lines.append(f"| {what} | {row['median_s']:.2f} / "
                     f"{row['speedup']:.2f}x / {row['efficiency']:.2f} |" + " |" * (len(ranks) - 1))
    two = [r for r in data["rows"] if r["ranks"] == 2]
    if two:
        lines += ["", f"Render-phase speedup at 2 ranks (issue figure a): serial {serial_s:.3f} s", "",
                  "| strategy | 2 ranks, s | speedup | chunks | runs s |", "|---|---:|---:|---:|---|"]
        for r in two:
            lines.append(f"| {r['label']} | {r['median_s']:.3f}{' (noisy)' if r['noisy'] else ''} | {r['speedup']:.3f} | "
                         f"{r['chunks']} | {' '.join(f'{x:.3f}' for x in r['runs_s'])} |")
    return "\n".join(lines)


def run_micro(build, out, quick):
    """The two Google Benchmark programs; returns (overhead rows, render figure)."""
    overhead_exe = build / "bench" / "libwq" / "wq_overhead_bench"
    render_exe = build / "bench" / "pathtracer" / "bench_pathtracer"
    overhead_exe, render_exe = (common.snapshot(e, out / "raw" / "bin") if e.exists() else e
                                for e in (overhead_exe, render_exe))
    rows, render = [], None
    if overhead_exe.exists():
        log("== scheduling overhead per chunk, 2 ranks (wq_overhead_bench)")
        wait_for_quiet()
        cmd = ["mpirun", "-np", "2", "--oversubscribe", "--bind-to", "none", str(overhead_exe),
               f"--benchmark_out={out / 'overhead.json'}", "--benchmark_out_format=json"]
        if quick:
            cmd.append("--benchmark_filter=static_block|master_worker/fac2/prefetch:1")
        done = subprocess.run(cmd, env=mpi_env(1), capture_output=True, text=True, timeout=1800)
        if done.returncode != 0:
            sys.exit(f"failed: {' '.join(cmd)}\n{done.stderr}")
        for b in json.loads((out / "overhead.json").read_text())["benchmarks"]:
            rows.append({"name": b["name"], "us_per_chunk": b["us_per_chunk"], "chunks": b["chunks"],
                         "ms_per_run": b["real_time"] if b.get("time_unit") == "ms" else b["real_time"] * 1e3})
            log(f"   {b['name']:<50} {b['us_per_chunk']:8.2f} us/chunk  ({b['chunks']:.0f} chunks)")
        write_csv(out / "overhead.csv", rows, ["name", "us_per_chunk", "chunks", "ms_per_run"])
    else:
        log(f"   {overhead_exe} not built: skipping (ninja -C {build} wq_overhead_bench)")
    if render_exe.exists() and not quick:
        log("== single-thread render rate (bench_pathtracer --benchmark_filter=Render)")
        wait_for_quiet()
        cmd = [str(render_exe), "--benchmark_filter=BM_Render_256x192_64spp/packet/path", "--benchmark_repetitions=3",
               f"--benchmark_out={out / 'render_bench.json'}", "--benchmark_out_format=json"]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=1800, env=mpi_env(1))
        if done.returncode != 0:
            sys.exit(f"failed: {' '.join(cmd)}\n{done.stderr}")
        runs = [b for b in json.loads((out / "render_bench.json").read_text())["benchmarks"]
                if b.get("run_type") == "iteration"]
        seconds = sorted(b["real_time"] / 1e3 for b in runs)  # ms
        rates = sorted(b["samples_per_s"] for b in runs)
        render = {"name": runs[0]["run_name"], "median_s": seconds[len(seconds) // 2], "runs_s": seconds,
                  "median_samples_per_s": rates[len(rates) // 2], "smallpt_O3_s": 3.38, "smallpt_samples_per_s": 0.93e6}
        log(f"   {render['name']}: {render['median_s']:.3f} s, {render['median_samples_per_s'] / 1e6:.3f} M samples/s "
            f"(smallpt -O3: 3.38 s, 0.93 M samples/s)")
    return rows, render


def micro_tables(rows, render):
    lines = []
    if rows:
        lines += ["| benchmark (2 ranks, 20000 empty items) | us per chunk | chunks | ms per run |",
                  "|---|---:|---:|---:|"]
        lines += [f"| {r['name']} | {r['us_per_chunk']:.2f} | {r['chunks']:.0f} | {r['ms_per_run']:.1f} |" for r in rows]
    if render:
        lines += ["", "| render 256x192 at 64 spp, 1 thread | s | M samples/s |", "|---|---:|---:|",
                  f"| this renderer ({render['name']}, median of 3) | {render['median_s']:.3f} | "
                  f"{render['median_samples_per_s'] / 1e6:.3f} |",
                  "| smallpt -O3 (measured 2026-12-14; bench/scripts/renderer_speed.py runs it side by side) | 3.38 | 0.93 |"]
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--quick", action="store_true", help="smoke run: tiny images, 1 run, no waiting")
    parser.add_argument("--build", help="build folder (default: $WQ_BUILD_DIR, build/, ../build)")
    parser.add_argument("--runs", type=int, help="runs per configuration (default 3, --quick 1)")
    parser.add_argument("--width", type=int)
    parser.add_argument("--height", type=int)
    parser.add_argument("--spp", type=int)
    parser.add_argument("--max-ranks", type=int, default=4)
    parser.add_argument("--all-policies", action="store_true",
                        help="every chunk policy also at 1 rank (default there: ss, fac2, af; adds ~4 minutes)")
    parser.add_argument("--skip", default="", help="comma-separated parts to skip: sweep, slowed, micro")
    parser.add_argument("--out", help="results folder (default bench/results, --quick bench/results/quick)")
    parser.add_argument("--verbose", action="store_true", help="log every run")
    parser.add_argument("--prefetch", type=int, help="master_worker's --prefetch for every run (default: the pathtracer's)")
    parser.add_argument("--mpi-env", action="append", default=[], metavar="KEY=VALUE",
                        help="extra environment for every run, for what-if experiments (recorded in machine.json)")
    args = parser.parse_args()
    quick = args.quick
    args.runs = args.runs or (1 if quick else 3)
    args.width = args.width or (64 if quick else 512)
    args.height = args.height or (48 if quick else 384)
    args.spp = args.spp or (8 if quick else 64)
    skip = set(filter(None, args.skip.split(",")))
    common.EXTRA_ENV.update(dict(kv.split("=", 1) for kv in args.mpi_env))
    common.VERBOSE = args.verbose
    out = Path(args.out) if args.out else (RESULTS / "quick" if quick else RESULTS)
    raw = out / "raw"
    raw.mkdir(parents=True, exist_ok=True)
    if quick:  # a smoke run measures nothing worth waiting for
        common.MAX_WAIT_S = 0.0
        common.MAX_EXTRA_RUNS = 0
        common.SAMPLE_S = 0.05

    build = find_build(args.build)
    exe = common.snapshot(find_pathtracer(build), raw / "bin")
    help_text = pathtracer_options(exe)
    features = {o for o in ("--trace", "--costs") if o in help_text}
    missing = {"--trace", "--costs"} - features
    if missing:
        log(f"note: the pathtracer has no {' or '.join(sorted(missing))} yet: no Gantt charts / cost map")
    started = time.monotonic()
    info = machine()
    info["build"] = str(build)
    info["prefetch"] = args.prefetch
    info["load_at_start_cores"] = round(common.foreign_cores(), 2)
    write_json(out / "machine.json", info)
    log(f"machine: {info['cpu']}, {info['cores']} cores; {info['mpi']}; build {build}")

    info["core_speeds_start"] = common.core_speeds(exe, 1 if quick else 3)
    log(f"core speeds: {info['core_speeds_start']['relative_speed']} (capacity {info['core_speeds_start']['capacity_cores']} cores)")
    write_json(out / "machine.json", info)
    tables = [f"# Benchmark tables ({info['date']}, {info['cpu']}, {info['cores']} cores)", "",
              f"Core speeds at the start (serial 128x96 at 64 spp pinned to each core, relative to the fastest): "
              f"{info['core_speeds_start']['relative_speed']}, i.e. {info['core_speeds_start']['capacity_cores']} "
              "cores' worth of compute.", ""]
    if "sweep" not in skip:
        data = run_sweep(exe, args, out, raw, features)
        sweep_plots(data, out, raw)
        tables += ["## Strategy sweep", "", sweep_tables(data), ""]
    if "slowed" not in skip:
        w, h, spp = (64, 48, 8) if quick else (256, 192, 64)
        data, traces = slowed_rank.run(exe, w, h, spp, args.runs, 3.0, out, trace="--trace" in features, trace_dir=raw,
                                       prefetch=args.prefetch)
        slowed_rank.plots(data, traces, out)
        tables += [f"## Slowed rank ({w}x{h} at {spp} spp, 2 ranks, --slowdown 1=3)", "", slowed_rank.table(data), ""]
    if "micro" not in skip:
        rows, render = run_micro(build, out, quick)
        if render:
            write_json(out / "render_bench_summary.json", render)
        tables += ["## Microbenchmarks", "", micro_tables(rows, render), ""]
    info["core_speeds_end"] = common.core_speeds(exe, 1 if quick else 3)
    write_json(out / "machine.json", info)
    tables.append(f"Core speeds at the end: {info['core_speeds_end']['relative_speed']} "
                  f"({info['core_speeds_end']['capacity_cores']} cores' worth).")
    elapsed = time.monotonic() - started
    tables.append(f"Report took {elapsed / 60:.1f} min.")
    (out / "tables.md").write_text("\n".join(tables) + "\n")
    print("\n".join(tables))
    log(f"wrote {out} in {elapsed:.0f} s")


if __name__ == "__main__":
    main()
