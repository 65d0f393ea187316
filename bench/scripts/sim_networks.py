#!/usr/bin/python3
"""wq_simulate's two network models side by side (docs/SIMULATION.md, "Two network models").

    bench/scripts/sim_networks.py [--build DIR] [--ranks 64,256,512] [--items-per-rank 21]
                                  [--timeout 600] [--extra 'OPTIONS'] [--skip-4096]
                                  [--out bench/results/sim/networks.json]

Every configuration (strategy and chunk policy; 1 ms items, 1536-byte results, wq_simulate's
default cluster) runs at each rank count of --ranks over --network sharing (SimGrid's fair sharing)
and --network fifo (each host link a queue served at its bandwidth): the makespans, their ratio, and
the simulator's own wall time for each. A run that passes --timeout seconds is stopped and shown as
such. Then the 4096-rank figure of issue 26: work_stealing over 86,400 items over the fifo network.
The makespans are deterministic; the wall times are the simulator's speed, so run it alone.
"""

import argparse
import json
import subprocess
import sys
import time
from pathlib import Path

from common import RESULTS, find_build, log, machine, write_json

CONFIGS = [("work_stealing", None), ("master_worker", "awf-c"), ("master_worker", "fac2"), ("adaptive", None),
           ("static_block", None)]


def simulate(exe, ranks, items, strategy, chunk, network, timeout, extra=()):
    cmd = [str(exe), "--ranks", str(ranks), "--items", str(items), "--strategy", strategy, "--network", network,
           "--json"] + (["--chunk", chunk] if chunk else []) + list(extra)
    start = time.perf_counter()
    try:
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired:
        return {"command": " ".join(cmd[1:]), "wall_s": time.perf_counter() - start, "timed_out": True}
    wall = time.perf_counter() - start
    if done.returncode != 0:
        sys.exit(f"failed: {' '.join(cmd)}\n{done.stderr}")
    out = json.loads(done.stdout)
    return {"command": " ".join(cmd[1:]), "wall_s": wall, "timed_out": False, "makespan_s": out["makespan_s"],
            "efficiency": out["efficiency"], "messages": out["messages"]}


def cell(run, key, fmt):
    return "timed out" if run["timed_out"] else format(run[key], fmt)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--ranks", default="64,256,512")
    parser.add_argument("--items-per-rank", type=int, default=21)
    parser.add_argument("--timeout", type=float, default=600.0)
    parser.add_argument("--skip-4096", action="store_true")
    parser.add_argument("--extra", default="", help="more wq_simulate options for every run of the table, "
                        "e.g. '--reissue off --coordinator dedicated'")
    parser.add_argument("--out", default=str(RESULTS / "sim" / "networks.json"))
    args = parser.parse_args()
    exe = find_build(args.build) / "tools" / "wq_simulate" / "wq_simulate"
    if not exe.exists():
        sys.exit(f"{exe} is missing: configure with SimGrid (libsimgrid-dev) and build wq_simulate")
    results = {"machine": machine(), "extra": args.extra, "runs": []}
    print("| strategy | ranks | makespan, sharing | makespan, fifo | fifo / sharing | wall, sharing | wall, fifo |")
    print("|---|---:|---:|---:|---:|---:|---:|")
    for strategy, chunk in CONFIGS:
        name = strategy + (f"/{chunk}" if chunk else "")
        for ranks in (int(r) for r in args.ranks.split(",")):
            items = ranks * args.items_per_rank
            log(f"{name} at {ranks} ranks ...")
            extra = args.extra.split()
            sharing = simulate(exe, ranks, items, strategy, chunk, "sharing", args.timeout, extra)
            fifo = simulate(exe, ranks, items, strategy, chunk, "fifo", args.timeout, extra)
            ratio = "" if sharing["timed_out"] or fifo["timed_out"] else f"{fifo['makespan_s'] / sharing['makespan_s']:.3f}"
            print(f"| {name} | {ranks} | {cell(sharing, 'makespan_s', '.4f')} s | {cell(fifo, 'makespan_s', '.4f')} s | "
                  f"{ratio} | {sharing['wall_s']:.1f} s | {fifo['wall_s']:.1f} s |", flush=True)
            results["runs"].append({"strategy": name, "ranks": ranks, "items": items, "sharing": sharing,
                                    "fifo": fifo})
    if not args.skip_4096:
        log("work_stealing at 4096 ranks over the fifo network ...")
        big = simulate(exe, 4096, 86400, "work_stealing", None, "fifo", args.timeout)
        results["work_stealing_4096"] = big
        print(f"\nwork_stealing, 4096 ranks, 86,400 items, fifo: {big['wall_s']:.1f} s of wall time"
              + ("" if big["timed_out"] else f", makespan {big['makespan_s']:.4f} s, efficiency {big['efficiency']:.3f}, "
                 f"{big['messages']:,} messages"))
    log(f"wrote {write_json(Path(args.out), results)}")


if __name__ == "__main__":
    main()
