#!/usr/bin/python3
"""Stopped, slow and dead ranks (issue 23): the path tracer at 2 ranks x 1 thread, every dynamic
strategy, with re-issue of outstanding work (--reissue on, the default) and without it.

    bench/scripts/stall_bench.py [--build DIR] [--width 1024 --height 768 --spp 64] [--runs 3]
                                 [--only undisturbed,stall,dead,slow]

- serial: the reference wall time and checksum (median of --runs);
- undisturbed: each strategy with --reissue on and off, medians of --runs: the cost of re-issue;
- stall: rank 1 stopped (SIGSTOP) 1 s after the job's start and continued 20 s later: the time from
  the job's start to the image written (rank 0's "wrote" line, printed once the file is closed and
  renamed), against 1.2 x serial, and when the job ended; with re-issue on, --runs runs, each
  after a serial run of its own, and the median of their ratios; one run with it off;
- dead: rank 1 stopped 1 s after the start and never continued: the image's time, and how long after
  it mpirun ended (target: within 30 s; the path tracer waits --left-behind-wait, 20 s, then ends
  the job with status 3);
- slow: --slowdown 1=20: the wall time against the ideal for the two ranks' speeds, serial / (1 + 1/20).
Every image's checksum must be the serial one. Writes bench/results/stalls.json and prints a table.
Only the processes it started are signalled, by pid. Run it alone: other work moves every figure.
"""

import argparse
import json
import os
import re
import signal
import statistics
import subprocess
import sys
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
STRATEGIES = [("master_worker", "ss"), ("master_worker", "fac2"), ("master_worker", "awf-c"),
              ("master_worker", "af"), ("work_stealing", None), ("adaptive", None)]


def env():
    e = dict(os.environ)
    e.update({"OMPI_ALLOW_RUN_AS_ROOT": "1", "OMPI_ALLOW_RUN_AS_ROOT_CONFIRM": "1",
              "OMPI_MCA_rmaps_base_oversubscribe": "1", "OMPI_MCA_hwloc_base_binding_policy": "none",
              "OMPI_MCA_mpi_yield_when_idle": "0", "OMPI_MCA_pml": "ob1",
              "OMPI_MCA_btl_vader_single_copy_mechanism": "none", "OMP_NUM_THREADS": "1"})
    return e


def rank_pid(launcher_pid, rank):
    """The pid of `rank` among the launcher's children (OMPI_COMM_WORLD_RANK in their environment)."""
    try:
        children = subprocess.run(["pgrep", "-P", str(launcher_pid)], capture_output=True, text=True).stdout.split()
    except OSError:
        return None
    for pid in children:
        try:
            environ = Path(f"/proc/{pid}/environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if f"OMPI_COMM_WORLD_RANK={rank}".encode() in environ:
            return int(pid)
    return None


def render(exe, image, strategy, chunk, ranks, extra=(), stop_at=None, cont_after=None, out="stall.png"):
    """One job; returns dict(wall_s, image_s, status, checksum). stop_at: seconds after the start at
    which rank 1 gets SIGSTOP; cont_after: seconds after that for SIGCONT (None: never)."""
    cmd = ["mpirun", "-np", str(ranks), str(exe), "--strategy", strategy, "--threads", "1", "--checksum",
           "--output", str(Path("/tmp") / out)] + image + list(extra)
    if chunk:
        cmd += ["--chunk", chunk]
    if ranks == 1:
        cmd = cmd[3:]
    start = time.monotonic()
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env(),
                            start_new_session=True)
    image_s = [None]
    stderr_lines = []

    def read_stderr():
        for line in proc.stderr:
            stderr_lines.append(line)
            if "wrote '" in line and image_s[0] is None:
                image_s[0] = time.monotonic() - start

    reader = threading.Thread(target=read_stderr, daemon=True)
    reader.start()
    stopped = None
    if stop_at is not None:
        while time.monotonic() - start < stop_at and proc.poll() is None:
            time.sleep(0.01)
        stopped = rank_pid(proc.pid, 1)
        if stopped:
            os.kill(stopped, signal.SIGSTOP)
    try:
        if stopped and cont_after is not None:
            while time.monotonic() - start < stop_at + cont_after and proc.poll() is None:
                time.sleep(0.01)
            os.kill(stopped, signal.SIGCONT)
        stdout = proc.stdout.read()  # stderr is the reader thread's alone
        proc.wait(timeout=600)
    finally:
        if stopped:  # whatever happens, leave nothing stopped behind
            for sig in (signal.SIGCONT, signal.SIGKILL):
                try:
                    os.kill(stopped, sig)
                except ProcessLookupError:
                    pass
    wall = time.monotonic() - start
    reader.join(timeout=5)
    match = re.search(r"checksum: ([0-9a-f]{16})", stdout)
    return {"wall_s": wall, "image_s": image_s[0], "status": proc.returncode,
            "checksum": match.group(1) if match else None, "stderr_tail": stderr_lines[-2:]}


