#!/usr/bin/python3
"""What the Open MPI settings of scripts/lib.sh buy (docs/MPI.md, "Running under MPI"), measured.

  bench/scripts/mpi_settings.py startup [--runs 20]
      One process started without mpirun (a singleton: the path tracer, 8x8 at 4 spp) with each of
      OMPI_MCA_ess_singleton_isolated=1/0 and OMPI_MCA_pml=ob1/unset: the median seconds per start.
  bench/scripts/mpi_settings.py yield [--items 100000] [--ranks 4] [--hogs 2] [--runs 3]
      --items empty items (the Python module's wq.map of a function that returns None) at --ranks
      ranks and MPI_THREAD_SINGLE (rank 0 looks after every item), beside --hogs CPU hogs
      (stress-ng --cpu), with OMPI_MCA_mpi_yield_when_idle=1 and =0: seconds per run.

Writes one JSON object to stdout (--out FILE as well) with the machine's load average before the
runs. Needs build/ (scripts/test builds it: the path tracer and build/python/wq) and, for yield,
stress-ng (scripts/lib.sh WQ_LOAD_PACKAGES). Timings: run it on a quiet machine.
"""

import argparse
import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402

# The child of `yield`: empty items at MPI_THREAD_SINGLE; rank 0 prints its wall time.
YIELD_CHILD = """
import sys, time
import mpi4py
mpi4py.rc.thread_level = "single"
from mpi4py import MPI
import wq
items = int(sys.argv[1])
MPI.COMM_WORLD.Barrier()
start = time.perf_counter()
wq.map(lambda i: None, items, strategy="master_worker")
if MPI.COMM_WORLD.rank == 0:
    print(time.perf_counter() - start)
"""


def timed(cmd, env, timeout_s):
    start = time.perf_counter()
    subprocess.run(cmd, env=env, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=timeout_s)
    return time.perf_counter() - start


def startup(args, build):
    exe = common.find_pathtracer(build)
    cmd = [str(exe), "--width", "8", "--height", "8", "--spp", "4", "--checksum"]
    rows = []
    for isolated in ("1", "0"):
        for pml in ("ob1", None):
            env = common.mpi_env(1)
            env["OMPI_MCA_ess_singleton_isolated"] = isolated
            if pml is None:
                env.pop("OMPI_MCA_pml", None)
            else:
                env["OMPI_MCA_pml"] = pml
            times = [timed(cmd, env, 60) for _ in range(args.runs)]
            rows.append({"ess_singleton_isolated": isolated, "pml": pml or "(Open MPI's choice)",
                         "median_s": common.median(times), "min_s": min(times), "max_s": max(times),
                         "runs": args.runs})
            common.log(f"isolated={isolated} pml={pml or '-'}: median {rows[-1]['median_s']:.3f} s per start")
    return rows


def yield_when_idle(args, build):
    module = build / "python"
    if not any(module.glob("wq*.so")):
        sys.exit(f"no Python module wq in {module}: build it (scripts/test, or cmake --build build --target wq_python)")
    hogs = None
    if args.hogs > 0:
        if not shutil.which("stress-ng"):
            sys.exit("stress-ng is not installed (apt-get install stress-ng), or give --hogs 0")
        hogs = subprocess.Popen(["stress-ng", "--cpu", str(args.hogs), "--timeout", "2h", "--quiet"])
        time.sleep(1)
    rows = []
    try:
        for value in ("1", "0"):
            env = common.mpi_env(1)
            env["OMPI_MCA_mpi_yield_when_idle"] = value
            env["PYTHONPATH"] = str(module)
            cmd = [shutil.which("mpirun") or "mpirun", "-np", str(args.ranks), "--oversubscribe", "--bind-to", "none",
                   "/usr/bin/python3", "-c", YIELD_CHILD, str(args.items)]
            times = []
            for _ in range(args.runs):
                out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True,
                                     timeout=args.timeout_s).stdout
                times.append(float(out.split()[-1]))
            rows.append({"mpi_yield_when_idle": value, "seconds": times, "items": args.items,
                         "ranks": args.ranks, "hogs": args.hogs})
            common.log(f"yield_when_idle={value}: {', '.join(f'{t:.2f}' for t in times)} s")
    finally:
        if hogs is not None:
            hogs.terminate()
            hogs.wait()
    return rows


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                     formatter_class=argparse.RawDescriptionHelpFormatter, epilog=__doc__)
    parser.add_argument("what", choices=("startup", "yield"))
    parser.add_argument("--build", help="the build folder (default: build/)")
    parser.add_argument("--runs", type=int, default=None, help="runs per setting (startup 20, yield 3)")
    parser.add_argument("--items", type=int, default=100000)
    parser.add_argument("--ranks", type=int, default=4)
    parser.add_argument("--hogs", type=int, default=2)
    parser.add_argument("--timeout-s", type=float, default=600.0, help="a run longer than this fails (yield)")
    parser.add_argument("--out", help="also write the JSON here")
    args = parser.parse_args()
    if args.runs is None:
        args.runs = 20 if args.what == "startup" else 3
    for name in ("runs", "items", "ranks"):
        if getattr(args, name) < 1:
            parser.error(f"--{name} must be at least 1")
    if args.hogs < 0:
        parser.error("--hogs must be 0 or more")
    build = common.find_build(args.build)
    result = {"what": args.what, "loadavg_before": os.getloadavg(), "machine": common.machine(),
              "rows": startup(args, build) if args.what == "startup" else yield_when_idle(args, build)}
    text = json.dumps(result, indent=1)
    print(text)
    if args.out:
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
