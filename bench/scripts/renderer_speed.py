#!/usr/bin/python3
"""The renderer's speed on ONE core against smallpt, per x86-64 level and kernel, and the image error of
the two integrators at equal time: one table, one run.

    bench/scripts/renderer_speed.py [--smallpt BINARY] [--build DIR] [--levels x86-64,...,x86-64-v4]
                                    [--width 256 --height 192 --spp 64] [--runs 5] [--no-build]
                                    [--ref-width 128 --ref-height 96 --ref-spp 16384] [--budget-s 4]
                                    [--markdown FILE] [--json FILE]

Speed (every run --threads 1 --strategy serial, at --width x --height and --spp):

- smallpt: Kevin Beason's smallpt.cpp with w, h set to --width, --height (256x192 by default), built
  `g++ -O3 smallpt.cpp -o smallpt` WITHOUT -fopenmp, so that it uses one core. Its code is not part of
  this repository. It is run as `BINARY <spp>` in a fresh temporary folder; the image.ppm it writes
  must be P3 of --width x --height. It has no render time of its own, so its whole process is timed
  (its start-up is negligible). Without --smallpt its row and the "x smallpt" ratios are left out.
- for each level of --levels: `--kernel scalar` (one path at a time: the renderer as it was before the
  SIMD work) and `--kernel packet` (the default), both `--integrator path`, from a build of the
  `pathtracer` target alone with PT_ARCH=<level> in <repo>/build-arch/<level>:
      cmake -S <repo> -B <repo>/build-arch/<level> -G Ninja -DCMAKE_BUILD_TYPE=Release -DPT_ARCH=<level>
            -DWQ_BUILD_TESTS=OFF -DWQ_BUILD_BENCHMARKS=OFF -DWQ_BUILD_EXAMPLES=OFF
      cmake --build <repo>/build-arch/<level> --target pathtracer [-j N]
  All builds come first, before any timing (a build never overlaps a timing); --no-build reuses the
  folders as they are (their CMakeCache.txt must say PT_ARCH=<level>). The default --levels are the
  four levels up to the highest this CPU runs, which cmake/pt_arch_probe.cpp (compiled with g++ and
  run) tells, as PT_ARCH=auto does; /proc/cpuinfo's flags only if that fails.
- `--integrator nee` with the default build (--build, default <repo>/build), whose PT_ARCH level is
  read from its CMakeCache.txt. When that level is not among --levels, a path/packet row of the
  default build is added too, so that nee has a path row of its own build to be compared with.

Every executable is copied to a private folder first, so that a rebuild of a build folder during the
run does not change the program measured halfway. Each configuration runs --runs times, round-robin
(all configurations once, then all again, ...), so that slow spells of this shared VM hit every row
alike; the table gives the median and the range (min-max). Before each run the script waits (up to
--max-wait-s) until other processes use at most 0.25 cores, and it records their load during the run.

Our render time is the render phase: the --stats "wall_s" of the single rank (no program start-up,
no image output), the same figure that stderr's "pathtracer: rendered WxH at N spp, serial on 1 rank
x 1 thread, in T s" shows rounded to ms. The script reads both and checks that they agree, that the
stderr line names the requested size, spp and thread count, that --stats counts W*H*spp samples, and
that the exit status is 0. Columns: samples/s = W*H*spp / time (smallpt renders W*H*spp samples too:
4 sub-pixels x spp/4), rays/s = --stats "rays" / time, x smallpt = our samples/s over smallpt's, and
the --checksum of the image: every path row (any level, either kernel) must give the same image
(a mismatch fails the run, after the table is printed); nee gives a different image.

Equal-time error (after the speed runs), at --ref-width x --ref-height (default 128x96):

- a reference: `--integrator path --kernel packet` at --ref-spp (default 16384) with all threads of the
  machine, by the default build, written as PFM and cached in
  <repo>/build-arch/reference-<w>x<h>-<spp>.pfm (with a .json beside it naming how it was made);
  reused when present (--fresh-reference renders it again).
- then on one thread for path (packet, default build) and nee: a short render measures the time per
  sample, the spp (a multiple of 4) is chosen so that the render takes about --budget-s (default
  4 s), and that render's PFM is compared with the reference: RMSE over all pixels and channels of
  the linear values (all in [0, 1]: smallpt clamps every sub-pixel), efficiency = 1 / (RMSE^2 x time),
  and nee's efficiency over path's.
  The sampler is keyed by pixel and sample index, so the path render's samples are the first ones of
  the reference's: its measured error is that of N against M samples, sigma^2 (1/N - 1/M), while nee's
  (independent bounces) includes the reference's own noise, sigma^2 / M. The notes under the table
  give that noise's estimate and the ratio with it taken out (an estimate: it assumes that variance
  falls as 1/spp); raise --ref-spp when it is not small against nee's error.

Output: the Markdown (the command line that produced it at the top) on stdout and in --markdown FILE;
--json FILE holds every single run with its exact command, the builds, the reference, the machine
(CPU model from /proc/cpuinfo, cores, `uptime` at the start and the end). Progress goes to stderr.

The full benchmark, alone on the machine (~3 min of timing with the defaults, plus ~1 min of build per level and
a ~1 min reference the first time):

    bench/scripts/renderer_speed.py --smallpt /path/to/smallpt \\
        --markdown bench/results/renderer_speed.md --json bench/results/renderer_speed.json

Exit status: 0 done, 1 a failure (a build, a render, unparsable output, a checksum mismatch),
2 bad arguments (including a --smallpt binary that renders another size).
"""

