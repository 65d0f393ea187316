#!/usr/bin/python3
"""libwq's strategies at 2 to 4096 simulated ranks (wq_simulate over SimGrid), for docs/SCALING.md.

    bench/scripts/sim_scaling.py [--build DIR] [--ranks 2,8,...,4096] [--tiles 64] [--jobs 2]
                                 [--quick] [--out bench/results/sim/scaling.json]

The items: a 3840x2160, 64 spp Cornell box split into rows x tiles, costed from a measured cost map
(bench/results/sim/cornell_640x480_64spp_costs.csv: seconds per row of a one-process 640x480 render
at 64 spp, taken by --make-map). Row r of the big image costs what row r * 480 / 2160 of the map cost,
times 3840 / 640 for its six times as many pixels; each of its --tiles tiles gets an equal share. A
tile's result is what the path tracer's row codec sends for a PNG (pathtracer/app/row_codec.hpp,
--row-precision display8, the default): an 8-byte digest and 3 bytes a pixel; --row-precision
linear64 gives the three doubles a pixel (24 bytes, no digest) that it sent before issue 26.

Each configuration (strategy, chunk policy, group size, result size) runs at every rank count of
--ranks on wq_simulate's default cluster (one one-core host per rank, 10 us, 10 Gb/s, the per-message
costs of wq_simulate's defaults or --message-costs). Simulations are deterministic, so they may run
beside other work (--jobs at once). Writes every run's JSON and plots: efficiency against ranks, the
master's messaging share, messages per rank, and the hierarchy's effect.
"""

import argparse
import concurrent.futures
import csv
import json
import subprocess
import sys
import tempfile
from pathlib import Path

from common import REPO, RESULTS, find_build, log, read_costs, run_pathtracer, write_json

SIM_RESULTS = RESULTS / "sim"
MAP = SIM_RESULTS / "cornell_640x480_64spp_costs.csv"
MAP_WIDTH, MAP_HEIGHT, SPP = 640, 480, 64
WIDTH, HEIGHT = 3840, 2160
# Bytes of an item's result at each --row-precision: (fixed, per pixel), as row_codec.hpp encodes a row.
ROW_ENCODING = {"display8": (8, 3), "linear32": (8, 12), "linear64": (0, 24)}

# (label, wq_simulate arguments)
CONFIGS = [
    ("static_block", ["--strategy", "static_block"]),
    ("static_cyclic", ["--strategy", "static_cyclic"]),
    ("master_worker/ss", ["--strategy", "master_worker", "--chunk", "ss"]),
    ("master_worker/fac2", ["--strategy", "master_worker", "--chunk", "fac2"]),
    ("master_worker/af", ["--strategy", "master_worker", "--chunk", "af"]),
    ("work_stealing", ["--strategy", "work_stealing"]),
    ("adaptive", ["--strategy", "adaptive"]),
    # Groups of 64 with a rank 0 that only coordinates: the leaders relay their members' results.
    ("master_worker/ss, groups of 64", ["--strategy", "master_worker", "--chunk", "ss", "--group-size", "64",
                                        "--coordinator", "dedicated"]),
    ("master_worker/fac2, groups of 64", ["--strategy", "master_worker", "--chunk", "fac2", "--group-size", "64",
                                          "--coordinator", "dedicated"]),
    ("master_worker/af, groups of 64", ["--strategy", "master_worker", "--chunk", "af", "--group-size", "64",
                                        "--coordinator", "dedicated"]),
]


def make_map(build):
    """Renders the 640x480 map (one rank, static_block, rows in order) and keeps it in bench/results."""
    exe = build / "pathtracer" / "pathtracer"
    SIM_RESULTS.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "costs.csv"
        run_pathtracer(exe, ["--width", str(MAP_WIDTH), "--height", str(MAP_HEIGHT), "--spp", str(SPP)],
                       strategy="static_block", costs=path)
        rows = sorted(read_costs(path))
    with MAP.open("w", newline="") as f:
        out = csv.writer(f)
        out.writerow(["item", "rank", "seconds"])
        for item, rank, seconds in rows:
            out.writerow([item, rank, f"{seconds:.9f}"])
    log(f"wrote {MAP}: {len(rows)} rows, {sum(s for _, _, s in rows):.3f} s")


