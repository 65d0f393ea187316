#!/usr/bin/python3
"""Two ranks over TCP between two nodes against the same two ranks on one node, and the simulator fed
the TCP link's figures. Runs on the emulated cluster of scripts/test-cluster (root):

    sudo scripts/test-cluster --nodes 2 --run bench/scripts/cluster_tcp.py [--runs 3] [--width 640 --height 480 --spp 64]
                              [--out bench/results/cluster/tcp.json]

1. The link (bench/scripts/cluster_pingpong.py): one-way latency and bandwidth between node 1 and
   node 2, and between two ranks of node 1 (shared memory), for the record.
2. The overhead per chunk of master_worker/ss (prefetch 1 and 2) and of static_cyclic over TCP and
   on one node: wq_overhead_bench, 20000 empty items, microseconds per chunk.
3. Renders: every strategy at 2 ranks x 1 thread, `--coordinator inline` (as the simulator, whose
   transport has one thread), writing a PNG (rows travel as 8-bit pixels and a digest), on 2 nodes
   (TCP) and on one node, medians of --runs render phases taken round-robin; each checksum must be
   the serial render's.
4. The simulator: wq_simulate at 2 ranks with the TCP link's latency and bandwidth, a per-message CPU
   cost of half the TCP chunk overhead on each side, each row's real size and the cost map of one
   TCP run (static_cyclic, --costs); the error against the TCP medians, (simulated - real) / real.

Timings: run it alone (`uptime` is recorded with the results).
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

sys.path.insert(0, str(Path(__file__).resolve().parent))
from common import MPI_ENV, REPO, RESULTS, find_build, find_pathtracer, log, read_costs, render_wall_s, write_json

CONFIGS = [("static_block", None), ("static_cyclic", None), ("random", None), ("master_worker", "ss"),
           ("master_worker", "fac2"), ("master_worker", "awf-c"), ("work_stealing", None), ("adaptive", None)]
AGENT = REPO / "tests" / "cluster" / "rsh_agent.sh"


def uptime():
    return Path("/proc/loadavg").read_text().split()[:3]


class Cluster:
    """mpirun from node 1 of the emulated cluster, placing ranks as asked."""

    def __init__(self):
        self.prefix = os.environ.get("WQ_CLUSTER_PREFIX")
        nodes = int(os.environ.get("WQ_CLUSTER_NODES", "0"))
        if not self.prefix or nodes < 2:
            sys.exit("not on the emulated cluster: run it as `sudo scripts/test-cluster --nodes 2 --run "
                     "bench/scripts/cluster_tcp.py`")

    def node(self, k):
        return f"{self.prefix}-n{k}"

    def run(self, hosts, argv, env_extra=None, timeout=3600):
        """hosts: e.g. {1: 1, 2: 1} (ranks per node). Returns stdout; exits on failure."""
        first = self.node(1)
        host_list = ",".join(f"{self.node(k)}:{n}" for k, n in sorted(hosts.items()))
        np = sum(hosts.values())
        cmd = ["ip", "netns", "exec", first, "unshare", "--uts", "/bin/sh", "-c", 'hostname "$0" && exec "$@"', first,
               "mpirun", "--mca", "plm_rsh_agent", str(AGENT), "--mca", "btl", "tcp,vader,self",
               "--mca", "btl_tcp_if_include", "eth0", "--mca", "oob_tcp_if_include", "eth0",
               "-np", str(np), "--host", host_list, *argv]
        env = {**os.environ, **MPI_ENV, "OMP_NUM_THREADS": "1", **(env_extra or {})}
        done = subprocess.run(cmd, env=env, capture_output=True, text=True, timeout=timeout)
        if done.returncode != 0:
            sys.exit(f"failed ({done.returncode}): {' '.join(cmd)}\n{done.stderr}")
        return done.stdout


PLACEMENTS = {"tcp": {1: 1, 2: 1}, "one_node": {1: 2}}


def link_figures(cluster):
    figures = {}
    for name, hosts in PLACEMENTS.items():
        out = cluster.run(hosts, ["/usr/bin/python3", str(REPO / "bench" / "scripts" / "cluster_pingpong.py")])
        figures[name] = json.loads(out.strip().splitlines()[-1])
        hosts_seen = figures[name]["hosts"]
        if (name == "tcp") != (hosts_seen[0] != hosts_seen[1]):
            sys.exit(f"{name}: the ranks ran on {hosts_seen}")
        log(f"link {name}: latency {1e6 * figures[name]['latency_s']:.1f} us, "
            f"{figures[name]['bandwidth_Bps'] / 1e6:.0f} MB/s")
    return figures


def overheads(cluster, build):
    bench = build / "bench" / "libwq" / "wq_overhead_bench"
    if not bench.exists():
        sys.exit(f"{bench} is missing: cmake --build {build} --target wq_overhead_bench")
    result = {}
    for name, hosts in PLACEMENTS.items():
        with tempfile.TemporaryDirectory() as tmp:
            out_json = Path(tmp) / "overhead.json"
            cluster.run(hosts, [str(bench), "--benchmark_filter=BM_Overhead_(master_worker/ss|static_cyclic)",
                                f"--benchmark_out={out_json}", "--benchmark_out_format=json"])
            data = json.loads(out_json.read_text())
        result[name] = {b["name"]: b.get("us_per_chunk") for b in data["benchmarks"]}
        log(f"overhead {name}: " + ", ".join(f"{k} {v:.2f} us" for k, v in result[name].items() if v))
    return result


def chunk_of(name, overhead):
    """The master_worker/ss prefetch-1 figure of an overhead table."""
    for key, value in overhead.items():
        if "master_worker/ss/prefetch:1" in key and value:
            return value
    sys.exit(f"no master_worker/ss prefetch 1 figure in {overhead}")


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--build")
    parser.add_argument("--width", type=int, default=640)
    parser.add_argument("--height", type=int, default=480)
    parser.add_argument("--spp", type=int, default=64)
    parser.add_argument("--runs", type=int, default=3)
    parser.add_argument("--out", default=str(RESULTS / "cluster" / "tcp.json"))
    args = parser.parse_args()
    build = find_build(args.build)
    exe = find_pathtracer(build)
    sim = build / "tools" / "wq_simulate" / "wq_simulate"
    if not sim.exists():
        sys.exit(f"{sim} is missing: cmake --build {build} --target wq_simulate")
    cluster = Cluster()
    load_start = uptime()
    image = ["--width", str(args.width), "--height", str(args.height), "--spp", str(args.spp)]
    serial = subprocess.run([str(exe), *image, "--strategy", "serial", "--checksum", "--quiet"],
                            capture_output=True, text=True, check=True).stdout.split()[1]

    link = link_figures(cluster)
    overhead = overheads(cluster, build)

    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)

        def render(placement, strategy, chunk, costs=None):
            stats = tmp / "stats.json"
            argv = [str(exe), *image, "--strategy", strategy, "--threads", "1", "--coordinator", "inline",
                    "--quiet", "--checksum", "--output", str(tmp / "image.png"), "--stats", str(stats)]
            if chunk:
                argv += ["--chunk", chunk]
            if costs:
                argv += ["--costs", str(costs)]
            out = cluster.run(PLACEMENTS[placement], argv)
            checksum = re.search(r"checksum: (\w+)", out).group(1)
            if checksum != serial:
                sys.exit(f"{placement} {strategy}: checksum {checksum}, the serial render's is {serial}")
            return render_wall_s(json.loads(stats.read_text()))

        cost_map = tmp / "costs.csv"
        render("tcp", "static_cyclic", None, costs=cost_map)
        rows = [s for _, _, s in sorted(read_costs(cost_map))]
        kept_map = RESULTS / "cluster" / f"cornell_{args.width}x{args.height}_{args.spp}spp_tcp_costs.csv"
        kept_map.parent.mkdir(parents=True, exist_ok=True)
        kept_map.write_text("item,rank,seconds\n" + "".join(f"{i},0,{s:.12g}\n" for i, s in enumerate(rows)))

        times = {(p, s, c): [] for p in PLACEMENTS for s, c in CONFIGS}
        for run in range(args.runs):  # round-robin, so that a slow spell of the machine hits all alike
            for strategy, chunk in CONFIGS:
                for placement in PLACEMENTS:
                    times[(placement, strategy, chunk)].append(render(placement, strategy, chunk))
            log(f"round {run + 1} of {args.runs} done")

    per_message_s = 1e-6 * chunk_of("tcp", overhead["tcp"]) / 2
    sim_link = ["--latency", f"{link['tcp']['latency_s']:.6g}", "--bandwidth", f"{link['tcp']['bandwidth_Bps']:.6g}",
                "--send-overhead", f"{per_message_s:.6g}", "--receive-overhead", f"{per_message_s:.6g}"]
    row_bytes = 8 + 3 * args.width  # the row codec's display8 row: digest and 8-bit pixels
    table = []
    print(f"\n{args.width}x{args.height} at {args.spp} spp, 2 ranks x 1 thread, inline coordinator, PNG output; "
          f"median of {args.runs} (min-max); load at the start {' '.join(load_start)}\n")
    print("| strategy | 2 nodes, TCP s | 1 node, shared memory s | TCP / shm | simulated s | error vs TCP |")
    print("|---|---:|---:|---:|---:|---:|")
    for strategy, chunk in CONFIGS:
        tcp = times[("tcp", strategy, chunk)]
        shm = times[("one_node", strategy, chunk)]
        sim_args = ["--json", "--ranks", "2", "--strategy", strategy, "--coordinator", "inline", "--costs",
                    str(kept_map), "--result-bytes", str(row_bytes), *sim_link]
        if chunk:
            sim_args += ["--chunk", chunk]
        predicted = json.loads(subprocess.run([str(sim), *sim_args], capture_output=True, text=True,
                                              check=True).stdout)["makespan_s"]
        t, m = statistics.median(tcp), statistics.median(shm)
        error = (predicted - t) / t
        label = strategy + (f"/{chunk}" if chunk else "")
        print(f"| {label} | {t:.3f} ({min(tcp):.3f}-{max(tcp):.3f}) | {m:.3f} ({min(shm):.3f}-{max(shm):.3f}) | "
              f"{t / m:.3f} | {predicted:.3f} | {100 * error:+.1f} % |")
        table.append({"strategy": label, "tcp_s": tcp, "shm_s": shm, "simulated_s": predicted, "error": error})
    print(f"\nwq_simulate {' '.join(sim_link)} --result-bytes {row_bytes}")
    write_json(Path(args.out), {"image": image, "runs": args.runs, "load_start": load_start, "load_end": uptime(),
                                "link": link, "overhead_us_per_chunk": overhead, "simulator_link": sim_link,
                                "row_bytes": row_bytes, "renders": table, "serial_checksum": serial})


if __name__ == "__main__":
    main()
