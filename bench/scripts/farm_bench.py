#!/usr/bin/env python3
"""wq-farm against GNU parallel (issue 24's done-when), side by side in one run:

1. throughput: N tasks of `true` (default 5,000), wq-farm at 2 ranks x 1 slot vs `parallel -j2`;
   tasks per second from each command's wall time (start-up included, for both).
2. skewed: 400 tasks sleeping a skewed 5-200 ms (seeded), wq-farm at 2 ranks x 4 slots vs
   `parallel -j8`; the makespan is each joblog's span (first start to last end, MPI start-up left
   out), against the ideal sum / 8; wall times too.
3. resume: a job of marker tasks killed with SIGKILL at half its tasks, then run with --resume:
   every task must have finished exactly once, except those running at the kill (at most twice).
4. memory: N one-line tasks (default 10^6) at 2 ranks x 1 slot: each rank's peak RSS (GNU time's
   %M) and the wall time.

    bench/scripts/farm_bench.py [--build DIR] [--out DIR] [--smoke] [--only NAME,...]

Writes OUT/farm.json and OUT/farm.md (default bench/results/farm). Run it alone on a quiet machine:
each run first waits for the other processes' load to drop (common.wait_for_quiet), and records it.
--smoke shrinks every experiment to seconds, to check the script itself.
"""

import argparse
import heapq
import os
import random
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import common  # noqa: E402


def find_farm(build):
    candidates = [build] if build else [os.environ.get("WQ_BUILD_DIR"), common.REPO / "build"]
    for candidate in candidates:
        if candidate and (Path(candidate) / "tools" / "wq-farm" / "wq-farm").exists():
            return Path(candidate) / "tools" / "wq-farm" / "wq-farm"
    sys.exit("no built wq-farm: cmake --build build --target wq-farm")


def mpirun(ranks):
    return ["mpirun", "-np", str(ranks), "--bind-to", "none", "--oversubscribe"]


def timed(cmd, cwd, stdin_path=None, env=None):
    load = common.wait_for_quiet()
    start = time.monotonic()
    with open(stdin_path) if stdin_path else open(os.devnull) as stdin:
        result = subprocess.run(cmd, cwd=cwd, stdin=stdin, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                                text=True, env=env)
    wall = time.monotonic() - start
    if result.returncode != 0:
        sys.exit(f"{' '.join(map(str, cmd))} failed ({result.returncode}): {result.stderr[-2000:]}")
    return wall, load, os.getloadavg()[0]


def joblog_span(path):
    """The joblog's span (first start to last end), its tasks' total run time, their count, and
    their run times in task order (Seq)."""
    starts, ends, runtimes = [], [], {}
    for line in Path(path).read_text().splitlines()[1:]:
        columns = line.split("\t")
        start, runtime = float(columns[2]), float(columns[3])
        starts.append(start)
        ends.append(start + runtime)
        runtimes[int(columns[0])] = runtime
    in_order = [runtimes[seq] for seq in sorted(runtimes)]
    return max(ends) - min(starts), sum(in_order), len(in_order), in_order


def throughput(farm, work, tasks, runs):
    path = work / "true.txt"
    path.write_text("true\n" * tasks)
    env = common.mpi_env(1)
    rows = {"farm": [], "parallel": []}
    for _ in range(runs):  # interleaved, so that a change of load hits both
        rows["farm"].append(timed(mpirun(2) + [farm, path], work, env=env))
        rows["parallel"].append(timed(["parallel", "-j2"], work, stdin_path=path))
    out = {"tasks": tasks, "runs": runs}
    for name, measured in rows.items():
        wall = statistics.median(m[0] for m in measured)
        out[name] = {"wall_s": wall, "tasks_per_s": tasks / wall, "walls_s": [m[0] for m in measured],
                     "foreign_cores": max(m[1] for m in measured), "loadavg": max(m[2] for m in measured)}
    out["speedup"] = out["farm"]["tasks_per_s"] / out["parallel"]["tasks_per_s"]
    return out


def list_schedule(durations, slots):
    """The makespan of handing `durations` out in their order, each to the first slot to be free,
    with nothing lost between tasks (Graham's list scheduling): what a scheduler that does not know
    the tasks' lengths ahead gets on the file in that order. Not a lower bound (another order can
    end sooner), but the reference for self-scheduling one task at a time."""
    free_at = [0.0] * slots
    for duration in durations:
        heapq.heapreplace(free_at, free_at[0] + duration)
    return max(free_at)


