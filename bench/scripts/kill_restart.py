#!/usr/bin/python3
"""A killed rank restarts itself: kill -9 of one rank part-way through a render under
examples/slurm/wq-run --restarts 1 ... --checkpoint FILE, against the same render undisturbed.

    bench/scripts/kill_restart.py [--build DIR] [--width 1024 --height 768 --spp 64] [--ranks 2]
                                  [--rank 1] [--at 0.4] [--runs 1] [--extra=--random-delay=0.05] [--no-wait]

Every run is a whole wq-run job (WQ_RANKS ranks of 1 thread each, --threads 1), timed from its start to
its end, MPI start-up included, with --checkpoint. The killed run's rank is killed with SIGKILL once its
checkpoint holds --at of the bytes the undisturbed run's checkpoint ends with (rows reach rank 0 in
about that share of the render's time); wq-run then runs the job again with --resume.

Prints and writes to bench/results/kill_restart.json:
  undisturbed_s  the undisturbed job (median of --runs)
  killed_s       the killed and restarted job, both attempts and the wait between them (median)
  restart_s      the restart's own overhead: a job that renders nothing (8x8 pixels, 4 spp), that is
                 MPI start-up and shutdown (median of 5)
  teardown_s     from the kill to the end of the first attempt: how long the launcher took to end the job
  ratio          (killed_s - restart_s) / undisturbed_s; issue 23's target is at most 1.3
and the serial, undisturbed and restarted checksums, which must all be equal (the script exits 1 if
not), the rows the restart replayed from the checkpoint and those it rendered, and the machine's load.
The serial reference renders once more on one rank (about 10 s at the defaults here).
"""

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import (REPO, RESULTS, find_build, find_pathtracer, foreign_cores, log, machine, mpi_env,
                    wait_for_quiet, write_json)
import common

WQ_RUN = REPO / "examples" / "slurm" / "wq-run"
TARGET = 1.3


def children_of():
    """Every process's children, from /proc: {ppid: [pid, ...]}."""
    children = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as f:
                # The command name (field 2) may hold spaces: the parent pid follows its closing bracket.
                ppid = int(f.read().rsplit(")", 1)[1].split()[1])
        except (OSError, IndexError, ValueError):
            continue
        children.setdefault(ppid, []).append(int(entry))
    return children


def find_rank(root_pid, rank):
    """The pid of MPI rank `rank` among the descendants of root_pid (the wq-run job), or None."""
    children, todo = children_of(), [root_pid]
    while todo:
        pid = todo.pop()
        try:
            with open(f"/proc/{pid}/environ", "rb") as f:
                if f"OMPI_COMM_WORLD_RANK={rank}".encode() in f.read().split(b"\0"):
                    return pid
        except OSError:
            pass
        todo += children.get(pid, [])
    return None


def size_of(path):
    try:
        return path.stat().st_size
    except OSError:
        return 0


def checksum_of(stdout):
    found = [line for line in stdout.splitlines() if line.startswith("checksum:")]
    return found[-1].split()[1] if found else None


def wq_run_job(exe, image, ranks, checkpoint, stats, kill=None):
    """One job under wq-run --restarts 1. kill = (rank, share, whole_bytes): SIGKILL that rank once the
    checkpoint has share x whole_bytes. Returns a dict of what was seen."""
    env = dict(mpi_env(1), WQ_RANKS=str(ranks), WQ_THREADS="1")
    cmd = [str(WQ_RUN), "--threads-flag", "--threads", "--restarts", "1", str(exe), *image, "--quiet",
           "--checksum", "--checkpoint", str(checkpoint), "--stats", str(stats)]
    load_before = wait_for_quiet()
    start = time.monotonic()
    job = subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    seen = {"load_before_cores": round(load_before, 2), "loadavg_before": round(os.getloadavg()[0], 2)}
    if kill:
        rank, share, whole = kill
        victim = None
        while victim is None and job.poll() is None:
            victim = find_rank(job.pid, rank)
            time.sleep(0.01)
        while job.poll() is None and size_of(checkpoint) < share * whole:
            time.sleep(0.002)
        if job.poll() is not None or victim is None:
            sys.exit("the job ended before its rank could be killed: make the render longer")
        os.kill(victim, 9)
        seen["kill_at_s"] = time.monotonic() - start
        seen["killed_share"] = round(size_of(checkpoint) / whole, 3)
    out, err = job.communicate()
    seen["wall_s"] = time.monotonic() - start
    seen["status"] = job.returncode
    seen["checksum"] = checksum_of(out)
    seen["loadavg_after"] = round(os.getloadavg()[0], 2)
    seen["restart_lines"] = [line for line in err.splitlines() if line.startswith("wq-run: restart")]
    if job.returncode != 0:
        sys.exit(f"failed ({job.returncode}): {' '.join(cmd)}\n{err}")
    if kill:
        ended = re.search(r"ended after ([0-9.]+) s", " ".join(seen["restart_lines"]))
        if not ended:
            sys.exit(f"no restart after the kill:\n{err}")
        # Approximate: wq-run counts from its own start of the attempt, a few ms after ours.
        seen["teardown_s"] = max(0.0, float(ended.group(1)) - seen["kill_at_s"])
    ranks_stats = json.loads(Path(stats).read_text())
    seen["replayed_rows"] = ranks_stats[0].get("replayed_items", 0)
    seen["rendered_rows"] = sum(r["items"] for r in ranks_stats)
    return seen


