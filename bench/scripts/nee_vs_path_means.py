#!/usr/bin/env python3
"""The image means of `--integrator nee` against `path` on every shipped scene, at a tiny size
(docs/SCENES.md, "The integrators on any scene"): equal in expectation, so the means should agree
as the sample counts grow; where nee's estimate is heavy-tailed (a light that fills the sky) they
agree only slowly.

    bench/scripts/nee_vs_path_means.py [--build DIR] [--width 16 --height 12] [--path-spp 8192]
                                       [--nee-spp 2048,16384] [--scenes forest,island,...]
                                       [--json bench/results/nee_vs_path_means.json]

Each render writes a PFM (floats, the image before 8-bit rounding; smallpt's clamp to [0, 1] of
each sub-pixel's mean is applied, as in every image); the mean is over every pixel and channel.
Renders are deterministic (counter-based random numbers), so the figures do not depend on the
machine's load, only on the arguments.
"""

import argparse
import json
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import REPO, write_json  # noqa: E402

SCENES = ["cornell", "forest", "island", "nightsky", "overlap", "shapes", "sky", "vista", "wada", "wada2"]


def read_pfm_mean(path):
    """The mean of every value of a colour PFM ('PF'), little- or big-endian by the scale's sign."""
    data = path.read_bytes()
    header_end = 0
    lines = []
    while len(lines) < 3:
        end = data.index(b"\n", header_end)
        lines.append(data[header_end:end].decode().strip())
        header_end = end + 1
    if lines[0] != "PF":
        raise SystemExit(f"{path}: not a colour PFM")
    width, height = (int(v) for v in lines[1].split())
    endian = "<" if float(lines[2]) < 0 else ">"
    count = width * height * 3
    values = struct.unpack(f"{endian}{count}f", data[header_end:header_end + 4 * count])
    return sum(values) / count


def render_mean(exe, scene, width, height, spp, integrator, folder):
    out = folder / f"{scene}_{integrator}_{spp}.pfm"
    subprocess.run([str(exe), "--scene", str(REPO / "pathtracer" / "scenes" / f"{scene}.json"), "--width", str(width),
                    "--height", str(height), "--spp", str(spp), "--integrator", integrator, "--output", str(out),
                    "--quiet"], check=True)
    return read_pfm_mean(out)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build", default=str(REPO / "build"))
    parser.add_argument("--width", type=int, default=16)
    parser.add_argument("--height", type=int, default=12)
    parser.add_argument("--path-spp", type=int, default=8192)
    parser.add_argument("--nee-spp", default="2048,16384")
    parser.add_argument("--scenes", default=",".join(SCENES))
    parser.add_argument("--json", default=str(REPO / "bench" / "results" / "nee_vs_path_means.json"))
    args = parser.parse_args()
    exe = Path(args.build) / "pathtracer" / "pathtracer"
    if not exe.is_file():
        sys.exit(f"nee_vs_path_means: no {exe}: build the path tracer first (or give --build)")
    nee_spp = [int(v) for v in args.nee_spp.split(",")]
    rows = []
    print(f"| scene | path mean ({args.path_spp} spp) | " + " | ".join(f"nee {n} spp / path" for n in nee_spp) + " |")
    print("|---|---:|" + "---:|" * len(nee_spp))
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for scene in args.scenes.split(","):
            reference = render_mean(exe, scene, args.width, args.height, args.path_spp, "path", folder)
            ratios = {n: render_mean(exe, scene, args.width, args.height, n, "nee", folder) / reference
                      for n in nee_spp}
            rows.append({"scene": scene, "path_mean": reference, "nee_over_path": ratios})
            print(f"| {scene} | {reference:.5f} | " + " | ".join(f"{ratios[n]:.4f}" for n in nee_spp) + " |")
    write_json(args.json, {"width": args.width, "height": args.height, "path_spp": args.path_spp,
                           "nee_spp": nee_spp, "scenes": rows,
                           "command": " ".join(["bench/scripts/nee_vs_path_means.py", *sys.argv[1:]])})


if __name__ == "__main__":
    main()