import argparse
import json
import math
import os
import re
import shlex
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from common import (CORES, MAX_WAIT_S, NOISY_CORES, REPO, _children_cpu_s, _cpu_busy_s, log, median, mpi_env,
                    snapshot, wait_for_quiet, write_json)

LEVELS = ["x86-64", "x86-64-v2", "x86-64-v3", "x86-64-v4"]
ARCH_ROOT = REPO / "build-arch"
PROBE = REPO / "cmake" / "pt_arch_probe.cpp"
# /proc/cpuinfo flags per level beyond the previous one (the psABI's lists; lzcnt, "abm", is left out
# of v3 because virtual machines often hide it from /proc/cpuinfo although the CPU has it).
LEVEL_FLAGS = {
    "x86-64-v2": {"cx16", "lahf_lm", "popcnt", "sse4_1", "sse4_2", "ssse3"},
    "x86-64-v3": {"avx", "avx2", "bmi1", "bmi2", "f16c", "fma", "movbe", "xsave"},
    "x86-64-v4": {"avx512f", "avx512bw", "avx512cd", "avx512dq", "avx512vl"},
}
RUN_TIMEOUT_S = 3600
STDERR_LINE = re.compile(r"pathtracer: (?:rendered|wrote '.*',) (\d+)x(\d+) at (\d+) spp, serial on 1 rank x "
                         r"(\d+) threads?, in ([0-9.]+) s")


# Private copies of the executables (see main()) -> the files they were copied from, for the commands
# recorded, which name the originals.
ORIGINALS = {}


class Failure(Exception):
    """Something failed: exit status 1."""


class BadArguments(Exception):
    """The arguments cannot work: exit status 2."""


# ---- The machine ----------------------------------------------------------------------------------

def cpu_model():
    """The CPU's "model name" in /proc/cpuinfo."""
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return "unknown"


