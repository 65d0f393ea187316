"""Tests of the Python module wq, run on every rank at once:

    mpirun -np N /usr/bin/python3 -m pytest -q -p no:cacheprovider tests/python

Every test makes the same wq calls on every rank, in the same order, and asserts only after its
calls, so that a failed assertion on one rank never leaves the others waiting in a collective call.
"""

import math
import os
import signal
import threading
import time

import numpy as np
import pytest
from mpi4py import MPI

import wq

COMM = MPI.COMM_WORLD
RANK = COMM.rank
SIZE = COMM.size
STRATEGIES = ["static_block", "static_cyclic", "random", "master_worker", "work_stealing", "adaptive"]
# Strategies that give every rank items of its own from the start, so that a failure planted on one
# rank surely happens there.
STATIC_STRATEGIES = ["static_block", "static_cyclic", "random"]


def square(i):
    return i * i


def test_strategy_names_are_the_ones_tested():
    assert wq.strategy_names() == STRATEGIES


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_map_of_squares_equals_the_serial_list(strategy):
    n = 97
    results = wq.map(square, n, strategy=strategy)
    if RANK == 0:
        assert results == [i * i for i in range(n)]
    else:
        assert results is None


@pytest.mark.parametrize("chunk", ["ss", "fixed:3", "gss", "tss", "fac2", "awf-b", "awf-c", "af"])
def test_map_with_each_chunk_policy(chunk):
    results = wq.map(square, 50, chunk=chunk, prefetch=2)
    if RANK == 0:
        assert results == [i * i for i in range(50)]


@pytest.mark.parametrize("coordinator", ["auto", "inline", "thread"])
def test_map_with_each_coordinator(coordinator):
    results = wq.map(square, 40, coordinator=coordinator)
    if RANK == 0:
        assert results == [i * i for i in range(40)]


def test_dedicated_coordinator_needs_two_ranks():
    if SIZE == 1:
        with pytest.raises(wq.ConfigError):
            wq.map(square, 10, coordinator="dedicated")
    else:
        results = wq.map(square, 10, coordinator="dedicated")
        if RANK == 0:
            assert results == [i * i for i in range(10)]


def test_map_of_no_items():
    results = wq.map(square, 0)
    assert results == ([] if RANK == 0 else None)


@pytest.mark.parametrize("strategy", ["master_worker", "work_stealing", "static_cyclic"])
def test_map_to_delivers_each_item_once_on_rank_0(strategy):
    n = 83
    seen = []
    threads = set()
    wq.map_to(lambda i: -i, n, lambda i, value: (seen.append((i, value)), threads.add(threading.get_ident())),
              strategy=strategy)
    if RANK == 0:
        assert sorted(i for i, _ in seen) == list(range(n))
        assert all(value == -i for i, value in seen)
        # Also with MPI_THREAD_MULTIPLE (libwq's coordinator on a thread of its own), the sink runs on
        # the thread that called map_to.
        assert threads == {threading.get_ident()}
    else:
        assert seen == []


def test_for_each_runs_each_item_once_over_all_ranks():
    n = 71
    mine = []
    assert wq.for_each(lambda i: mine.append(i), n, strategy="work_stealing") is None
    everyone = COMM.gather(mine, root=0)
    if RANK == 0:
        done = sorted(i for items in everyone for i in items)
        assert done == list(range(n))


def test_for_each_side_effects_stay_on_the_rank_that_ran_them():
    n = 4 * SIZE
    mine = []
    wq.for_each(lambda i: mine.append((i, RANK)), n, strategy="static_cyclic")
    # static_cyclic: item i on rank i mod P.
    assert mine == [(i, RANK) for i in range(RANK, n, SIZE)]


def test_results_of_any_picklable_type():
    n = 25
    results = wq.map(lambda i: {"i": i, "name": f"item{i}", "bytes": bytes(range(i % 256)), "nested": [i, (i,)]}, n)
    blobs = wq.map(lambda i: bytes([i % 256]) * i, n)
    if RANK == 0:
        assert results == [{"i": i, "name": f"item{i}", "bytes": bytes(range(i % 256)), "nested": [i, (i,)]}
                           for i in range(n)]
        assert blobs == [bytes([i % 256]) * i for i in range(n)]


