#!/usr/bin/python3
"""MPI ranks against OpenMP threads on the same cores: is libwq as fast as the cores allow?

    bench/scripts/mpi_vs_openmp.py [--build DIR] [--width 512 --height 384 --spp 64] [--runs 5]

In one run, round-robin (so that the machine's drift spreads over all configurations): the serial
render (1 thread), OpenMP with 2 threads, and 2 MPI ranks x 1 thread for master_worker (the default
policy and ss), work_stealing, adaptive and static_cyclic. For each: the render phase's makespan
(--stats wall_s; median of --runs), its speedup over serial, that speedup as a fraction of OpenMP's
(target >= 0.95), the CPU time of the render phase summed over the ranks (--stats cpu_s: every thread
of every rank) against OpenMP's (target <= 1.1), and rank 0's coordinator CPU time as a share of the
makespan. Every checksum must equal the serial one. Writes bench/results/mpi_vs_openmp.json and prints
a markdown table.
"""

import argparse
from pathlib import Path

from common import RESULTS, describe, find_build, find_pathtracer, log, measure_all, snapshot, write_json

SPEEDUP_TARGET = 0.95
CPU_TARGET = 1.1


def configs():
    mpi = [("master_worker", None), ("master_worker", "ss"), ("work_stealing", None), ("adaptive", None),
           ("static_cyclic", None)]
    return ([{"strategy": "serial", "threads": 1}, {"strategy": "serial", "threads": 2}] +
            [{"strategy": s, "chunk": c, "ranks": 2, "threads": 1} for s, c in mpi])


def label(config):
    if config["strategy"] == "serial":
        return "serial" if config["threads"] == 1 else f"OpenMP {config['threads']} threads"
    return f"{config['strategy']}{'/' + config['chunk'] if config.get('chunk') else ' (default)' if config['strategy'] == 'master_worker' else ''} np2"


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--height", type=int, default=384)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--out", default=str(RESULTS))
    args = parser.parse_args()
    exe = snapshot(find_pathtracer(find_build(args.build)), Path(args.out) / "raw" / "bin")
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
    log(f"== MPI vs OpenMP: {' '.join(image)}, {args.runs} runs each, round-robin")
    measurements = measure_all(exe, image, configs(), args.runs,
                               progress=lambda i, m: log(f"   {describe(m.config):<40} {m.median_s:7.3f} s"))
    serial, openmp = measurements[0], measurements[1]
    serial_s = serial.median_s
    openmp_speedup = serial_s / openmp.median_s
    cpu = lambda run: sum(r.get("cpu_s", 0.0) for r in run.stats)
    openmp_cpu_s = openmp.median_of(cpu)
    rows = []
    for m in measurements:
        row = m.summary()
        speedup = serial_s / m.median_s
        cpu_s = m.median_of(cpu)
        coordinator = m.median_of(lambda run: run.stats[0].get("coordinator_cpu_s", 0.0) / max(run.makespan_s, 1e-9))
        row.update(label=label(m.config), speedup=speedup, of_openmp=speedup / openmp_speedup, cpu_s=cpu_s,
                   cpu_of_openmp=cpu_s / openmp_cpu_s, coordinator_share=coordinator)
        rows.append(row)
    write_json(Path(args.out) / "mpi_vs_openmp.json",
               {"image": image, "runs": args.runs, "serial_s": serial_s, "openmp_speedup": openmp_speedup,
                "openmp_cpu_s": openmp_cpu_s, "rows": rows})
    print(f"| configuration | render s | speedup | x OpenMP's speedup | CPU s | x OpenMP's CPU | coordinator CPU |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for r in rows:
        mpi = r.get("ranks") is not None
        mark = lambda ok: "" if not mpi else (" ok" if ok else " **missed**")
        print(f"| {r['label']} | {r['median_s']:.3f}{' (noisy)' if r['noisy'] else ''} | {r['speedup']:.2f} | "
              f"{r['of_openmp']:.3f}{mark(r['of_openmp'] >= SPEEDUP_TARGET)} | {r['cpu_s']:.2f} | "
              f"{r['cpu_of_openmp']:.3f}{mark(r['cpu_of_openmp'] <= CPU_TARGET)} | "
              f"{100 * r['coordinator_share']:.2f} % |" if mpi else
              f"| {r['label']} | {r['median_s']:.3f}{' (noisy)' if r['noisy'] else ''} | {r['speedup']:.2f} | "
              f"{r['of_openmp']:.3f} | {r['cpu_s']:.2f} | {r['cpu_of_openmp']:.3f} | |")


if __name__ == "__main__":
    main()
