#!/usr/bin/python3
"""Render-phase speedup of every strategy at 2 ranks against the serial renderer, in one run.

    bench/scripts/render_speedup.py [--build DIR] [--width 512 --height 384 --spp 64] [--runs 3] [--ranks 2]
                                    [--scene pathtracer/scenes/wada.json] [--out FILE.json]

For each configuration the render is repeated --runs times and the median render-phase wall time is
used (the pathtracer's --stats wall_s, the slowest rank's). Every parallel image's checksum must equal
the serial one. Prints a table and writes bench/results/render_speedup.json. report.py measures the
same configurations (and more) as part of its sweep; this script is the quick way to the one figure.
"""

import argparse
from pathlib import Path

from common import RESULTS, chunk_spec, find_build, find_pathtracer, log, measure, write_json

CONFIGS = [
    ("static_block", None), ("static_cyclic", None), ("random", None),
    ("master_worker", "ss"), ("master_worker", "gss"), ("master_worker", "tss"), ("master_worker", "fac2"),
    ("master_worker", "awf-b"), ("master_worker", "af"), ("work_stealing", None), ("adaptive", None),
]


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--width", type=int, default=512)
    parser.add_argument("--height", type=int, default=384)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--scene", help="scene file (default: the built-in Cornell box)")
    parser.add_argument("--out", default=str(RESULTS / "render_speedup.json"))
    args = parser.parse_args()
    exe = find_pathtracer(find_build(args.build))
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
    if args.scene:
        image += ["--scene", str(Path(args.scene).resolve())]

    serial = measure(exe, image, {"strategy": "serial", "threads": 1}, args.runs)
    reference = serial.runs[0].checksum
    print(f"serial: {serial.median_s:.3f} s (median of {len(serial.runs)}), checksum {reference}"
          + ("  NOISY" if serial.noisy else ""))
    print(f"{'strategy':<16}{'chunk':<8}{'time s':>9}{'speedup':>9}{'chunks':>8}  checksum")
    rows = []
    for strategy, chunk in CONFIGS:
        chunk = chunk and chunk_spec(chunk, args.ranks)
        config = {"strategy": strategy, "chunk": chunk, "ranks": args.ranks, "threads": 1}
        m = measure(exe, image, config, args.runs, reference_checksum=reference)
        row = m.summary()
        row["speedup"] = serial.median_s / m.median_s
        rows.append(row)
        print(f"{strategy:<16}{chunk or '-':<8}{m.median_s:>9.3f}{row['speedup']:>9.3f}{row['chunks']:>8}  equal"
              + ("  NOISY" if m.noisy else ""))
    path = write_json(Path(args.out), {"image": image, "serial_s": serial.median_s,
                                       "serial_runs_s": [r.makespan_s for r in serial.runs],
                                       "checksum": reference, "rows": rows})
    log(f"wrote {path}")


if __name__ == "__main__":
    main()