def test_results_that_are_numpy_arrays():
    n = 20
    results = wq.map(lambda i: np.arange(i * 10, dtype=np.float64).reshape(-1, 2) * i, n, chunk="fixed:4")
    if RANK == 0:
        assert len(results) == n
        for i, array in enumerate(results):
            np.testing.assert_array_equal(array, np.arange(i * 10, dtype=np.float64).reshape(-1, 2) * i)


def owning_buffer(array):
    """The object at the end of an array's .base chain (the array itself if it owns its data)."""
    while getattr(array, "base", None) is not None:
        array = array.base
    if isinstance(array, memoryview):
        array = array.obj
    return array


def test_numpy_results_travel_out_of_band_and_are_not_copied_on_rank_0():
    n = 8
    kinds = [
        lambda i: np.arange(1000, dtype=np.float64) + i,                      # C order
        lambda i: np.asfortranarray(np.arange(600, dtype=np.int32).reshape(20, 30) * i),  # F order
        lambda i: np.arange(2000, dtype=np.int16)[::3] * i,                     # not contiguous: in band
        lambda i: {"a": np.full(50, i, dtype=np.uint8), "b": [np.ones(7) * i, bytearray(b"x" * i)]},
    ]
    got = [wq.map(kind, n, chunk="fixed:3") for kind in kinds]
    if RANK == 0:
        for kind, results in zip(kinds, got):
            for i, result in enumerate(results):
                expected = kind(i)
                if isinstance(expected, dict):
                    np.testing.assert_array_equal(result["a"], expected["a"])
                    np.testing.assert_array_equal(result["b"][0], expected["b"][0])
                    assert result["b"][1] == expected["b"][1]
                else:
                    np.testing.assert_array_equal(result, expected)
                    assert result.dtype == expected.dtype
                    assert result.flags.f_contiguous == expected.flags.f_contiguous
        # A contiguous array is a view of the received message: libwq's buffer, not a copy.
        first = got[0][3]
        assert type(owning_buffer(first)).__name__ == "_MessageBuffer", type(owning_buffer(first))
        assert first.flags.writeable and first.ctypes.data % 16 == 0
        first[0] = -1.0  # writable, and writing changes no other result
        assert got[0][2][0] == 2.0 and got[0][4][0] == 4.0
        assert type(owning_buffer(got[1][5])).__name__ == "_MessageBuffer"


def test_results_larger_than_a_message():
    # Each result (2.4 MB) is larger than max_message_bytes (1 MiB by default) and travels alone.
    n = 6
    results = wq.map(lambda i: np.full(300_000, float(i)), n)
    if RANK == 0:
        assert [float(a[0]) for a in results] == [float(i) for i in range(n)]
        assert all(a.shape == (300_000,) for a in results)


@pytest.mark.parametrize("strategy", ["master_worker", "adaptive", "work_stealing", "static_block"])
def test_uneven_item_costs_still_give_results_in_order(strategy):
    n = 60

    def slow(i):
        time.sleep(0.004 if i % 7 == 0 else 0.0005)
        return i

    results = wq.map(slow, n, strategy=strategy)
    if RANK == 0:
        assert results == list(range(n))


class Boom(Exception):
    pass


@pytest.mark.parametrize("strategy", STATIC_STRATEGIES)
def test_exception_on_one_rank_is_remote_error_on_rank_0_and_aborted_elsewhere(strategy):
    failing = SIZE - 1

    def fn(i):
        if RANK == failing:
            raise Boom(f"item {i} failed")
        return i

    error = None
    try:
        # reissue off: the body fails on one rank only, and with copies of outstanding work another
        # rank could compute that rank's items first and the run succeed; this test is the error's path.
        wq.map(fn, 10 * SIZE, strategy=strategy, reissue=False)
    except wq.Error as e:
        error = e
    # The communicator works afterwards.
    after = wq.map(square, 30, strategy=strategy)

    if RANK == 0:
        assert isinstance(error, wq.RemoteError), repr(error)
        assert isinstance(error, RuntimeError)
        assert error.rank == failing
        assert error.message.startswith("test_wq.Boom: item ")
        assert f"rank {failing}" in str(error) and "Boom" in str(error) and "failed" in str(error)
        assert after == [i * i for i in range(30)]
    else:
        assert isinstance(error, wq.AbortedError), repr(error)
        assert "Boom" in str(error)
    if RANK == failing:  # the original exception, with its traceback, is the cause
        assert isinstance(error.__cause__, Boom)