def median_of(runs, key):
    values = [r[key] for r in runs if r[key] is not None]
    return statistics.median(values) if values else None


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--build", default=str(ROOT / "build"))
    parser.add_argument("--width", type=int, default=1024)
    parser.add_argument("--height", type=int, default=768)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--stop-at", type=float, default=1.0)
    parser.add_argument("--stop-for", type=float, default=20.0)
    parser.add_argument("--only", default="undisturbed,stall,dead,slow")
    parser.add_argument("--out", default="stalls.json", help="file name in bench/results/")
    args = parser.parse_args()
    exe = Path(args.build) / "pathtracer" / "pathtracer"
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
    parts = set(args.only.split(","))
    load = os.getloadavg()
    result = {"image": image, "load_before": load, "runs": args.runs}
    print(f"load average before: {load[0]:.2f} {load[1]:.2f} {load[2]:.2f}", flush=True)

    serial = [render(exe, image, "serial", None, 1) for _ in range(args.runs)]
    serial_s = median_of(serial, "wall_s")
    reference = serial[0]["checksum"]
    result["serial_s"] = serial_s
    result["checksum"] = reference
    print(f"serial: {serial_s:.2f} s, checksum {reference}", flush=True)
    bad = []

    def label(strategy, chunk):
        return strategy + (f"/{chunk}" if chunk else "")

    def check(name, runs):
        for r in runs:
            if r["checksum"] != reference:
                bad.append(f"{name}: checksum {r['checksum']} (status {r['status']})")

    if "undisturbed" in parts:
        rows = []
        for strategy, chunk in STRATEGIES:
            on = [render(exe, image, strategy, chunk, 2, ["--reissue", "on"]) for _ in range(args.runs)]
            off = [render(exe, image, strategy, chunk, 2, ["--reissue", "off"]) for _ in range(args.runs)]
            check(label(strategy, chunk) + " undisturbed", on + off)
            row = {"strategy": label(strategy, chunk), "on_s": median_of(on, "wall_s"),
                   "off_s": median_of(off, "wall_s")}
            row["on_over_off"] = row["on_s"] / row["off_s"]
            rows.append(row)
            print(f"undisturbed {row['strategy']:<22} on {row['on_s']:.2f} s  off {row['off_s']:.2f} s  "
                  f"ratio {row['on_over_off']:.3f}", flush=True)
        result["undisturbed"] = rows

    if "stall" in parts:
        rows = []
        for strategy, chunk in STRATEGIES:
            # Re-issue on is the figure against the target: --runs of it, and its median. Off is the
            # comparison (the image waits for the stopped rank, about the stop's length): one run.
            # Each run with re-issue on is paired with a serial run just before it, and the figure is
            # the median of the pairs' ratios: this machine's speed drifts by 10 % and more within
            # minutes (serial 12.8-14.4 s in one hour), more than the margin to the target.
            for reissue, count in (("on", args.runs), ("off", 1)):
                runs = []
                for _ in range(count):
                    before = render(exe, image, "serial", None, 1) if reissue == "on" else None
                    r = render(exe, image, strategy, chunk, 2, ["--reissue", reissue], stop_at=args.stop_at,
                               cont_after=args.stop_for)
                    r["image_or_end_s"] = r["image_s"] or r["wall_s"]
                    r["serial_s"] = before["wall_s"] if before else serial_s
                    r["ratio"] = r["image_or_end_s"] / r["serial_s"]
                    if before:
                        check("serial", [before])
                    runs.append(r)
                check(f"{label(strategy, chunk)} stall reissue {reissue}", runs)
                image_s = median_of(runs, "image_or_end_s")
                row = {"strategy": label(strategy, chunk), "reissue": reissue, "runs": len(runs),
                       "image_s": image_s, "image_runs_s": [r["image_s"] for r in runs],
                       "serial_runs_s": [r["serial_s"] for r in runs], "ratios": [r["ratio"] for r in runs],
                       "end_s": median_of(runs, "wall_s"), "statuses": [r["status"] for r in runs],
                       "image_over_serial": median_of(runs, "ratio")}
                rows.append(row)
                print(f"stall {row['strategy']:<22} reissue {reissue:<3} image at {image_s:.2f} s"
                      f" ({row['image_over_serial']:.3f}x serial, median of {len(runs)} ratios "
                      f"{[round(x, 3) for x in row['ratios']]}), job ended at {row['end_s']:.2f} s,"
                      f" status {row['statuses']}", flush=True)
        result["stall"] = rows

    if "dead" in parts:
        rows = []
        for strategy, chunk in STRATEGIES:
            r = render(exe, image, strategy, chunk, 2, [], stop_at=args.stop_at, cont_after=None)
            check(f"{label(strategy, chunk)} dead", [r])
            row = {"strategy": label(strategy, chunk), "image_s": r["image_s"], "end_s": r["wall_s"],
                   "end_after_image_s": (r["wall_s"] - r["image_s"]) if r["image_s"] else None,
                   "status": r["status"], "stderr_tail": r["stderr_tail"]}
            rows.append(row)
            print(f"dead {row['strategy']:<22} image at {row['image_s'] or float('nan'):.2f} s, mpirun ended "
                  f"{row['end_after_image_s'] or float('nan'):.2f} s later, status {r['status']}", flush=True)
        result["dead"] = rows

    if "slow" in parts:
        rows = []
        ideal = serial_s / (1 + 1 / 20)
        for strategy, chunk in STRATEGIES:
            runs = [render(exe, image, strategy, chunk, 2, ["--slowdown", "1=20"]) for _ in range(args.runs)]
            check(f"{label(strategy, chunk)} slow", runs)
            # The render's makespan is the image's time: the slow rank may still sleep in its last body
            # call after that (its stop comes between calls), and the job then ends without it.
            row = {"strategy": label(strategy, chunk), "median_s": median_of(runs, "image_s"),
                   "job_median_s": median_of(runs, "wall_s"), "ideal_s": ideal,
                   "statuses": [r["status"] for r in runs]}
            row["relative_to_ideal"] = row["median_s"] / ideal if row["median_s"] else None
            rows.append(row)
            print(f"slow {row['strategy']:<22} image {row['median_s'] or float('nan'):.2f} s, "
                  f"{row['relative_to_ideal'] or float('nan'):.3f}x ideal ({ideal:.2f} s), job {row['job_median_s']:.2f} s, "
                  f"status {row['statuses']}", flush=True)
        result["slow"] = rows

    result["load_after"] = os.getloadavg()
    result["checksum_failures"] = bad
    out = ROOT / "bench" / "results" / args.out
    out.write_text(json.dumps(result, indent=2) + "\n")
    print(f"load average after: {result['load_after'][0]:.2f}; wrote {out}")
    if bad:
        print("CHECKSUM FAILURES:\n  " + "\n  ".join(bad))
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
