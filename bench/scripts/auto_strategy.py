#!/usr/bin/python3
"""Strategy auto against every fixed choice (issue 28), for docs/BENCHMARKS.md.

    bench/scripts/auto_strategy.py [--build DIR] [--scenes cornell,forest,vista] [--width 640 --height 480
                                   --spp 64] [--runs 5] [--ranks 2] [--sim-ranks 1024 --tiles 64
                                   --speed-spread 0.3 --network fifo] [--skip-real] [--skip-sim]
                                   [--out FILE.json]
                                   [--reprint]

Part 1, real renders at --ranks ranks: for each scene, a first render with --strategy auto --costs F
(no map yet: the default) writes the scene's cost map F; then, round-robin over --runs rounds, the serial
render, every fixed candidate auto considers (master_worker with each parameter-free chunk policy, and
the other strategies) and --strategy auto --costs F, which simulates the candidates on F (rewritten by
every auto render, as a loop's calls would) and renders with its choice. Every checksum must equal the
serial one. A table per scene: each fixed choice's median render phase, auto's, which strategies auto
chose, and auto's time over the best fixed one's (the target: at most 1.03).

Part 2, simulated: wq_simulate --strategy auto on each scene's map split into --tiles tiles per row, at
--sim-ranks ranks with host speeds spread by +-speed-spread: a first run of the default records the
costs, auto estimates the speeds from them, chooses, and the choice runs on the true machine; the table
compares the margin over the default that the simulation predicted with the one the run gave.
Writes bench/results/auto_strategy.json.
"""

import argparse
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

from common import RESULTS, REPO, find_build, find_pathtracer, log, measure_all, run_pathtracer, write_json

SCENES = REPO / "pathtracer" / "scenes"
# What auto simulates (wq::sim::auto_candidates, at equal speeds).
FIXED = [("master_worker", c) for c in ("awf-c", "awf-b", "awf-d", "awf-e", "af", "fac2", "gss", "tss", "mfsc",
                                         "ss")] + [(s, None) for s in ("static_block", "static_cyclic", "random",
                                                                       "work_stealing", "adaptive")]
CHOSE = re.compile(r"strategy auto chose (\S+)(?: with (\S+?))?:")


def scene_image(name, args):
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
    return image + ([] if name == "cornell" else ["--scene", str(SCENES / f"{name}.json")])


def choice_of(run):
    match = CHOSE.search(run.stderr)
    if not match:
        return "default (" + ("skipped" if "skipped" in run.stderr else "no map") + ")"
    return match.group(1) + (f"/{match.group(2)}" if match.group(2) else "")


def real_part(exe, args, results):
    for name in args.scenes.split(","):
        image = scene_image(name, args)
        costs = RESULTS / f"auto_costs_{name}.csv"
        costs.unlink(missing_ok=True)
        first = run_pathtracer(exe, image, strategy="auto", ranks=args.ranks, extra=["--costs", str(costs)])
        log(f"{name}: cost map written by a first auto render ({first.makespan_s:.3f} s)")
        configs = [{"strategy": "serial", "threads": 1}]
        configs += [{"strategy": s, "chunk": c, "ranks": args.ranks, "threads": 1} for s, c in FIXED]
        configs.append({"strategy": "auto", "ranks": args.ranks, "threads": 1, "extra": ["--costs", str(costs)]})
        measured = measure_all(exe, image, configs, args.runs)
        fixed = measured[1:-1]
        auto = measured[-1]
        best = min(fixed, key=lambda m: m.median_s)
        best_label = best.config["strategy"] + (f"/{best.config['chunk']}" if best.config.get("chunk") else "")
        choices = [choice_of(r) for r in auto.runs]
        results["real"][name] = {
            "image": image, "serial_s": measured[0].median_s,
            "fixed": {m.config["strategy"] + (f"/{m.config['chunk']}" if m.config.get("chunk") else ""):
                      {"median_s": m.median_s, "runs_s": [r.makespan_s for r in m.runs], "noisy": m.noisy}
                      for m in fixed},
            "auto": {"median_s": auto.median_s, "runs_s": [r.makespan_s for r in auto.runs], "choices": choices,
                     "notes": [next((l for l in r.stderr.splitlines() if l.startswith("wq: ")), "") for r in auto.runs]},
            "best_fixed": best_label, "ratio": auto.median_s / best.median_s}
        print_real(name, results["real"][name], args)


