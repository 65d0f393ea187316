#!/usr/bin/python3
"""An animation rendered as one run (the index space is frames x rows) against one job per frame.

    bench/scripts/animation_bench.py [--build DIR] [--frames 100] [--width 256 --height 192 --spp 16]
                                     [--ranks 2] [--runs 3] [--strategies work_stealing,adaptive,...]
                                     [--per-frame-strategy work_stealing] [--out FILE.json]

One run: `mpirun -np P pathtracer --scene cornell_moving.json --frames N --output DIR/f%04d.png
--checksum`, for each strategy. One job per frame: N such commands with `--frame K` instead, one after
the other, as the report's shell loop over frames did. Both are timed as whole commands, mpirun's
start-up included, because paying it N times is what a job per frame costs; medians of --runs
rounds, taken round-robin. Every frame's checksum from the jobs per frame must equal the one run's
checksum of that frame. Prints a markdown table and writes bench/results/animation.json.
"""

import argparse
import shutil
import subprocess
import tempfile
import time
from pathlib import Path
from statistics import median

from common import REPO, RESULTS, chunk_spec, find_build, find_pathtracer, log, mpi_env, wait_for_quiet, write_json

SCENE = REPO / "pathtracer" / "scenes" / "cornell_moving.json"


def mpirun(ranks):
    return [shutil.which("mpirun") or "mpirun", "-np", str(ranks), "--oversubscribe", "--bind-to", "none"]


def strategy_args(strategy, ranks):
    name, _, chunk = strategy.partition("/")
    args = ["--strategy", name, "--threads", "1"]
    if chunk:
        args += ["--chunk", chunk_spec(chunk, ranks)]
    return args


def checksums(stdout):
    return [line.split()[1] for line in stdout.splitlines() if line.startswith("checksum:")]


def one_run(exe, image, strategy, ranks, frames):
    """Seconds of the whole command, and the checksum of every frame in frame order."""
    wait_for_quiet()
    with tempfile.TemporaryDirectory() as tmp:
        cmd = [*mpirun(ranks), str(exe), *image, *strategy_args(strategy, ranks), "--frames", str(frames),
               "--output", str(Path(tmp) / "f%04d.png"), "--checksum", "--quiet"]
        start = time.monotonic()
        done = subprocess.run(cmd, env=mpi_env(1), capture_output=True, text=True, timeout=3600)
        seconds = time.monotonic() - start
    if done.returncode != 0:
        raise SystemExit(f"failed ({done.returncode}): {' '.join(cmd)}\n{done.stderr}")
    sums = checksums(done.stdout)
    if len(sums) != frames:
        raise SystemExit(f"{len(sums)} checksums for {frames} frames: {' '.join(cmd)}")
    return seconds, sums


def job_per_frame(exe, image, strategy, ranks, frames):
    """Seconds of N commands of one frame each, one after the other, and their checksums."""
    wait_for_quiet()
    sums = []
    with tempfile.TemporaryDirectory() as tmp:
        start = time.monotonic()
        for k in range(frames):
            cmd = [*mpirun(ranks), str(exe), *image, *strategy_args(strategy, ranks), "--frame", str(k),
                   "--output", str(Path(tmp) / f"f{k:04d}.png"), "--checksum", "--quiet"]
            done = subprocess.run(cmd, env=mpi_env(1), capture_output=True, text=True, timeout=3600)
            if done.returncode != 0:
                raise SystemExit(f"failed ({done.returncode}): {' '.join(cmd)}\n{done.stderr}")
            sums += checksums(done.stdout)
        seconds = time.monotonic() - start
    return seconds, sums


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--frames", type=int, default=100)
    parser.add_argument("--width", type=int, default=256)
    parser.add_argument("--height", type=int, default=192)
    parser.add_argument("--spp", type=int, default=16)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--strategies", default="static_block,static_cyclic,master_worker/fac2,work_stealing,adaptive")
    parser.add_argument("--per-frame-strategy", default="work_stealing")
    parser.add_argument("--out", default=str(RESULTS / "animation.json"))
    args = parser.parse_args()
    exe = find_pathtracer(find_build(args.build))
    image = ["--scene", str(SCENE), "--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]

    configs = [("one run", s) for s in args.strategies.split(",")] + [("a job per frame", args.per_frame_strategy)]
    times = {c: [] for c in configs}
    reference = None
    for round_ in range(args.runs):
        for config in configs:
            how, strategy = config
            measure = one_run if how == "one run" else job_per_frame
            seconds, sums = measure(exe, image, strategy, args.ranks, args.frames)
            if reference is None:
                reference = sums
            elif sums != reference:
                bad = next(k for k, (a, b) in enumerate(zip(sums, reference)) if a != b)
                raise SystemExit(f"{how} {strategy}: frame {bad} has checksum {sums[bad]}, not {reference[bad]}")
            times[config].append(seconds)
            log(f"round {round_ + 1}/{args.runs}: {how}, {strategy}: {seconds:.2f} s")

    per_frame = median(times[configs[-1]])
    rows = []
    print(f"{args.frames} frames of {SCENE.name}, {args.width}x{args.height} at {args.spp} spp, "
          f"{args.ranks} ranks, 1 thread each; whole commands, median of {args.runs} (min-max)\n")
    print("| how | strategy | seconds | s per frame | x a job per frame |")
    print("|---|---|---:|---:|---:|")
    for config in configs:
        how, strategy = config
        t = times[config]
        rows.append({"how": how, "strategy": strategy, "median_s": median(t), "runs_s": t})
        print(f"| {how} | {strategy} | {median(t):.2f} ({min(t):.2f}-{max(t):.2f}) | {median(t) / args.frames:.3f} "
              f"| {per_frame / median(t):.2f} |")
    path = write_json(Path(args.out), {"frames": args.frames, "image": image, "ranks": args.ranks,
                                       "checksums": reference, "rows": rows})
    log(f"wrote {path}")


if __name__ == "__main__":
    main()