def test_exception_in_for_each_and_map_to():
    def fn(i):
        if i == 3:
            raise KeyError("three")
        return i

    errors = []
    for call in (lambda: wq.for_each(fn, 12), lambda: wq.map_to(fn, 12, lambda i, v: None)):
        try:
            call()
            errors.append(None)
        except wq.Error as e:
            errors.append(e)
    expected = wq.RemoteError if RANK == 0 else wq.AbortedError
    assert all(isinstance(e, expected) for e in errors), errors
    if RANK == 0:
        assert all("KeyError" in e.message and "three" in e.message for e in errors)


def test_unpicklable_result_is_a_remote_error():
    error = None
    try:
        wq.map(lambda i: (lambda: i), 5)
    except wq.Error as e:
        error = e
    assert isinstance(error, wq.RemoteError if RANK == 0 else wq.AbortedError), repr(error)


def test_exception_in_the_sink_is_raised_on_rank_0():
    def sink(i, value):
        raise Boom(f"sink got {i}")

    error = None
    try:
        wq.map_to(square, 20, sink)
    except Exception as e:  # noqa: BLE001: the type is what is tested
        error = e
    after = wq.map(square, 5)
    if RANK == 0:
        assert isinstance(error, Boom), repr(error)
        assert after == [0, 1, 4, 9, 16]
    else:
        assert isinstance(error, wq.AbortedError), repr(error)


def test_ctrl_c_on_one_rank_ends_the_run():
    interrupted = SIZE - 1

    def fn(i):
        if RANK == interrupted:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.01)  # the handler raises KeyboardInterrupt here, or at the next item
        return i

    error = None
    try:
        # reissue off: with copies of outstanding work, the other ranks could compute the interrupted
        # rank's block before it starts it, and the run end without the interrupt (see the test above).
        wq.map(fn, 10 * SIZE, strategy="static_block", reissue=False)
    except BaseException as e:  # noqa: BLE001
        error = e
    after = wq.map(square, 8)
    if RANK == interrupted:
        assert isinstance(error, KeyboardInterrupt), repr(error)
    elif RANK == 0:
        assert isinstance(error, wq.RemoteError) and error.rank == interrupted, repr(error)
        assert "KeyboardInterrupt" in error.message
    else:
        assert isinstance(error, wq.AbortedError), repr(error)
    if RANK == 0:
        assert after == [i * i for i in range(8)]


def test_bad_keyword_is_a_config_error_on_every_rank():
    with pytest.raises(wq.ConfigError, match="unknown keyword argument 'chunks'"):
        wq.map(square, 10, chunks="gss")
    assert issubclass(wq.ConfigError, ValueError)


def test_bad_keyword_on_one_rank_only_is_a_config_error_on_every_rank():
    extra = {"colour": "blue"} if RANK == SIZE - 1 else {}
    with pytest.raises(wq.ConfigError) as info:
        wq.map(square, 10, **extra)
    if RANK == SIZE - 1:
        assert "colour" in str(info.value)
    else:
        assert f"rank {SIZE - 1}" in str(info.value)


@pytest.mark.parametrize("options", [
    {"strategy": "fastest"},
    {"chunk": "fixed:0"},
    {"coordinator": "somewhere"},
    {"prefetch": -1},
    {"prefetch": "1"},
    {"seed": 1.5},
])
def test_bad_option_values_are_config_errors_on_every_rank(options):
    with pytest.raises(wq.ConfigError):
        wq.map(square, 10, **options)
    # The next call works.
    assert wq.map(square, 3) == ([0, 1, 4] if RANK == 0 else None)


def test_options_that_differ_between_ranks_are_config_errors_on_every_rank():
    if SIZE == 1:
        pytest.skip("needs two ranks")
    with pytest.raises(wq.ConfigError):
        wq.map(square, 10, fingerprint=f"input-of-rank-{RANK}")


def test_bad_n_and_fn():
    with pytest.raises(wq.ConfigError, match="n must be an int >= 0"):
        wq.map(square, -1)
    with pytest.raises(wq.ConfigError, match="fn must be callable"):
        wq.map(42, 3)


def test_comm_must_be_an_mpi4py_communicator():
    with pytest.raises(TypeError):
        wq.map(square, 3, comm="world")


