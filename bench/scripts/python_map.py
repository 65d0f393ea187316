#!/usr/bin/python3
"""wq.map against mpi4py.futures' MPIPoolExecutor.map at 2 ranks, on the same function and items
with uneven costs (python_map_child.py), in one run: every configuration RUNS times, round-robin,
median (min-max) of the mapped part alone (each side's start-up excluded), and the speed-up over a
plain serial loop.

    bench/scripts/python_map.py [--runs 5] [--items 600] [--markdown FILE] [--json FILE]

Needs the Python module built (build/python, or --module-dir); run it alone on the machine.
"""

import argparse
import json
import os
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
CHILD = HERE / "python_map_child.py"
PYTHON = "/usr/bin/python3"


def mpirun(ranks):
    return ["mpirun", "--oversubscribe", "--bind-to", "none", "--allow-run-as-root", "-np", str(ranks)]


def configurations(items):
    n = str(items)
    return [
        ("serial loop, 1 process", "-", [PYTHON, str(CHILD), "serial", n]),
        ("MPIPoolExecutor.map, chunksize=1", "1 of 2",
         mpirun(2) + [PYTHON, "-m", "mpi4py.futures", str(CHILD), "futures", "1", n]),
        ("MPIPoolExecutor.map, chunksize=16", "1 of 2",
         mpirun(2) + [PYTHON, "-m", "mpi4py.futures", str(CHILD), "futures", "16", n]),
        ("MPIPoolExecutor.map, chunksize=1, 3 processes on the 2 cores", "2 of 3",
         mpirun(3) + [PYTHON, "-m", "mpi4py.futures", str(CHILD), "futures", "1", n]),
        ("wq.map master_worker fac2, coordinator dedicated", "1 of 2",
         mpirun(2) + [PYTHON, str(CHILD), "wq", "master_worker", "fac2", "dedicated", n]),
        ("wq.map master_worker fac2", "2 of 2", mpirun(2) + [PYTHON, str(CHILD), "wq", "master_worker", "fac2", "auto", n]),
        ("wq.map master_worker ss", "2 of 2", mpirun(2) + [PYTHON, str(CHILD), "wq", "master_worker", "ss", "auto", n]),
        ("wq.map work_stealing", "2 of 2", mpirun(2) + [PYTHON, str(CHILD), "wq", "work_stealing", "fac2", "auto", n]),
        ("wq.map adaptive", "2 of 2", mpirun(2) + [PYTHON, str(CHILD), "wq", "adaptive", "fac2", "auto", n]),
        ("wq.map static_block", "2 of 2", mpirun(2) + [PYTHON, str(CHILD), "wq", "static_block", "fac2", "auto", n]),
    ]


def run_once(command, env):
    out = subprocess.run(command, env=env, capture_output=True, text=True, timeout=600)
    if out.returncode != 0:
        sys.exit(f"failed ({out.returncode}): {' '.join(command)}\n{out.stdout}\n{out.stderr}")
    for line in out.stdout.splitlines():
        if line.startswith("seconds "):
            words = line.split()
            return float(words[1]), words[3]
    sys.exit(f"no timing from: {' '.join(command)}\n{out.stdout}\n{out.stderr}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--items", type=int, default=600)
    parser.add_argument("--module-dir", default=str(ROOT / "build" / "python"))
    parser.add_argument("--markdown")
    parser.add_argument("--json")
    args = parser.parse_args()

    env = dict(os.environ, PYTHONPATH=args.module_dir, OMP_NUM_THREADS="1", PYTHONDONTWRITEBYTECODE="1")
    configs = configurations(args.items)
    load_start = os.getloadavg()[0]
    times = {name: [] for name, _, _ in configs}
    checksums = set()
    for _ in range(args.runs):
        for name, _, command in configs:
            seconds, checksum = run_once(command, env)
            times[name].append(seconds)
            checksums.add(checksum)
    load_end = os.getloadavg()[0]
    if len(checksums) != 1:
        sys.exit(f"the configurations disagree on the results: {checksums}")

    total_work = sum(0.015 if 0.7 * args.items <= i < 0.8 * args.items else 0.001 for i in range(args.items))
    serial = statistics.median(times[configs[0][0]])
    rows = []
    for name, computing, _ in configs:
        t = times[name]
        median = statistics.median(t)
        rows.append({"configuration": name, "computing_ranks": computing, "median_s": median, "min_s": min(t),
                     "max_s": max(t), "speedup_vs_serial": serial / median, "runs": t})
    command = "bench/scripts/python_map.py " + " ".join(sys.argv[1:])
    lines = [
        f"`{command}`: {args.items} items, {total_work:.3f} s of work (1 ms each, 15 ms for items in "
        f"[0.7 n, 0.8 n)), 2 ranks, {args.runs} runs round-robin, median (min-max) of the mapped part; "
        f"load {load_start:.2f} at the start, {load_end:.2f} at the end.",
        "",
        "| configuration | ranks computing | seconds | x serial |",
        "|---|---|---:|---:|",
    ]
    for r in rows:
        lines.append(f"| {r['configuration']} | {r['computing_ranks']} | {r['median_s']:.3f} "
                     f"({r['min_s']:.3f}-{r['max_s']:.3f}) | {r['speedup_vs_serial']:.2f} |")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.markdown:
        Path(args.markdown).write_text(text)
    if args.json:
        Path(args.json).write_text(json.dumps({"command": command, "items": args.items, "work_s": total_work,
                                               "load_start": load_start, "load_end": load_end, "rows": rows},
                                              indent=2) + "\n")


if __name__ == "__main__":
    main()
