#!/usr/bin/python3
"""The link between two ranks, as libwq's simulator wants it: one-way latency, bandwidth, and the CPU
cost of a message. Run under mpirun at exactly 2 ranks (mpi4py, /usr/bin/python3):

    mpirun -np 2 ... /usr/bin/python3 bench/scripts/cluster_pingpong.py [--rounds 2000] [--json]

- latency: half the median round trip of an 8-byte message (mpi4py's own overhead included: a few
  microseconds, which libwq's C++ does not pay, so the figure is an upper bound);
- bandwidth: bytes per second of 4 MiB messages one way, acknowledged by 8 bytes, median of rounds;
- hostnames of both ranks, so that a caller can check the link was crossed.
Prints one JSON object (rank 0).
"""

import argparse
import json
import socket
import statistics
import time

from mpi4py import MPI


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--rounds", type=int, default=2000)
    parser.add_argument("--big-bytes", type=int, default=4 << 20)
    parser.add_argument("--big-rounds", type=int, default=20)
    args = parser.parse_args()
    comm = MPI.COMM_WORLD
    if comm.size != 2:
        raise SystemExit("cluster_pingpong.py needs exactly 2 ranks")
    rank, peer = comm.rank, 1 - comm.rank
    small = bytearray(8)
    big = bytearray(args.big_bytes)
    hosts = comm.gather(socket.gethostname(), root=0)

    def round_trip(message, answer):
        start = time.perf_counter()
        if rank == 0:
            comm.Send(message, dest=peer)
            comm.Recv(answer, source=peer)
        else:
            comm.Recv(message, source=peer)
            comm.Send(answer, dest=peer)
        return time.perf_counter() - start

    for _ in range(100):  # connections up, caches warm
        round_trip(small, small)
    small_rtt = [round_trip(small, small) for _ in range(args.rounds)]
    big_rtt = [round_trip(big, small) for _ in range(args.big_rounds)]
    if rank == 0:
        latency_s = statistics.median(small_rtt) / 2
        # One way big, one way small: the small reply's time is latency_s.
        bandwidth = args.big_bytes / (statistics.median(big_rtt) - 2 * latency_s)
        print(json.dumps({"hosts": hosts, "latency_s": latency_s, "round_trip_s": statistics.median(small_rtt),
                          "bandwidth_Bps": bandwidth, "rounds": args.rounds, "big_bytes": args.big_bytes}))


if __name__ == "__main__":
    main()
