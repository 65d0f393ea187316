#!/usr/bin/env python3
"""The Fortran loop (examples/fortran/skewed_loop.f90) over the skewed spin workload of issue 25:
4000 items of mean 500 us, rising as 4 x^3, at 2 ranks, with master_worker's SS, FAC2 and AF (the
policies DLS4LB offers under those names) and static_block for contrast; and its cost per chunk
with empty items (SS, one item per chunk). Rounds round-robin; prints medians and writes JSON.

    python3 bench/scripts/fortran_skewed.py --runs 5 --json bench/results/fortran_skewed.json
    python3 bench/scripts/fortran_skewed.py --smoke     # one tiny run of each, to check the script

The wall time is the one rank 0 prints (wq_report_wall_s: from the start of the loop to its end,
MPI start-up excluded). The ideal is the total work over 2 ranks: 4000 * 500 us / 2 = 1.0 s.
"""

import argparse
import json
import os
import re
import subprocess
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

CASES = [
    ("SS", ["--strategy", "master_worker", "--chunk", "ss"]),
    ("FAC2", ["--strategy", "master_worker", "--chunk", "fac2"]),
    ("AF", ["--strategy", "master_worker", "--chunk", "af"]),
    ("static_block", ["--strategy", "static_block"]),
]


def run(exe, ranks, items, mean_us, extra):
    command = ["mpirun", "-np", str(ranks), "--oversubscribe", "--bind-to", "none", str(exe),
               "--items", str(items), "--mean-us", str(mean_us)] + extra
    env = dict(os.environ, **common.MPI_ENV)
    out = subprocess.run(command, env=env, capture_output=True, text=True, check=True).stdout
    match = re.search(r"wall_s ([0-9.]+) items per rank (.*)", out)
    if not match:
        raise RuntimeError("no wall_s line in: " + out)
    return float(match.group(1)), [int(n) for n in match.group(2).split()]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", help="the build folder (default: build)")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--items", type=int, default=4000)
    parser.add_argument("--mean-us", type=float, default=500.0)
    parser.add_argument("--json", help="write the figures here")
    parser.add_argument("--smoke", action="store_true", help="one run of 200 items of 20 us each")
    args = parser.parse_args()
    if args.smoke:
        args.runs, args.items, args.mean_us = 1, 200, 20.0
    exe = common.find_build(args.build) / "examples" / "wq_skewed_loop_f"
    if not exe.exists():
        sys.exit(f"fortran_skewed: {exe} is not built (cmake --build build --target wq_skewed_loop_f)")

    load_before = os.getloadavg()
    times = {name: [] for name, _ in CASES}
    shares = {}
    for _ in range(args.runs):
        for name, extra in CASES:
            wall_s, per_rank = run(exe, args.ranks, args.items, args.mean_us, extra)
            times[name].append(wall_s)
            shares[name] = per_rank
    empty = [run(exe, args.ranks, 20000 if not args.smoke else 2000, 0, CASES[0][1])[0] for _ in range(args.runs)]
    load_after = os.getloadavg()

    ideal_s = args.items * args.mean_us * 1e-6 / args.ranks
    rows = []
    print(f"{args.items} items, mean {args.mean_us} us, {args.ranks} ranks; ideal {ideal_s:.3f} s; "
          f"load {load_before[0]:.2f} before, {load_after[0]:.2f} after")
    print("| policy | seconds (median, min-max) | x ideal | items per rank (last run) |")
    print("|---|---:|---:|---|")
    for name, _ in CASES:
        med = common.median(times[name])
        rows.append({"policy": name, "median_s": med, "runs_s": times[name], "x_ideal": med / ideal_s,
                     "items_per_rank": shares[name]})
        print(f"| {name} | {med:.3f} ({min(times[name]):.3f}-{max(times[name]):.3f}) | {med / ideal_s:.3f} | "
              f"{' '.join(map(str, shares[name]))} |")
    empty_items = 20000 if not args.smoke else 2000
    us_per_chunk = common.median(empty) * 1e6 / empty_items
    print(f"empty items, SS: {us_per_chunk:.2f} us per chunk (wall over {empty_items} one-item chunks)")
    if args.json:
        common.write_json(Path(args.json), {
            "command": " ".join(sys.argv), "items": args.items, "mean_us": args.mean_us, "ranks": args.ranks,
            "ideal_s": ideal_s, "rows": rows, "empty_us_per_chunk": us_per_chunk,
            "load_before": load_before, "load_after": load_after, "machine": common.machine()})


if __name__ == "__main__":
    main()