def skewed(farm, work, tasks, seed, runs):
    draw = random.Random(seed)
    # Most tasks short, a few long: 5 ms plus an exponential of mean 40 ms, cut at 200 ms.
    durations = [min(0.2, 0.005 + draw.expovariate(1 / 0.04)) for _ in range(tasks)]
    path = work / "skewed.txt"
    path.write_text("".join(f"sleep {d:.3f}\n" for d in durations))
    ideal = sum(durations) / 8
    env = common.mpi_env(1)
    rows = {"farm": [], "parallel": []}
    for run in range(runs):
        for name, cmd, stdin in (
                ("farm", mpirun(2) + [farm, "--slots", "4", "--joblog", f"farm{run}.log", path], None),
                ("parallel", ["parallel", "-j8", "--joblog", f"parallel{run}.log"], path)):
            log = work / f"{name}{run}.log"
            log.unlink(missing_ok=True)
            wall, load, loadavg = timed(cmd, work, stdin_path=stdin, env=env if name == "farm" else None)
            span, busy, count, runtimes = joblog_span(log)
            rows[name].append({"wall_s": wall, "makespan_s": span, "task_time_s": busy, "logged": count,
                               "list_schedule_of_logged_s": list_schedule(runtimes, 8),
                               "foreign_cores": load, "loadavg": loadavg})
    # sum / 8 is out of reach for one who does not know the lengths: the tasks are whole, and the
    # last ones end unevenly. The in-order list schedule says how far off that is, on the nominal
    # sleeps and on the tasks' logged run times (which include starting /bin/sh and sleep).
    out = {"tasks": tasks, "seed": seed, "ideal_s": ideal, "runs": runs,
           "list_schedule_nominal_s": list_schedule(durations, 8)}
    for name, measured in rows.items():
        span = statistics.median(m["makespan_s"] for m in measured)
        out[name] = {"makespan_s": span, "ratio_to_ideal": span / ideal,
                     "wall_s": statistics.median(m["wall_s"] for m in measured),
                     # the tasks' own time stretches on a loaded machine: the ratio to what they took
                     "ratio_to_measured_ideal": statistics.median(m["makespan_s"] / (m["task_time_s"] / 8)
                                                                  for m in measured),
                     "ratio_to_list_schedule_of_logged": statistics.median(
                         m["makespan_s"] / m["list_schedule_of_logged_s"] for m in measured),
                     "runs": measured}
    return out


def resume(farm, work, tasks):
    markers = work / "markers"
    shutil.rmtree(markers, ignore_errors=True)
    markers.mkdir()
    path = work / "markers.txt"
    path.write_text("".join(f"sleep 0.0{2 + t % 5}; echo d >> markers/{t}.done\n" for t in range(tasks)))
    log = work / "resume.log"
    log.unlink(missing_ok=True)
    env = common.mpi_env(1)
    slots = 2
    process = subprocess.Popen(mpirun(2) + [farm, "--slots", str(slots), "--joblog", log, path], cwd=work,
                               stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)

    def done():
        return {int(p.stem): len(p.read_text().splitlines()) for p in markers.glob("*.done")}

    ranks = []
    while len(ranks) < 2:
        children = Path(f"/proc/{process.pid}/task/{process.pid}/children").read_text().split()
        ranks = [int(c) for c in children
                 if os.path.basename(os.readlink(f"/proc/{c}/exe")) == "wq-farm"]
        time.sleep(0.01)
    while len(done()) < tasks // 2:
        time.sleep(0.005)
    for pid in ranks:
        os.kill(pid, signal.SIGKILL)
    process.wait()
    at_kill = len(done())
    logged = {int(line.split("\t")[0]) - 1 for line in log.read_text().splitlines()[1:]}
    time.sleep(0.5)  # the killed ranks' orphaned tasks end
    subprocess.run(mpirun(2) + [farm, "--slots", str(slots), "--resume", "--joblog", log, path], cwd=work,
                   check=True, stdout=subprocess.DEVNULL, env=env)
    counts = done()
    twice = sorted(t for t, n in counts.items() if n == 2)
    # A task is done once its line is in the joblog: one that had ended but whose result was still on
    # its way to rank 0 was lost with the running ones, so each of the 2 x slots slots may lose two.
    ok = (sorted(counts) == list(range(tasks)) and all(n <= 2 for n in counts.values())
          and not set(twice) & logged and len(twice) <= 2 * 2 * slots)
    return {"tasks": tasks, "finished_at_kill": at_kill, "logged_at_kill": len(logged), "finished": len(counts),
            "ran_twice": twice, "more_than_twice": sorted(t for t, n in counts.items() if n > 2),
            "running_at_kill_max": 2 * 2 * slots, "exactly_once": ok}


