#!/usr/bin/python3
"""Which chunk policy should master_worker use by default? The candidates side by side in one run,
round-robin: 2 ranks at 256x192, 64 spp, with rank 1 three times slower (--slowdown 1=3; ideal =
serial / (1 + 1/3)) and with equal ranks (ideal = serial / 2). A default must be within 1.15x of the
ideal when slowed and lose nothing against ss with equal ranks.

    bench/scripts/default_policy.py [--build DIR] [--runs 5] [--policies ss,fac2,awf-c,af]

Writes bench/results/default_policy/candidates.json and prints a markdown table.
"""

import argparse
from pathlib import Path

from common import CORES, RESULTS, describe, find_build, find_pathtracer, log, measure_all, snapshot, write_json


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--runs", type=int, default=5)
    parser.add_argument("--policies", default="ss,fac2,awf-c,af")
    parser.add_argument("--factors", default="3,1", help="slowdowns of rank 1 to try (1: equal ranks)")
    parser.add_argument("--out", default=str(RESULTS / "default_policy"))
    args = parser.parse_args()
    exe = snapshot(find_pathtracer(find_build(args.build)), Path(args.out) / "raw" / "bin")
    image = ["--width", "256", "--height", "192", "--spp", "64"]
    policies = args.policies.split(",")
    configs = [{"strategy": "serial", "threads": 1, "cpu": c} for c in range(CORES)]
    factors = [int(f) for f in args.factors.split(",")]
    for factor in factors:
        for policy in policies:
            configs.append({"strategy": "master_worker", "chunk": policy, "ranks": 2, "threads": 1,
                            "extra": ["--slowdown", f"1={factor}"]})
    log(f"== default policy candidates: {' '.join(image)}, {args.runs} runs each")
    ms = measure_all(exe, image, configs, args.runs,
                     progress=lambda i, m: log(f"   {describe(m.config):<50} {m.median_s:7.3f} s"))
    serial_s = min(m.median_s for m in ms[:CORES])
    rows = []
    for m in ms[CORES:]:
        factor = int(m.config["extra"][1].split("=")[1])
        ideal = serial_s / (1 + 1 / factor)
        rows.append({**m.summary(), "factor": factor, "ideal_s": ideal, "x_ideal": m.median_s / ideal})
    ss = {r["factor"]: r["median_s"] for r in rows if r["chunk"] == "ss"}
    write_json(Path(args.out) / "candidates.json", {"image": image, "serial_s": serial_s, "rows": rows})
    print("| policy | slowed 1=3: x ideal | runs s | equal ranks: x ideal | x ss | runs s |")
    print("|---|---:|---|---:|---:|---|")
    for policy in policies:
        slow = next((r for r in rows if r["chunk"] == policy and r["factor"] == 3), None)
        equal = next((r for r in rows if r["chunk"] == policy and r["factor"] == 1), None)
        cells = [policy]
        cells += [f"{slow['x_ideal']:.2f}", str(slow["runs_s"])] if slow else ["", ""]
        cells += ([f"{equal['x_ideal']:.2f}", f"{equal['median_s'] / ss.get(1, equal['median_s']):.3f}",
                   str(equal["runs_s"])] if equal else ["", "", ""])
        print("| " + " | ".join(cells) + " |")
    print(f"serial {serial_s:.3f} s")


if __name__ == "__main__":
    main()