def big_image_costs(tiles, path):
    """Writes the 3840x2160 image's items (rows x tiles) as a cost file; returns (items, seconds)."""
    rows = [seconds for _, _, seconds in sorted(read_costs(MAP))]
    if len(rows) != MAP_HEIGHT:
        sys.exit(f"{MAP}: {len(rows)} rows, expected {MAP_HEIGHT}")
    scale = WIDTH / MAP_WIDTH
    total = 0.0
    with path.open("w", newline="") as f:
        out = csv.writer(f)
        item = 0
        for row in range(HEIGHT):
            seconds = rows[row * MAP_HEIGHT // HEIGHT] * scale / tiles
            for _ in range(tiles):
                out.writerow([item, 0, f"{seconds:.12g}"])
                total += seconds
                item += 1
    return item, total


def simulate(exe, args):
    done = subprocess.run([str(exe), "--json", *args], capture_output=True, text=True)
    if done.returncode != 0:
        raise RuntimeError(f"wq_simulate {' '.join(args)}: {done.stderr.strip()}")
    return json.loads(done.stdout)


def plot(results, out_dir, configs, prefix="scaling"):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    def by_config(label):
        runs = sorted((r for r in results if r["label"] == label), key=lambda r: r["ranks"])
        return [r["ranks"] for r in runs], runs

    figures = {
        "efficiency": ("efficiency = work / (P x makespan)", lambda r: r["efficiency"]),
        "master_share": ("rank 0's time spent on messages / makespan", lambda r: r["master"]["messaging_share"]),
        "messages_per_rank": ("messages sent per rank", lambda r: r["messages"] / r["ranks"]),
    }
    for name, (ylabel, value) in figures.items():
        fig, ax = plt.subplots(figsize=(8, 4.8))
        for label in configs:
            ranks, runs = by_config(label)
            if runs:
                ax.plot(ranks, [value(r) for r in runs], marker="o", markersize=3, label=label)
        ax.set_xscale("log", base=2)
        if name == "messages_per_rank":
            ax.set_yscale("log")
        ax.set_xlabel("simulated ranks")
        ax.set_ylabel(ylabel)
        ax.set_title(f"{WIDTH}x{HEIGHT}, {SPP} spp Cornell box, rows x tiles (simulated)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7, ncol=2)
        fig.tight_layout()
        fig.savefig(out_dir / f"{prefix}_{name}.png", dpi=110)
        plt.close(fig)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--ranks", default="2,8,32,128,512,1024,2048,4096")
    parser.add_argument("--tiles", type=int, default=64)
    parser.add_argument("--jobs", type=int, default=2)
    parser.add_argument("--configs", help="comma-separated labels (default: all)")
    parser.add_argument("--extra", action="append", default=[],
                        help="LABEL=ARGS: one more configuration, wq_simulate arguments separated by spaces")
    parser.add_argument("--result-bytes", type=int, help="bytes per item (default: from --row-precision)")
    parser.add_argument("--row-precision", choices=sorted(ROW_ENCODING), default="display8",
                        help="the item's result as the path tracer encodes it (default display8: a PNG's)")
    parser.add_argument("--sim-args", default="--send-overhead 7.5e-7 --receive-overhead 7.5e-7",
                        help="more wq_simulate options for every run (default: the per-message costs "
                             "fitted in docs/SCALING.md)")
    parser.add_argument("--make-map", action="store_true", help="render the 640x480 cost map first (timed: run alone)")
    parser.add_argument("--out", default=str(SIM_RESULTS / "scaling.json"))
    parser.add_argument("--plots", default="scaling", help="the plots' file names begin with this (default scaling)")
    parser.add_argument("--max-ranks", action="append", default=[],
                        help="LABEL=P: run that configuration only up to P ranks (a slow simulation)")
    args = parser.parse_args()
    build = find_build(args.build)
    exe = build / "tools" / "wq_simulate" / "wq_simulate"
    if not exe.exists():
        sys.exit(f"{exe} is missing: configure with SimGrid (libsimgrid-dev) and build wq_simulate")
    if args.make_map or not MAP.exists():
        make_map(build)

    configs = list(CONFIGS)
    for extra in args.extra:
        label, _, rest = extra.partition("=")
        configs.append((label, rest.split()))
    if args.configs:
        wanted = args.configs.split(",")
        configs = [c for c in configs if c[0] in wanted]
    ranks = [int(p) for p in args.ranks.split(",")]
    limits = {label: int(p) for label, _, p in (m.rpartition("=") for m in args.max_ranks)}
    fixed, per_pixel = ROW_ENCODING[args.row_precision]
    result_bytes = args.result_bytes if args.result_bytes is not None else fixed + WIDTH // args.tiles * per_pixel

    SIM_RESULTS.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        costs = Path(tmp) / "costs.csv"
        items, work_s = big_image_costs(args.tiles, costs)
        log(f"{items} items ({HEIGHT} rows x {args.tiles} tiles), {work_s:.1f} s of work, "
            f"{result_bytes} result bytes each")
        jobs = [(label, p, list(cargs) + ["--ranks", str(p), "--costs", str(costs),
                                          "--result-bytes", str(result_bytes), *args.sim_args.split()])
                for label, cargs in configs for p in ranks if p <= limits.get(label, p)]
        results = []
        with concurrent.futures.ThreadPoolExecutor(max_workers=args.jobs) as pool:
            futures = {pool.submit(simulate, exe, a): (label, p, a) for label, p, a in jobs}
            for future in concurrent.futures.as_completed(futures):
                label, p, a = futures[future]
                run = future.result()
                run.update(label=label, args=a)
                results.append(run)
                # after every run, so that a sweep stopped early keeps what it has
                write_json(Path(args.out), {"image": [WIDTH, HEIGHT, SPP], "tiles": args.tiles, "items": items,
                                            "work_s": work_s, "result_bytes": result_bytes, "runs": results,
                                            "complete": False})
                log(f"{label} P={p}: efficiency {run['efficiency']:.3f}, makespan {run['makespan_s']:.4f} s, "
                    f"rank 0 on messages {run['master']['messaging_share']:.2f}")
    results.sort(key=lambda r: ([c[0] for c in configs].index(r["label"]), r["ranks"]))
    write_json(Path(args.out), {"image": [WIDTH, HEIGHT, SPP], "tiles": args.tiles, "items": items,
                                "work_s": work_s, "result_bytes": result_bytes, "runs": results,
                                "complete": True})
    plot(results, Path(args.out).parent, [c[0] for c in configs], args.plots)

    print(f"| configuration | " + " | ".join(f"P={p}" for p in ranks) + " |")
    print("|---|" + "---:|" * len(ranks))
    for label, _ in configs:
        cells = {r["ranks"]: r for r in results if r["label"] == label}
        print(f"| {label} | " + " | ".join(f"{cells[p]['efficiency']:.2f}" if p in cells else "" for p in ranks) + " |")


if __name__ == "__main__":
    main()