def uptime():
    """`uptime`'s line (the load averages), or os.getloadavg() if there is no uptime."""
    try:
        return subprocess.run(["uptime"], capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "load average: " + ", ".join(f"{x:.2f}" for x in os.getloadavg())


def git_state():
    """The checkout's commit and whether tracked files differ from it; read-only (no index refresh)."""
    env = dict(os.environ, GIT_OPTIONAL_LOCKS="0")
    try:
        head = subprocess.run(["git", "-C", str(REPO), "rev-parse", "HEAD"], capture_output=True, text=True,
                              env=env, timeout=30).stdout.strip()
        changed = subprocess.run(["git", "-C", str(REPO), "status", "--porcelain", "--untracked-files=no"],
                                 capture_output=True, text=True, env=env, timeout=30).stdout.split("\n")
        return {"commit": head, "modified_files": [line[3:] for line in changed if line.strip()]}
    except (OSError, subprocess.SubprocessError):
        return {}


def highest_level():
    """The highest x86-64 level this CPU runs and how that was found: cmake/pt_arch_probe.cpp compiled
    with g++ and run (GCC's CPUID tables, as PT_ARCH=auto decides), else /proc/cpuinfo's flags."""
    gxx = shutil.which("g++")
    if gxx and PROBE.exists():
        with tempfile.TemporaryDirectory() as tmp:
            probe = Path(tmp) / "pt_arch_probe"
            built = subprocess.run([gxx, "-O0", str(PROBE), "-o", str(probe)], capture_output=True, text=True)
            if built.returncode == 0:
                out = subprocess.run([str(probe)], capture_output=True, text=True).stdout.strip()
                if out in LEVELS:
                    return out, f"{PROBE.relative_to(REPO)} (g++)"
    flags = set()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("flags"):
                flags = set(line.split(":", 1)[1].split())
                break
    except OSError:
        pass
    level = "x86-64"
    for candidate in LEVELS[1:]:
        if not LEVEL_FLAGS[candidate] <= flags:
            break
        level = candidate
    return level, "/proc/cpuinfo flags"


def cmake_cache_value(build, key):
    """KEY's value in build/CMakeCache.txt, or None."""
    cache = Path(build) / "CMakeCache.txt"
    if not cache.exists():
        return None
    for line in cache.read_text(errors="replace").splitlines():
        if line.startswith(key + ":"):
            return line.split("=", 1)[1].strip()
    return None


# ---- Builds ---------------------------------------------------------------------------------------

def build_commands(level, jobs):
    """The configure and build commands of the pathtracer for one level, and its folder."""
    folder = ARCH_ROOT / level
    configure = ["cmake", "-S", str(REPO), "-B", str(folder), "-G", "Ninja", "-DCMAKE_BUILD_TYPE=Release",
                 f"-DPT_ARCH={level}", "-DWQ_BUILD_TESTS=OFF", "-DWQ_BUILD_BENCHMARKS=OFF", "-DWQ_BUILD_EXAMPLES=OFF"]
    build = ["cmake", "--build", str(folder), "--target", "pathtracer"] + (["-j", str(jobs)] if jobs else [])
    return folder, configure, build


def build_level(level, jobs):
    """Configures and builds the pathtracer for `level` in build-arch/<level>; the log goes to
    build-arch/<level>.log. Returns a record of the build; raises Failure when a step fails."""
    folder, configure, build = build_commands(level, jobs)
    ARCH_ROOT.mkdir(parents=True, exist_ok=True)
    log_path = ARCH_ROOT / f"{level}.log"
    start = time.monotonic()
    with open(log_path, "w") as out:
        for cmd in (configure, build):
            log(f"   $ {shlex.join(cmd)}")
            out.write(f"$ {shlex.join(cmd)}\n")
            out.flush()
            done = subprocess.run(cmd, stdout=out, stderr=subprocess.STDOUT)
            if done.returncode != 0:
                out.close()
                tail = "\n".join(log_path.read_text(errors="replace").splitlines()[-30:])
                raise Failure(f"the build for PT_ARCH={level} failed (exit status {done.returncode}) in "
                              f"{shlex.join(cmd)}\n{tail}\n(whole log: {log_path})")
    return {"level": level, "folder": str(folder), "commands": [shlex.join(configure), shlex.join(build)],
            "seconds": round(time.monotonic() - start, 1), "log": str(log_path)}


def arch_pathtracer(level):
    """build-arch/<level>/pathtracer/pathtracer, checked to exist and to be built for `level`."""
    folder = ARCH_ROOT / level
    exe = folder / "pathtracer" / "pathtracer"
    if not exe.exists():
        raise Failure(f"{exe} does not exist: run without --no-build to build it")
    cached = cmake_cache_value(folder, "PT_ARCH")
    if cached != level:
        raise Failure(f"{folder}/CMakeCache.txt has PT_ARCH={cached}, not {level}: run without --no-build")
    return exe


# ---- Running the programs -------------------------------------------------------------------------

def _own_cpu_s():
    """CPU time of this script itself, which is no other user's load."""
    t = os.times()
    return t.user + t.system


def shown(cmd):
    """cmd as a shell line, naming the original executables rather than their private copies."""
    text = shlex.join(cmd)
    for copy, original in ORIGINALS.items():
        text = text.replace(copy, original)
    return text


def private_copy(exe, folder):
    """A private copy of exe in folder (common.snapshot), remembered in ORIGINALS."""
    copy = snapshot(exe, folder)
    ORIGINALS[str(copy)] = str(exe)
    return copy


def timed(cmd, env, cwd=None, max_wait_s=MAX_WAIT_S):
    """Runs cmd once after waiting for a quiet machine. Returns (CompletedProcess, record) with the
    process's wall time, its CPU time, other processes' load before and during it."""
    load_before = wait_for_quiet(max_wait_s=max_wait_s)
    busy0, ours0, self0, t0 = _cpu_busy_s(), _children_cpu_s(), _own_cpu_s(), time.monotonic()
    try:
        done = subprocess.run(cmd, env=env, cwd=cwd, capture_output=True, text=True, timeout=RUN_TIMEOUT_S)
    except FileNotFoundError:
        raise Failure(f"cannot run {cmd[0]}: no such program")
    except subprocess.TimeoutExpired:
        raise Failure(f"timed out after {RUN_TIMEOUT_S} s: {shown(cmd)}")
    wall = time.monotonic() - t0
    cpu = _children_cpu_s() - ours0
    foreign = max(0.0, ((_cpu_busy_s() - busy0) - cpu - (_own_cpu_s() - self0)) / max(wall, 1e-9))
    return done, {"process_s": round(wall, 6), "cpu_s": round(cpu, 4), "foreign_cores": round(foreign, 3),
                  "load_before": round(load_before, 3)}


def pinned(cmd, cpu):
    """cmd under `taskset -c cpu` when a core is given."""
    return ["taskset", "-c", str(cpu), *cmd] if cpu is not None else cmd


def run_ours(exe, width, height, spp, threads=1, flags=(), output=None, cpu=None, max_wait_s=MAX_WAIT_S):
    """One serial render of our pathtracer; checks its exit status, its stderr line and its --stats.
    Returns the run's record: time_s (--stats wall_s), the stderr time, samples, rays, checksum, ...."""
    with tempfile.TemporaryDirectory() as tmp:
        stats_path = Path(tmp) / "stats.json"
        cmd = [str(exe), "--width", str(width), "--height", str(height), "--spp", str(spp), "--threads", str(threads),
               "--strategy", "serial", *flags, "--checksum", "--stats", str(stats_path)]
        if output:
            cmd += ["--output", str(output)]
        cmd = pinned(cmd, cpu)
        done, record = timed(cmd, mpi_env(threads), cwd=tmp, max_wait_s=max_wait_s)
        line = shown(cmd).replace(str(stats_path), "STATS.json")
        if done.returncode != 0:
            raise Failure(f"exit status {done.returncode}: {line}\n{done.stderr.strip()}")
        lines = [m for m in (STDERR_LINE.search(l) for l in done.stderr.splitlines()) if m]
        if not lines:
            raise Failure(f"no 'pathtracer: rendered ...' line on stderr of {line}:\n{done.stderr.strip()}")
        w, h, n, t, stderr_s = lines[-1].groups()
        if (int(w), int(h), int(n), int(t)) != (width, height, spp, threads):
            raise Failure(f"{line} rendered {w}x{h} at {n} spp on {t} thread(s), not "
                          f"{width}x{height} at {spp} spp on {threads}")
        checksums = [l.split()[1] for l in done.stdout.splitlines() if l.startswith("checksum:") and len(l.split()) > 1]
        if not checksums:
            raise Failure(f"no 'checksum:' line on stdout of {line}:\n{done.stdout.strip()}")
        try:
            stats = json.loads(stats_path.read_text())
            wall_s, samples, rays = (float(stats[0]["wall_s"]), int(stats[0]["samples"]), int(stats[0]["rays"]))
        except (OSError, ValueError, LookupError, TypeError) as e:
            raise Failure(f"unreadable --stats of {line}: {e}")
        if len(stats) != 1:
            raise Failure(f"--stats of {line} has {len(stats)} ranks, not 1")
    if samples != width * height * spp:
        raise Failure(f"{line} counted {samples} samples, not {width}x{height}x{spp} = {width * height * spp}")
    if abs(float(stderr_s) - wall_s) > max(0.0015, 0.01 * wall_s):
        raise Failure(f"{line}: stderr says {stderr_s} s, --stats wall_s {wall_s} s")
    record.update(command=line, time_s=wall_s, stderr_s=float(stderr_s), samples=samples, rays=rays,
                  checksum=checksums[-1])
    return record


def read_ppm_header(path):
    """(magic, width, height, maxval) of a PPM file's header (comments skipped)."""
    tokens = []
    with open(path, "rb") as f:
        data = f.read(4096)
    for line in data.split(b"\n"):
        line = line.split(b"#", 1)[0]
        tokens += line.split()
        if len(tokens) >= 4:
            break
    if len(tokens) < 4:
        raise ValueError("short header")
    return tokens[0].decode(errors="replace"), int(tokens[1]), int(tokens[2]), int(tokens[3])


def run_smallpt(exe, width, height, spp, cpu=None, max_wait_s=MAX_WAIT_S):
    """One run of smallpt (`exe <spp>`) in a fresh temporary folder, its whole process timed; checks
    its exit status and that it wrote a P3 image.ppm of width x height (else BadArguments)."""
    with tempfile.TemporaryDirectory() as tmp:
        cmd = pinned([str(exe), str(spp)], cpu)
        done, record = timed(cmd, dict(os.environ, OMP_NUM_THREADS="1"), cwd=tmp, max_wait_s=max_wait_s)
        if done.returncode != 0:
            raise Failure(f"smallpt failed (exit status {done.returncode}): {shown(cmd)}\n{done.stderr[-2000:]}")
        image = Path(tmp) / "image.ppm"
        if not image.exists():
            raise Failure(f"{shown(cmd)} wrote no image.ppm: is {exe} smallpt?")
        try:
            magic, w, h, _ = read_ppm_header(image)
        except (OSError, ValueError) as e:
            raise Failure(f"unreadable image.ppm of {shown(cmd)}: {e}")
        if magic != "P3" or (w, h) != (width, height):
            raise BadArguments(f"{exe} wrote a {magic} {w}x{h} image.ppm: the smallpt binary must render "
                               f"{width}x{height}; build smallpt.cpp with w={width}, h={height}")
        said = re.findall(r"Rendering \((\d+) spp\)", done.stderr)
        if said and int(said[-1]) != spp:
            raise Failure(f"{shown(cmd)} rendered at {said[-1]} spp, not {spp}")
    record.update(command=shown(cmd), time_s=record["process_s"], samples=width * height * spp)
    return record


# ---- Images ---------------------------------------------------------------------------------------

def read_pfm(path):
    """A Portable FloatMap as a float64 numpy array (height, width, 3), top row first. Little-endian
    when the scale is negative; the file's rows go from the bottom to the top."""
    import numpy as np
    data = Path(path).read_bytes()
    pos, tokens = 0, []
    while len(tokens) < 4:
        while pos < len(data) and data[pos:pos + 1].isspace():
            pos += 1
        start = pos
        while pos < len(data) and not data[pos:pos + 1].isspace():
            pos += 1
        if start == pos:
            raise Failure(f"{path}: truncated PFM header")
        tokens.append(data[start:pos].decode(errors="replace"))
    pos += 1  # the single whitespace character before the data
    magic, width, height, scale = tokens[0], int(tokens[1]), int(tokens[2]), float(tokens[3])
    channels = {"PF": 3, "Pf": 1}.get(magic)
    if channels is None:
        raise Failure(f"{path}: not a PFM file (magic {magic!r})")
    count = width * height * channels
    if len(data) - pos != 4 * count:
        raise Failure(f"{path}: {len(data) - pos} bytes of data, not {4 * count} for {width}x{height}x{channels}")
    pixels = np.frombuffer(data, dtype="<f4" if scale < 0 else ">f4", count=count, offset=pos)
    return pixels.reshape(height, width, channels)[::-1].astype(np.float64)


def rmse(image, reference):
    """Root mean square difference over all pixels and channels."""
    import numpy as np
    if image.shape != reference.shape:
        raise Failure(f"image {image.shape} and reference {reference.shape} differ in size")
    return float(np.sqrt(np.mean((image - reference) ** 2)))


def sha256(path):
    """The SHA-256 of a file, in hex."""
    import hashlib
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def reference_image(exe, width, height, spp, fresh):
    """The reference PFM (path, packet, all threads), rendered once and cached in build-arch/ with a
    .json beside it. Returns (path, record); record["stale"] when the cached one was rendered by
    another pathtracer executable than exe (the image may still be the same)."""
    path = ARCH_ROOT / f"reference-{width}x{height}-{spp}.pfm"
    about = path.with_suffix(".json")
    if path.exists() and not fresh:
        try:
            record = json.loads(about.read_text())
        except (OSError, ValueError):
            record = {}
        record.update(file=str(path), reused=True, stale=record.get("executable_sha256") != sha256(exe))
        log(f"== reference: reusing {path}" + (" (rendered by another pathtracer executable)" if record["stale"] else ""))
        return path, record
    ARCH_ROOT.mkdir(parents=True, exist_ok=True)
    log(f"== reference: path/packet {width}x{height} at {spp} spp on {CORES} threads -> {path}")
    partial = path.with_name(path.stem + ".partial.pfm")
    record = run_ours(exe, width, height, spp, threads=CORES, flags=("--integrator", "path", "--kernel", "packet"),
                      output=partial, max_wait_s=0)  # not a timing: no need to wait for a quiet machine
    partial.replace(path)
    record["command"] = record["command"].replace(str(partial), str(path))
    record.update(executable=ORIGINALS.get(str(exe), str(exe)), executable_sha256=sha256(exe),
                  date=time.strftime("%Y-%m-%d %H:%M"), git=git_state())
    write_json(about, record)
    record.update(file=str(path), reused=False, stale=False)
    log(f"   {record['time_s']:.2f} s, checksum {record['checksum']}")
    return path, record


def equal_time(exe, reference, width, height, budget_s, cpu, max_wait_s):
    """For path (packet) and nee on one thread: a short render gives the time per sample, then a render
    of about budget_s is compared with the reference. Returns one dict per integrator."""
    import numpy as np
    ref = read_pfm(reference)
    if ref.shape != (height, width, 3):
        raise Failure(f"{reference} is {ref.shape[1]}x{ref.shape[0]}, not {width}x{height}")
    if ref.min() < 0 or ref.max() > 1:
        log(f"   warning: the reference has values outside [0, 1] ({ref.min():g} to {ref.max():g})")
    results = []
    for name, flags in (("path", ("--integrator", "path", "--kernel", "packet")), ("nee", ("--integrator", "nee"))):
        pilots, spp = [], 4
        while True:
            pilot = run_ours(exe, width, height, spp, flags=flags, cpu=cpu, max_wait_s=max_wait_s)
            pilots.append(pilot)
            per_spp = pilot["time_s"] / spp
            if pilot["time_s"] >= min(0.25, budget_s / 8) or spp >= 1 << 20:
                break
            spp = max(spp * 2, 4 * math.ceil(min(0.25, budget_s / 8) / max(per_spp, 1e-9) / 4))
        chosen = max(4, 4 * round(budget_s / max(per_spp, 1e-12) / 4))
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / f"{name}.pfm"
            final = run_ours(exe, width, height, chosen, flags=flags, output=out, cpu=cpu, max_wait_s=max_wait_s)
            final["command"] = final["command"].replace(str(out), f"{name}.pfm")
            image = read_pfm(out)
        error = rmse(image, ref)
        results.append({"integrator": name, "flags": list(flags), "spp": chosen, "time_s": final["time_s"],
                        "rmse": error, "efficiency": 1.0 / (error * error * final["time_s"]) if error > 0 else math.inf,
                        "value_range": [float(np.min(image)), float(np.max(image))], "run": final,
                        "pilots": pilots})
        log(f"   {name}: {chosen} spp in {final['time_s']:.3f} s, RMSE {error:.5f}")
    return results


# ---- The measurement ------------------------------------------------------------------------------

def configurations(args, default_exe, default_level, level_exes, smallpt):
    """The rows, in the order of the table and of every round."""
    configs = []
    if smallpt:
        configs.append({"label": "smallpt (g++ -O3, 1 core)", "kind": "smallpt", "exe": smallpt, "level": "-"})
    for level in args.levels:
        for kernel in ("scalar", "packet"):
            configs.append({"label": f"path, {kernel} kernel", "kind": "ours", "exe": level_exes[level],
                            "level": level, "build": str(ARCH_ROOT / level),
                            "flags": ["--integrator", "path", "--kernel", kernel]})
    default_label = f"{default_level} (default build)"
    if default_level.split(" = ")[-1] not in args.levels:
        configs.append({"label": "path, packet kernel", "kind": "ours", "exe": default_exe, "level": default_label,
                        "build": str(args.build), "flags": ["--integrator", "path", "--kernel", "packet"]})
    configs.append({"label": "nee", "kind": "ours", "exe": default_exe, "level": default_label,
                    "build": str(args.build), "flags": ["--integrator", "nee"]})
    return configs


def measure(configs, args):
    """Runs every configuration args.runs times, round-robin; each config gets a list 'runs'."""
    for c in configs:
        c["runs"] = []
    for round_ in range(args.runs):
        for c in configs:
            if c["kind"] == "smallpt":
                run = run_smallpt(c["exe"], args.width, args.height, args.spp, args.cpu, args.max_wait_s)
            else:
                run = run_ours(c["exe"], args.width, args.height, args.spp, flags=c["flags"], cpu=args.cpu,
                               max_wait_s=args.max_wait_s)
            c["runs"].append(run)
            log(f"   round {round_ + 1}/{args.runs}: {c['label']:<26} {c['level']:<32} {run['time_s']:8.3f} s"
                + (f"  (others used {run['foreign_cores']:.2f} cores)" if run["foreign_cores"] > NOISY_CORES else ""))
    return configs


def summarize(configs, width, height, spp):
    """Medians, ranges and rates of every configuration, the ratios to smallpt, and the checks of the
    checksums. Returns (rows, problems, fatal): fatal ones make the run fail after its output."""
    problems, fatal = [], []
    samples = width * height * spp
    smallpt_rate = None
    rows = []
    for c in configs:
        times = [r["time_s"] for r in c["runs"]]
        t = median(times)
        row = {"label": c["label"], "level": c["level"], "kind": c["kind"], "flags": c.get("flags", []),
               "median_s": t, "min_s": min(times), "max_s": max(times), "samples_per_s": samples / t,
               "noisy_runs": sum(r["foreign_cores"] > NOISY_CORES or r["load_before"] > NOISY_CORES for r in c["runs"])}
        if c["kind"] == "smallpt":
            smallpt_rate = row["samples_per_s"]
            row["cpu_per_wall"] = median([r["cpu_s"] / r["process_s"] for r in c["runs"]])
            if row["cpu_per_wall"] > 1.3:
                problems.append(f"smallpt used {row['cpu_per_wall']:.1f} cores: build it without -fopenmp")
        else:
            rays = {r["rays"] for r in c["runs"]}
            sums = {r["checksum"] for r in c["runs"]}
            if len(rays) > 1 or len(sums) > 1:
                fatal.append(f"{c['label']} at {c['level']}: runs differ (rays {sorted(rays)}, checksums {sorted(sums)})")
            row.update(rays=c["runs"][0]["rays"], rays_per_s=median([r["rays"] / r["time_s"] for r in c["runs"]]),
                       checksum=c["runs"][0]["checksum"])
        rows.append(row)
    for row in rows:
        row["x_smallpt"] = row["samples_per_s"] / smallpt_rate if smallpt_rate else None
    path_sums = {r["checksum"] for r in rows if r["kind"] == "ours" and "--integrator path" in " ".join(r["flags"])}
    if len(path_sums) > 1:
        fatal.append(f"CHECKSUM MISMATCH: the path rows gave {len(path_sums)} different images: {sorted(path_sums)}")
    nee = [r["checksum"] for r in rows if "nee" in r["flags"]]
    if nee and nee[0] in path_sums:
        problems.append("nee gave the same checksum as path")
    return rows, fatal + problems, fatal


# ---- Output ---------------------------------------------------------------------------------------

def command_line():
    """This script's command line as it was typed, the script's path relative to the checkout."""
    script = Path(sys.argv[0]).resolve()
    shown = str(script.relative_to(REPO)) if REPO in script.parents else sys.argv[0]
    return shlex.join([shown, *sys.argv[1:]])


def number(x):
    """x with 3 significant digits, or as a whole number from 100 on."""
    return f"{x:.0f}" if x >= 100 else f"{x:.3g}"


def markdown(data):
    """The Markdown of a whole run: the command, the speed table, the equal-time table and notes."""
    a = data["settings"]
    m = data["machine"]
    lines = [f"`{data['command']}`", "",
             f"{a['width']}x{a['height']} at {a['spp']} spp, one core (`--threads 1 --strategy serial`), "
             f"{a['runs']} run(s) of each row, round-robin; median (min-max) of the render time: ours the "
             f"render phase (`--stats` `wall_s`), smallpt its whole process. {m['cpu']}, {m['cores']} cores; "
             f"`uptime` at the start: {m['uptime_start'].split('load average:')[-1].strip()}, at the end: "
             f"{m['uptime_end'].split('load average:')[-1].strip()}; {m['date']}.", "",
             "| configuration | PT_ARCH level | render s | M samples/s | M rays/s | x smallpt | checksum |",
             "|---|---|---:|---:|---:|---:|---|"]
    for r in data["rows"]:
        ratio = f"{r['x_smallpt']:.2f}" if r["x_smallpt"] is not None else ""
        rays = f"{r['rays_per_s'] / 1e6:.2f}" if r.get("rays_per_s") else ""
        noisy = f" ({r['noisy_runs']} noisy)" if r["noisy_runs"] else ""
        lines.append(f"| {r['label']} | {r['level']} | {r['median_s']:.3f} ({r['min_s']:.3f}-{r['max_s']:.3f}){noisy} | "
                     f"{r['samples_per_s'] / 1e6:.3f} | {rays} | {ratio} | {r.get('checksum', '')} |")
    notes = []
    if not data["smallpt"]:
        notes.append("No smallpt row: run with `--smallpt BINARY` (smallpt.cpp with w=256, h=192, `g++ -O3`, "
                     "no -fopenmp) for it and the x smallpt column.")
    speedups = []
    by_level = {}
    for r in data["rows"]:
        if r["kind"] == "ours" and "path" in r["flags"]:
            by_level.setdefault(r["level"], {})[r["flags"][-1]] = r["median_s"]
    for level, kernels in by_level.items():
        if "scalar" in kernels and "packet" in kernels:
            speedups.append(f"{level} {kernels['scalar'] / kernels['packet']:.2f}x")
    if speedups:
        notes.append("packet over scalar kernel: " + ", ".join(speedups) + ".")
    if any(r["noisy_runs"] for r in data["rows"]):
        notes.append(f"noisy: runs during which (or just before which) other processes used more than "
                     f"{NOISY_CORES} cores; they are kept in the medians.")
    notes += data["problems"]
    if notes:
        lines += [""] + [f"- {n}" for n in notes]
    e = data.get("equal_time")
    if e:
        ref = e["reference"]
        lines += ["", f"Equal-time error: {a['ref_width']}x{a['ref_height']}, one thread, about {a['budget_s']:g} s "
                      f"each, default build; RMSE over all pixels and channels against path/packet at {a['ref_spp']} "
                      f"spp on {CORES} threads (`{Path(ref['file']).relative_to(REPO) if REPO in Path(ref['file']).parents else ref['file']}`"
                      f"{', cached' if ref.get('reused') else ''}); efficiency = 1 / (RMSE^2 x time).", "",
                  "| integrator | spp | render s | RMSE | efficiency | x path |", "|---|---:|---:|---:|---:|---:|"]
        base = e["results"][0]["efficiency"]
        for r in e["results"]:
            lines.append(f"| {r['integrator']}{' (packet)' if r['integrator'] == 'path' else ''} | {r['spp']} | "
                         f"{r['time_s']:.3f} | {r['rmse']:.5f} | {number(r['efficiency'])} | {r['efficiency'] / base:.2f} |")
        notes = list(e["notes"])
        if ref.get("stale"):
            notes.append("The cached reference was rendered by another pathtracer executable than the default "
                         "build's (see its .json); --fresh-reference renders it again.")
        lines += [""] + [f"- {n}" for n in notes]
    return "\n".join(lines) + "\n"


def equal_time_notes(results, ref_spp):
    """The reference's own noise, estimated from the path render (whose samples are the reference's
    first ones), and the nee/path ratio with it taken out."""
    path, nee = results
    n, m = path["spp"], ref_spp
    notes = []
    if n >= m:
        return [f"the path render has {n} spp, the reference only {m}: the path error is meaningless; "
                "raise --ref-spp (at least 16 times the path spp)."]
    sigma2 = path["rmse"] ** 2 / (1.0 / n - 1.0 / m)
    ref_mse = sigma2 / m
    path_mse = path["rmse"] ** 2 + ref_mse
    nee_mse = nee["rmse"] ** 2 - ref_mse
    share = ref_mse / nee["rmse"] ** 2 if nee["rmse"] > 0 else math.inf
    notes.append(f"The sampler is keyed by pixel and sample index, so the path render's {n} spp are the reference's "
                 f"first ones: its RMSE is that of {n} against {m} samples; nee's includes the reference's own noise, "
                 f"estimated from path's as RMSE {math.sqrt(ref_mse):.5f} ({100 * share:.0f} % of nee's squared error).")
    if nee_mse > 0:
        ratio = (path_mse * path["time_s"]) / (nee_mse * nee["time_s"])
        notes.append(f"With the reference's noise taken out (variance taken to fall as 1/spp): path RMSE "
                     f"{math.sqrt(path_mse):.5f}, nee {math.sqrt(nee_mse):.5f}, nee/path efficiency {ratio:.2f} (an estimate).")
    else:
        notes.append("nee's error is within the reference's estimated noise: raise --ref-spp.")
    if share > 0.25 or n * 8 > m:
        notes.append(f"The reference is too noisy for this budget: raise --ref-spp (now {m}).")
    return notes


# ---- Main -----------------------------------------------------------------------------------------

def parse_args(argv=None):
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--smallpt", metavar="BINARY", help="smallpt built with w=--width, h=--height, g++ -O3, no "
                        "-fopenmp (default: no smallpt row)")
    parser.add_argument("--build", metavar="DIR", default=str(REPO / "build"),
                        help="the default build: nee's row and the equal-time renders (default: %(default)s)")
    parser.add_argument("--levels", metavar="LIST", help="comma-separated PT_ARCH levels of the scalar/packet rows "
                        "(default: x86-64,x86-64-v2,x86-64-v3,x86-64-v4 up to the highest this CPU runs)")
    parser.add_argument("--no-build", action="store_true", help="reuse build-arch/<level> as it is")
    parser.add_argument("--jobs", "-j", type=int, metavar="N", help="parallel build jobs (default: ninja's)")
    parser.add_argument("--width", type=int, default=256, help="image width of the speed rows (default: 256)")
    parser.add_argument("--height", type=int, default=192, help="image height of the speed rows (default: 192)")
    parser.add_argument("--spp", type=int, default=64, help="samples per pixel, a multiple of 4 (default: 64)")
    parser.add_argument("--runs", type=int, default=5, help="runs of each row (default: 5)")
    parser.add_argument("--cpu", type=int, metavar="CORE", help="pin every one-core run to this core (taskset)")
    parser.add_argument("--ref-width", type=int, default=128, help="image width of the equal-time error (default: 128)")
    parser.add_argument("--ref-height", type=int, default=96, help="image height of the equal-time error (default: 96)")
    parser.add_argument("--ref-spp", type=int, default=16384, help="the reference's spp (default: 16384)")
    parser.add_argument("--fresh-reference", action="store_true", help="render the reference even if it is cached")
    parser.add_argument("--budget-s", type=float, default=4.0, help="time of each equal-time render (default: 4)")
    parser.add_argument("--no-error", action="store_true", help="leave out the equal-time error")
    parser.add_argument("--max-wait-s", type=float, default=MAX_WAIT_S,
                        help="longest wait for a quiet machine before each run (default: %(default)s)")
    parser.add_argument("--markdown", metavar="FILE", help="write the Markdown here too")
    parser.add_argument("--json", metavar="FILE", help="write every run, the builds and the machine here")
    args = parser.parse_args(argv)
    for name in ("width", "height", "ref_width", "ref_height", "runs"):
        if getattr(args, name) < 1:
            parser.error(f"--{name.replace('_', '-')} must be at least 1")
    for name in ("spp", "ref_spp"):
        value = getattr(args, name)
        if value < 4 or value % 4:
            parser.error(f"--{name.replace('_', '-')} must be a multiple of 4 (each of the 2x2 sub-pixels gets spp/4)")
    if args.budget_s <= 0:
        parser.error("--budget-s must be positive")
    if args.cpu is not None and not 0 <= args.cpu < CORES:
        parser.error(f"--cpu must be a core from 0 to {CORES - 1}")
    if args.jobs is not None and args.jobs < 1:
        parser.error("--jobs must be at least 1")
    return parser, args


