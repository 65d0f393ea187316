#!/usr/bin/python3
"""Stalled and dead ranks at 1024 simulated ranks (wq_simulate --stall over SimGrid), for docs/SCALING.md.

    bench/scripts/sim_stalls.py [--build DIR] [--ranks 1024] [--jobs 1] [--quick]
                                [--out bench/results/sim/stalls.json]

The items: 100 per rank, exponentially distributed with a mean of 10 ms (seed 1), so that an
undisturbed run takes about 1.1 simulated seconds. The disturbances: none; 1 %, 5 % or 10 % of the
ranks (spread evenly, never rank 0) stalled from 0.3 s for 0.55 s (half the run), or dead from
0.55 s on (half the run). Each strategy runs with re-issue on and off (--reissue). The figure of
merit is the efficiency over the live ranks: the work over the rank-seconds that were there until
the last result reached rank 0 (a stall's seconds and a dead rank's after its death do not count),
so 1 is every present rank computing unique items all along; duplicated work (re-issued copies that
lost) lowers it. A run that cannot end (a dead rank's items without re-issue) stops at --time-limit
simulated seconds and is reported as "never ends". Simulated time does not depend on the machine's
load; --jobs runs at once.
"""

import argparse
import concurrent.futures
import json
import subprocess
import sys

from pathlib import Path

from common import REPO, RESULTS, log, write_json

STRATEGIES = [
    ("master_worker/fac2", ["--strategy", "master_worker", "--chunk", "fac2"]),
    ("master_worker/af", ["--strategy", "master_worker", "--chunk", "af"]),
    ("work_stealing", ["--strategy", "work_stealing"]),
    ("adaptive", ["--strategy", "adaptive"]),
    # Rank 0 only coordinating: inline, at 1024 ranks every request waits for rank 0's item in hand
    # (wq_simulate's one thread a rank), which costs more than the rank (1/1024 of the machine).
    ("master_worker/ss dedicated", ["--strategy", "master_worker", "--chunk", "ss", "--coordinator", "dedicated"]),
    ("master_worker/fac2 dedicated",
     ["--strategy", "master_worker", "--chunk", "fac2", "--coordinator", "dedicated"]),
    ("master_worker/af dedicated", ["--strategy", "master_worker", "--chunk", "af", "--coordinator", "dedicated"]),
]
STALL_AT, STALL_FOR, DEAD_AT = 0.3, 0.55, 0.55
SHARES = [0.01, 0.05, 0.10]
TIME_LIMIT = 4.0  # simulated seconds: 3.5 times an undisturbed run
SILENT_RANK_S = 0.5  # simulated: a dead rank is left behind this long after the last result


def stalled_ranks(ranks, share):
    """`share` of the ranks, spread evenly over 1..ranks-1."""
    count = max(1, round(ranks * share))
    return [1 + (i * (ranks - 1)) // count for i in range(count)]


def scenarios(ranks):
    yield "none", []
    for share in SHARES:
        chosen = stalled_ranks(ranks, share)
        yield f"{share:.0%} stalled", [f"{r}:{STALL_AT}:{STALL_FOR}" for r in chosen]
        yield f"{share:.0%} dead", [f"{r}:{DEAD_AT}:inf" for r in chosen]


def run_one(exe, ranks, items, label, arguments, scenario, stalls, reissue):
    command = [str(exe), "--ranks", str(ranks), "--items", str(items), "--cost-model", "exponential:0.01",
               "--seed", "1", "--reissue", reissue, "--time-limit", str(TIME_LIMIT),
               "--silent-rank-s", str(SILENT_RANK_S), "--json", *arguments]
    for stall in stalls:
        command += ["--stall", stall]
    done = subprocess.run(command, capture_output=True, text=True, timeout=1800)
    row = {"config": label, "scenario": scenario, "reissue": reissue, "command": " ".join(command[1:])}
    if done.returncode == 0:
        result = json.loads(done.stdout)
        result.pop("reissue")  # the row's own "on"/"off"
        row.update(result)
    else:
        # The time limit (a run that cannot end), or SimGrid failing while it stops the actors there.
        row["never_ends"] = (done.stderr.strip().splitlines() or ["no output"])[0]
    return row


def table(rows, ranks):
    """The Markdown table of SCALING.md: efficiency over the live ranks, on / off, and duplicates."""
    labels = [label for label, _ in STRATEGIES if any(r["config"] == label for r in rows)]
    names = [name for name, _ in scenarios(ranks)]
    by_key = {(r["config"], r["scenario"], r["reissue"]): r for r in rows}

    def cell(row):
        if row is None:
            return "-"
        if "never_ends" in row:
            return "never ends"
        return f"{row['live_efficiency']:.3f}"

    lines = ["| disturbance | " + " | ".join(labels) + " |", "|---" * (len(labels) + 1) + "|"]
    for name in names:
        cells = []
        for label in labels:
            on, off = by_key.get((label, name, "on")), by_key.get((label, name, "off"))
            duplicates = f" ({on['duplicate_items']} dup.)" if on and "never_ends" not in on else ""
            cells.append(f"{cell(on)}{duplicates} / {cell(off)}")
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--ranks", type=int, default=1024)
    parser.add_argument("--jobs", type=int, default=1)
    parser.add_argument("--quick", action="store_true", help="64 ranks: a smoke run")
    parser.add_argument("--only", help="comma-separated strategy labels to run (default: all)")
    parser.add_argument("--out", default=str(RESULTS / "sim" / "stalls.json"))
    parser.add_argument("--table", metavar="JSON", help="print the table of a saved --out file and exit")
    args = parser.parse_args()
    if args.table:
        saved = json.loads(Path(args.table).read_text())
        print(table(saved["runs"], saved["ranks"]))
        return
    ranks = 64 if args.quick else args.ranks
    items = 100 * ranks
    exe = Path(args.build or REPO / "build") / "tools" / "wq_simulate" / "wq_simulate"
    if not exe.is_file():
        sys.exit(f"sim_stalls: no {exe}: build the target wq_simulate first (or give --build)")
    chosen = args.only.split(",") if args.only else [label for label, _ in STRATEGIES]
    jobs = [(label, arguments, name, stalls, reissue)
            for label, arguments in STRATEGIES if label in chosen
            for name, stalls in scenarios(ranks)
            for reissue in ("on", "off")]
    rows = []
    with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
        futures = [pool.submit(run_one, exe, ranks, items, *job) for job in jobs]
        for future in futures:
            row = future.result()
            log(f"{row['config']:32} {row['scenario']:12} reissue {row['reissue']:3} "
                + ("never ends" if "never_ends" in row else
                   f"live efficiency {row['live_efficiency']:.3f}, {row['duplicate_items']} duplicates"))
            rows.append(row)
    write_json(args.out, {"ranks": ranks, "items": items, "runs": rows})
    print(table(rows, ranks))


if __name__ == "__main__":
    main()