def memory(farm, work, tasks):
    path = work / "memory.txt"
    path.write_text("true\n" * tasks)
    wrapper = work / "rss.sh"
    wrapper.write_text(f"#!/bin/sh\nexec /usr/bin/time -f %M -o {work}/rss.$OMPI_COMM_WORLD_RANK {farm} \"$@\"\n")
    wrapper.chmod(0o755)
    wall, load, loadavg = timed(mpirun(2) + [wrapper, "--joblog", "memory.log", path], work, env=common.mpi_env(1))
    rss = [int((work / f"rss.{r}").read_text().split()[-1]) for r in range(2)]
    return {"tasks": tasks, "wall_s": wall, "tasks_per_s": tasks / wall, "peak_rss_mib": [k / 1024 for k in rss],
            "task_file_mib": path.stat().st_size / 2**20, "foreign_cores": load, "loadavg": loadavg}


def markdown(results):
    lines = ["| experiment | wq-farm | GNU parallel | criterion |", "| --- | --- | --- | --- |"]
    if "throughput" in results:
        t = results["throughput"]
        lines.append(f"| {t['tasks']} x `true`, 2 ranks x 1 slot / `-j2` | {t['farm']['tasks_per_s']:.0f} tasks/s "
                     f"({t['farm']['wall_s']:.2f} s) | {t['parallel']['tasks_per_s']:.0f} tasks/s "
                     f"({t['parallel']['wall_s']:.2f} s) | {t['speedup']:.1f}x (>= 5x, >= 1000 tasks/s) |")
    if "skewed" in results:
        s = results["skewed"]
        lines.append(f"| {s['tasks']} skewed sleeps 5-200 ms, 2 x 4 slots / `-j8`: makespan (ideal "
                     f"{s['ideal_s']:.3f} s) | {s['farm']['makespan_s']:.3f} s = {s['farm']['ratio_to_ideal']:.3f}x "
                     f"({s['farm']['ratio_to_measured_ideal']:.3f}x of measured) | {s['parallel']['makespan_s']:.3f} s "
                     f"= {s['parallel']['ratio_to_ideal']:.3f}x | <= 1.05x, <= parallel |")
        lines.append(f"| the same against in-order list scheduling with no time lost between tasks (of the nominal sleeps "
                     f"{s['list_schedule_nominal_s']:.3f} s = {s['list_schedule_nominal_s'] / s['ideal_s']:.3f}x "
                     f"ideal) | {s['farm']['ratio_to_list_schedule_of_logged']:.3f}x that of its logged "
                     f"run times | {s['parallel']['ratio_to_list_schedule_of_logged']:.3f}x | |")
    if "resume" in results:
        r = results["resume"]
        lines.append(f"| SIGKILL at {r['logged_at_kill']}/{r['tasks']} logged, then --resume | "
                     f"{'exactly once' if r['exactly_once'] else 'FAILED'}; twice: {len(r['ran_twice'])}, none of "
                     f"them logged at the kill (at most {r['running_at_kill_max']}) | | every task once, those "
                     f"running twice at most |")
    if "memory" in results:
        m = results["memory"]
        lines.append(f"| {m['tasks']:,} x `true`, 2 ranks: peak RSS rank 0 / 1 | "
                     f"{m['peak_rss_mib'][0]:.0f} / {m['peak_rss_mib'][1]:.0f} MiB, {m['tasks_per_s']:.0f} tasks/s | | "
                     f"task file {m['task_file_mib']:.1f} MiB |")
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--build")
    parser.add_argument("--out", default=str(common.RESULTS / "farm"))
    parser.add_argument("--smoke", action="store_true", help="tiny inputs, no waiting: checks the script")
    parser.add_argument("--only", default="throughput,skewed,resume,memory")
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--throughput-tasks", type=int, default=5000)
    parser.add_argument("--memory-tasks", type=int, default=1_000_000)
    args = parser.parse_args()
    if shutil.which("parallel") is None:
        sys.exit("GNU parallel is missing: apt-get install -y parallel")
    farm = find_farm(args.build)
    if args.smoke:
        common.MAX_WAIT_S = 0
        args.runs, args.throughput_tasks, args.memory_tasks = 1, 300, 2000
    only = args.only.split(",")
    results = {"machine": common.machine()}
    with tempfile.TemporaryDirectory(prefix="farm-bench-") as tmp:
        work = Path(tmp)
        if "throughput" in only:
            common.log("throughput ...")
            results["throughput"] = throughput(farm, work, args.throughput_tasks, args.runs)
        if "skewed" in only:
            common.log("skewed ...")
            results["skewed"] = skewed(farm, work, 40 if args.smoke else 400, 24, args.runs)
        if "resume" in only:
            common.log("resume ...")
            results["resume"] = resume(farm, work, 60 if args.smoke else 400)
        if "memory" in only:
            common.log("memory ...")
            results["memory"] = memory(farm, work, args.memory_tasks)
    out = Path(args.out)
    common.write_json(out / "farm.json", results)
    (out / "farm.md").write_text(markdown(results))
    print(markdown(results))


if __name__ == "__main__":
    main()