def main(argv=None):
    parser, args = parse_args(argv)
    if not args.no_error:
        try:
            import numpy  # noqa: F401  (the PFM comparison needs it; fail before any build or timing)
        except ImportError:
            raise Failure(f"numpy is missing for {sys.executable}: run the script as bench/scripts/renderer_speed.py "
                          "(/usr/bin/python3, with python3-numpy), install numpy, or give --no-error")
    start_uptime = uptime()
    top, how = highest_level()
    if args.levels:
        args.levels = [l.strip() for l in args.levels.split(",") if l.strip()]
        unknown = [l for l in args.levels if l not in LEVELS]
        if unknown or not args.levels:
            parser.error(f"--levels: unknown level(s) {', '.join(unknown) or '(none)'}; known: {', '.join(LEVELS)}")
        beyond = [l for l in args.levels if LEVELS.index(l) > LEVELS.index(top)]
        if beyond:
            parser.error(f"--levels: this CPU runs up to {top} (by {how}), not {', '.join(beyond)}")
    else:
        args.levels = LEVELS[:LEVELS.index(top) + 1]
    args.build = Path(args.build).resolve()
    default_exe = args.build / "pathtracer" / "pathtracer"
    if not default_exe.exists():
        parser.error(f"{default_exe} does not exist: build it first (cmake -S . -B build -G Ninja "
                     "-DCMAKE_BUILD_TYPE=Release && cmake --build build --target pathtracer), or give --build")
    cached = cmake_cache_value(args.build, "PT_ARCH") or "unknown"
    default_level = f"auto = {top}" if cached == "auto" else cached
    smallpt = None
    if args.smallpt:
        smallpt = Path(args.smallpt).resolve()
        if not smallpt.is_file() or not os.access(smallpt, os.X_OK):
            parser.error(f"--smallpt {args.smallpt}: no such executable")
    log(f"== renderer speed: {args.width}x{args.height} at {args.spp} spp, levels {', '.join(args.levels)} "
        f"(this CPU runs up to {top}, by {how}), {args.runs} run(s) each")

    private = Path(tempfile.mkdtemp(prefix="renderer_speed-"))
    try:
        if smallpt:
            log("== checking smallpt's image size")
            run_smallpt(smallpt, args.width, args.height, 4, max_wait_s=0)
            smallpt = private_copy(smallpt, private / "smallpt")
        builds = []
        if not args.no_build:
            log("== building (before any timing)")
            builds = [build_level(level, args.jobs) for level in args.levels]
        level_exes = {level: private_copy(arch_pathtracer(level), private / level) for level in args.levels}
        default_copy = private_copy(default_exe, private / "default")
        reference = None
        if not args.no_error:
            reference = reference_image(default_copy, args.ref_width, args.ref_height, args.ref_spp,
                                        args.fresh_reference)
        configs = configurations(args, default_copy, default_level, level_exes, smallpt)
        log(f"== timing {len(configs)} rows x {args.runs} run(s), round-robin")
        measure(configs, args)
        rows, problems, fatal = summarize(configs, args.width, args.height, args.spp)
        equal = None
        if reference:
            log(f"== equal-time error at {args.ref_width}x{args.ref_height}, about {args.budget_s:g} s each")
            results = equal_time(default_copy, reference[0], args.ref_width, args.ref_height, args.budget_s,
                                 args.cpu, args.max_wait_s)
            equal = {"reference": reference[1], "results": results, "notes": equal_time_notes(results, args.ref_spp),
                     "ratio_nee_over_path": results[1]["efficiency"] / results[0]["efficiency"]}
    finally:
        shutil.rmtree(private, ignore_errors=True)

    settings = {k: v for k, v in vars(args).items() if k not in ("build", "smallpt")}
    data = {
        "command": command_line(),
        "settings": settings,
        "machine": {"cpu": cpu_model(), "cores": CORES, "highest_level": top, "level_found_by": how,
                    "uptime_start": start_uptime, "uptime_end": uptime(), "date": time.strftime("%Y-%m-%d %H:%M"),
                    "git": git_state()},
        "default_build": {"folder": str(args.build), "pt_arch": cached, "level": default_level,
                          "executable_mtime": time.strftime("%Y-%m-%d %H:%M:%S", time.localtime(default_exe.stat().st_mtime))},
        "smallpt": str(Path(args.smallpt).resolve()) if args.smallpt else None,
        "builds": builds,
        "rows": rows,
        "problems": problems,
        "configurations": [{k: (str(v) if isinstance(v, Path) else v) for k, v in c.items() if k != "exe"}
                           for c in configs],
        "equal_time": equal,
    }
    text = markdown(data)
    print(text, end="")
    if args.markdown:
        Path(args.markdown).parent.mkdir(parents=True, exist_ok=True)
        Path(args.markdown).write_text(text)
        log(f"wrote {args.markdown}")
    if args.json:
        log(f"wrote {write_json(args.json, data)}")
    if fatal:
        raise Failure("; ".join(fatal))


if __name__ == "__main__":
    try:
        main()
    except BadArguments as e:
        print(f"renderer_speed: error: {e}", file=sys.stderr)
        sys.exit(2)
    except Failure as e:
        print(f"renderer_speed: error: {e}", file=sys.stderr)
        sys.exit(1)