def test_map_on_a_sub_communicator():
    colour = RANK % 2
    sub = COMM.Split(colour, RANK)
    try:
        results = wq.map(lambda i: (i, colour), 15, comm=sub)
        if sub.rank == 0:
            assert results == [(i, colour) for i in range(15)]
        else:
            assert results is None
    finally:
        sub.Free()


def test_the_communicator_is_usable_for_mpi4py_afterwards():
    wq.map(square, 10)
    assert COMM.allreduce(1) == SIZE


# wq.expand: open-ended work. An adaptive Simpson quadrature (as tests/libwq/quadrature.hpp): an
# interval whose halves disagree with the whole by more than 15 times its tolerance is split in two.
def f(x):
    return math.sin(1.0 / x)


def simpson(a, b, fa, fm, fb):
    return (b - a) / 6.0 * (fa + 4.0 * fm + fb)


def interval(a, b, tolerance):
    m = 0.5 * (a + b)
    return (a, b, f(a), f(m), f(b), simpson(a, b, f(a), f(m), f(b)), tolerance)


def refine(task):
    """(leaf estimate or None, the halves to refine) of one interval."""
    a, b, fa, fm, fb, whole, tolerance = task
    m = 0.5 * (a + b)
    flm, frm = f(0.5 * (a + m)), f(0.5 * (m + b))
    left, right = simpson(a, m, fa, flm, fm), simpson(m, b, fm, frm, fb)
    delta = left + right - whole
    if abs(delta) <= 15.0 * tolerance:
        return left + right + delta / 15.0, ()
    return None, [(a, m, fa, flm, fm, left, 0.5 * tolerance), (m, b, fm, frm, fb, right, 0.5 * tolerance)]


def serial_quadrature(task, leaves):
    value, children = refine(task)
    if value is not None:
        leaves.append(value)
    for child in children:
        serial_quadrature(child, leaves)


QUADRATURE_ROOTS = [interval(0.05 + 0.95 * k / 3, 0.05 + 0.95 * (k + 1) / 3, 1e-8 / 3) for k in range(3)]


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_expand_adaptive_quadrature_gives_the_serial_leaves_in_order(strategy):
    expected = []
    for root in QUADRATURE_ROOTS:
        serial_quadrature(root, expected)
    roots = QUADRATURE_ROOTS if RANK == 0 else None  # only rank 0's roots are used
    results = wq.expand(refine, roots, strategy=strategy)
    if RANK == 0:
        leaves = [value for value in results if value is not None]
        assert len(leaves) == len(expected) > 50
        assert leaves == expected  # the same floats, in the serial order
        assert sum(leaves) == sum(expected)
    else:
        assert results is None


def test_expand_returns_results_in_depth_first_order():
    def spell(word):
        return word.upper(), [word + "a", word + "b"] if len(word) < 3 else None

    expected = []

    def serial(word):
        expected.append(word.upper())
        if len(word) < 3:
            serial(word + "a")
            serial(word + "b")

    for root in ["x", "yz"]:
        serial(root)
    results = wq.expand(spell, ["x", "yz"], strategy="work_stealing")
    if RANK == 0:
        assert results == expected


def test_expand_of_no_roots_and_a_bad_fn():
    empty = wq.expand(refine, [])
    error = None
    try:
        wq.expand(lambda task: task, [1, 2, 3])  # not a (result, children) pair
    except wq.Error as e:
        error = e
    if RANK == 0:
        assert empty == []
        assert isinstance(error, wq.RemoteError) and "tuple (result, children)" in str(error)
    else:
        assert isinstance(error, wq.AbortedError)


def test_expand_exception_in_a_later_generation():
    def fn(depth):
        if depth == 3:
            raise Boom("too deep")
        return depth, [depth + 1, depth + 1]

    error = None
    try:
        wq.expand(fn, [0])
    except wq.Error as e:
        error = e
    after = wq.expand(lambda d: (d, [d + 1] if d < 4 else []), [0])
    if RANK == 0:
        assert isinstance(error, wq.RemoteError) and "too deep" in str(error)
        assert after == [0, 1, 2, 3, 4]
    else:
        assert isinstance(error, wq.AbortedError)


def test_expand_roots_that_do_not_pickle_are_a_config_error_on_every_rank():
    error = None
    try:
        wq.expand(refine, [lambda: 0])
    except wq.ConfigError as e:
        error = e
    assert error is not None
    if RANK == 0:
        assert "pickle" in str(error).lower()