def startup_s(exe, ranks, runs=5):
    """A job that renders (next to) nothing: what a restart costs besides its rows."""
    env = dict(mpi_env(1), WQ_RANKS=str(ranks), WQ_THREADS="1")
    times = []
    for _ in range(runs):
        start = time.monotonic()
        subprocess.run([str(WQ_RUN), "--threads-flag", "--threads", str(exe), "--width", "8", "--height", "8",
                        "--spp", "4", "--quiet", "--checksum", "--strategy", "master_worker"], env=env, check=True,
                       capture_output=True)
        times.append(time.monotonic() - start)
    return statistics.median(times)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--width", type=int, default=1024)
    parser.add_argument("--height", type=int, default=768)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--rank", type=int, default=1, help="the rank to kill (default 1)")
    parser.add_argument("--at", type=float, default=0.4, help="kill at this share of the checkpoint (0.4)")
    parser.add_argument("--runs", type=int, default=1)
    parser.add_argument("--extra", action="append", default=[],
                        help="more path tracer options for every run, e.g. --extra=--random-delay=0.05")
    parser.add_argument("--no-wait", action="store_true", help="do not wait for a quiet machine (smoke runs)")
    parser.add_argument("--out", default=str(RESULTS / "kill_restart.json"))
    args = parser.parse_args()
    if not 0 < args.at < 1 or not 0 <= args.rank < args.ranks:
        sys.exit("--at must be between 0 and 1, and --rank one of the ranks")
    if args.no_wait:
        common.MAX_WAIT_S = 0.0
    exe = find_pathtracer(find_build(args.build))
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp), *args.extra]
    log(f"== kill -9 of rank {args.rank} at {args.at:.0%} under wq-run --restarts 1: {args.width}x{args.height} "
        f"at {args.spp} spp, {args.ranks} ranks of 1 thread, {args.runs} run(s); loadavg {os.getloadavg()[0]:.2f}")

    wait_for_quiet()
    serial = subprocess.run([str(exe), *image, "--strategy", "serial", "--threads", "1", "--quiet", "--checksum"],
                            env=mpi_env(1), capture_output=True, text=True, check=True)
    serial_checksum = checksum_of(serial.stdout)
    log(f"   serial checksum {serial_checksum}")

    undisturbed, killed = [], []
    with tempfile.TemporaryDirectory() as tmp:
        for k in range(args.runs):
            ck, stats = Path(tmp) / f"whole{k}.ckpt", Path(tmp) / f"whole{k}.json"
            undisturbed.append(wq_run_job(exe, image, args.ranks, ck, stats))
            whole = size_of(ck)
            log(f"   undisturbed: {undisturbed[-1]['wall_s']:.2f} s, checkpoint {whole} bytes")
            ck, stats = Path(tmp) / f"killed{k}.ckpt", Path(tmp) / f"killed{k}.json"
            killed.append(wq_run_job(exe, image, args.ranks, ck, stats, kill=(args.rank, args.at, whole)))
            run = killed[-1]
            log(f"   killed at {run['kill_at_s']:.2f} s ({run['killed_share']:.0%} of the checkpoint), "
                f"teardown {run['teardown_s']:.2f} s, total {run['wall_s']:.2f} s; the restart replayed "
                f"{run['replayed_rows']} rows and rendered {run['rendered_rows']}")
    restart = startup_s(exe, args.ranks)
    undisturbed_s = statistics.median(r["wall_s"] for r in undisturbed)
    killed_s = statistics.median(r["wall_s"] for r in killed)
    ratio = (killed_s - restart) / undisturbed_s
    checksums = {r["checksum"] for r in undisturbed + killed}
    same = checksums == {serial_checksum}
    result = {
        "image": {"width": args.width, "height": args.height, "spp": args.spp, "extra": args.extra},
        "ranks": args.ranks, "threads": 1, "killed_rank": args.rank, "kill_at_share": args.at,
        "undisturbed_s": round(undisturbed_s, 3), "killed_s": round(killed_s, 3), "restart_s": round(restart, 3),
        "teardown_s": round(statistics.median(r["teardown_s"] for r in killed), 3),
        "ratio": round(ratio, 3), "target": TARGET, "meets_target": ratio <= TARGET,
        "serial_checksum": serial_checksum, "checksums": sorted(c or "none" for c in checksums),
        "bit_identical": same, "undisturbed_runs": undisturbed, "killed_runs": killed,
        "foreign_cores_after": round(foreign_cores(0.5), 2), "machine": machine(),
        "command": " ".join(["bench/scripts/kill_restart.py", *sys.argv[1:]]),
    }
    path = write_json(args.out, result)
    print(f"undisturbed   {undisturbed_s:7.2f} s")
    print(f"killed+restart {killed_s:6.2f} s  (rank {args.rank} killed at {args.at:.0%}; "
          f"teardown {result['teardown_s']:.2f} s)")
    print(f"restart cost  {restart:7.2f} s  (an empty job: MPI start-up and shutdown)")
    print(f"ratio         {ratio:7.3f}    ((killed - restart) / undisturbed; target <= {TARGET})")
    print(f"checksums     serial {serial_checksum}, runs {', '.join(result['checksums'])}: "
          f"{'bit-identical' if same else 'DIFFERENT'}")
    print(f"loadavg       {os.getloadavg()[0]:.2f}; written {path}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