def print_real(name, entry, args):
    """One scene's table: each fixed choice's median and its ratio to the best of the *other* fixed
    choices, then auto's. The best of 15 medians of noisy runs is lower than any one choice's true
    time (the winner's curse), so that column says how far a fixed choice itself typically lands
    from "the best fixed one": the yardstick for auto's ratio."""
    fixed = entry["fixed"]
    print(f"\n{name}: {args.width}x{args.height} at {args.spp} spp, {args.ranks} ranks; serial "
          f"{entry['serial_s']:.3f} s; render phase, median of {args.runs} (min-max)\n")
    print("| strategy | seconds | over the best of the others |")
    print("|---|---:|---:|")
    over_others = []
    for label, m in fixed.items():
        others = min(o["median_s"] for other, o in fixed.items() if other != label)
        over_others.append(m["median_s"] / others)
        print(f"| {label} | {m['median_s']:.3f} ({min(m['runs_s']):.3f}-{max(m['runs_s']):.3f}) | "
              f"{m['median_s'] / others:.3f} |" + (" noisy" if m["noisy"] else ""))
    a = entry["auto"]
    print(f"| **auto** (chose {', '.join(sorted(set(a['choices'])))}) | {a['median_s']:.3f} "
          f"({min(a['runs_s']):.3f}-{max(a['runs_s']):.3f}) | {entry['ratio']:.3f} |")
    within = sum(1 for r in over_others if r <= 1.03)
    print(f"\nauto / best fixed ({entry['best_fixed']}) = {entry['ratio']:.3f} "
          f"({'within' if entry['ratio'] <= 1.03 else 'OVER'} 3 %); fixed choices within 3 % of the best of the "
          f"others: {within} of {len(fixed)} (median ratio {sorted(over_others)[len(over_others) // 2]:.3f})")


def sim_part(build, args, results):
    exe = build / "tools" / "wq_simulate" / "wq_simulate"
    if not exe.exists():
        sys.exit(f"{exe} is missing: configure with SimGrid (libsimgrid-dev) and build wq_simulate")
    print(f"\nSimulated: {args.sim_ranks} ranks, host speeds 1 +- {args.speed_spread}, each scene's map in "
          f"{args.tiles} tiles a row, the {args.network} network\n")
    print("| scene | default (master_worker/awf-c) | auto's choice | its makespan | shorter by | predicted |")
    print("|---|---:|---|---:|---:|---:|")
    for name in args.scenes.split(","):
        costs = RESULTS / f"auto_costs_{name}.csv"
        if not costs.exists():
            sys.exit(f"{costs} is missing: run part 1 first (or without --skip-real)")
        cmd = [str(exe), "--ranks", str(args.sim_ranks), "--strategy", "auto", "--cost-model",
               f"measured-rows:{costs}", "--tiles", str(args.tiles), "--speed-spread", str(args.speed_spread),
               "--network", args.network, "--json"]
        done = subprocess.run(cmd, capture_output=True, text=True, timeout=7200)
        if done.returncode != 0:
            sys.exit(f"failed: {' '.join(cmd)}\n{done.stderr}")
        out = json.loads(done.stdout)
        a = out["auto"]
        chosen = out["strategy"] + ("" if out["chunk"] == "-" else "/" + out["chunk"])
        print(f"| {name} | {a['default_makespan_s']:.4f} s | {chosen} | {a['makespan_s']:.4f} s | "
              f"{100 * a['gain']:.1f} % | {100 * a['predicted_gain']:.1f} % |")
        results["sim"][name] = {"command": " ".join(cmd[1:]), **out}


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--scenes", default="cornell,forest,vista")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--sim-ranks", type=int, default=1024)
    parser.add_argument("--tiles", type=int, default=64)
    parser.add_argument("--speed-spread", type=float, default=0.3)
    parser.add_argument("--network", default="fifo", choices=["fifo", "sharing"],
                        help="part 2's network model (wq_simulate --network); sharing took over 10 minutes "
                        "for the first scene's 18 simulations at 1024 ranks")
    parser.add_argument("--skip-real", action="store_true", help="reuse the cost maps of an earlier part 1")
    parser.add_argument("--skip-sim", action="store_true")
    parser.add_argument("--out", default=str(RESULTS / "auto_strategy.json"))
    parser.add_argument("--reprint", action="store_true", help="print part 1's tables from --out, run nothing")
    args = parser.parse_args()
    if args.reprint:
        saved = json.loads(Path(args.out).read_text())
        for key in ("width", "height", "spp", "ranks", "runs"):
            setattr(args, key, saved["args"][key])
        for name, entry in saved["real"].items():
            print_real(name, entry, args)
        return
    build = find_build(args.build)
    results = {"args": vars(args), "real": {}, "sim": {}}
    if not args.skip_real:
        real_part(find_pathtracer(build), args, results)
    if not args.skip_sim:
        sim_part(build, args, results)
    log(f"wrote {write_json(Path(args.out), results)}")


if __name__ == "__main__":
    main()
