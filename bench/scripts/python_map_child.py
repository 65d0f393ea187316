"""One timed run for python_map.py: maps the same uneven items with wq.map, with mpi4py.futures'
MPIPoolExecutor.map, or in a plain loop, and prints `seconds <s> checksum <n>` from rank 0.

    mpirun -np 2 python3 python_map_child.py wq STRATEGY CHUNK COORDINATOR N
    mpirun -np 2 python3 -m mpi4py.futures python_map_child.py futures CHUNKSIZE N
    python3 python_map_child.py serial N

The items' costs (spent computing, not sleeping, so a rank that runs two at once gets no help from
the other) are 1 ms, but items in [0.7 n, 0.8 n) cost 15 ms: a cluster of expensive items, as the
Cornell box's glass ball makes for rows.
"""

import sys
import time


def cost_s(i, n):
    return 0.015 if 0.7 * n <= i < 0.8 * n else 0.001


N = 600


def item(i):
    end = time.perf_counter() + cost_s(i, N)
    x = 0
    while time.perf_counter() < end:
        x += 1
    return i * i


def report(seconds, results):
    assert results == [i * i for i in range(N)], "wrong results"
    print(f"seconds {seconds:.6f} checksum {sum(results)}", flush=True)


def main():
    global N
    mode = sys.argv[1]
    if mode == "serial":
        N = int(sys.argv[2])
        start = time.perf_counter()
        results = [item(i) for i in range(N)]
        report(time.perf_counter() - start, results)
    elif mode == "wq":
        from mpi4py import MPI

        import wq

        strategy, chunk, coordinator, N = sys.argv[2], sys.argv[3], sys.argv[4], int(sys.argv[5])
        comm = MPI.COMM_WORLD
        wq.map(lambda i: i, 2 * comm.size, strategy=strategy)  # warm-up, as the executor's below
        comm.Barrier()
        start = time.perf_counter()
        results = wq.map(item, N, strategy=strategy, chunk=chunk, coordinator=coordinator)
        seconds = time.perf_counter() - start
        if comm.rank == 0:
            report(seconds, results)
    elif mode == "futures":
        from mpi4py.futures import MPIPoolExecutor

        chunksize, N = int(sys.argv[2]), int(sys.argv[3])
        with MPIPoolExecutor() as executor:
            list(executor.map(abs, range(4)))  # the workers are up before the clock starts
            start = time.perf_counter()
            results = list(executor.map(item_for_futures, [(i, N) for i in range(N)], chunksize=chunksize))
            report(time.perf_counter() - start, results)
    else:
        sys.exit(f"unknown mode {mode}")


def item_for_futures(pair):
    # The workers import this module fresh, with N's default: pass n along.
    global N
    N = pair[1]
    return item(pair[0])


if __name__ == "__main__":
    main()
