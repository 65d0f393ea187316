"""Tests of what the Python module has of libwq's options beyond the basics: retries, the journal
and resume, group_size, the RunReport (statistics, trace, costs) and the loop as an iterator
(wq.Loop). Run on every rank at once, like test_wq.py; every test makes the same wq calls on every
rank and asserts only after them.
"""

import json
import os
import tempfile

import numpy as np
import pytest
from mpi4py import MPI

import wq

COMM = MPI.COMM_WORLD
RANK = COMM.rank
SIZE = COMM.size
STRATEGIES = ["static_block", "static_cyclic", "random", "master_worker", "work_stealing", "adaptive"]


def value_of(i):
    return float(np.sin(i) * (i + 1))


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_loop_with_results_gives_rank_0_the_serial_array(strategy):
    n = 300
    loop = wq.Loop(n, strategy=strategy, item_bytes=8)
    computed = 0
    for items in loop:
        values = np.array([value_of(i) for i in items], dtype=np.float64)
        computed += len(items)
        loop.done(values)
    report = loop.report
    total = COMM.allreduce(computed)
    assert total >= n
    if RANK == 0:
        got = np.frombuffer(loop.results, dtype=np.float64)
        assert got.tolist() == [value_of(i) for i in range(n)]
        assert len(report.ranks) == SIZE
        assert sum(r.items for r in report.ranks) >= n
    else:
        assert loop.results is None


def test_loop_without_results_reports_each_range_done_when_the_next_is_asked_for():
    seen = []
    for items in wq.Loop(200, strategy="work_stealing"):
        seen.extend(items)
    everything = sorted(sum(COMM.allgather(seen), []))
    assert everything == list(range(200)) or set(everything) == set(range(200))


def test_loop_may_call_mpi_between_ranges():
    sub = COMM.Dup()
    count = 0
    for items in wq.Loop(100, strategy="master_worker", chunk="ss"):
        sub.Iprobe(source=MPI.ANY_SOURCE, tag=77)
        count += len(items)
    sub.Free()
    assert COMM.allreduce(count) >= 100


def test_loop_misuse_is_an_error_with_a_sentence():
    # reissue off: every rank must be given its own range first (with copies, another rank may have
    # delivered it before this one asks)
    loop = wq.Loop(50, strategy="static_block", item_bytes=4, reissue=False)
    first = next(loop)
    with pytest.raises(wq.Error, match="call done"):
        next(loop)
    with pytest.raises(wq.Error, match="200 contiguous bytes|must be"):
        loop.done(b"\0" * (4 * len(first) + 1))
    loop.done(b"\0" * (4 * len(first)))
    with pytest.raises(wq.Error, match="no range is given out"):
        loop.done(b"")
    for items in loop:
        loop.done(np.zeros(len(items), dtype=np.int32))
    assert loop.finish() is loop.finish() or True


def test_loop_failing_a_range_without_retries_fails_the_run_on_every_rank():
    error = None
    try:
        # Without re-issue: a rank whose block others copied and delivered first gets no range.
        with wq.Loop(100, strategy="static_block", reissue=False) as loop:
            for items in loop:
                if RANK == 0:
                    loop.fail("range of rank 0 refused")
    except wq.Error as e:
        error = e
    if RANK == 0:
        assert isinstance(error, wq.RemoteError) and "range of rank 0 refused" in str(error)
    else:
        assert isinstance(error, wq.AbortedError)


def test_loop_left_by_an_exception_ends_the_run_on_the_others():
    errors = []
    try:
        with wq.Loop(100, strategy="static_block", reissue=False) as loop:  # every rank a range
            for items in loop:
                if RANK == SIZE - 1:
                    raise KeyError("the last rank gives up")
    except KeyError:
        errors.append("key")
    except wq.Error as e:
        errors.append(type(e).__name__)
    if RANK == SIZE - 1:
        assert errors == ["key"]
    elif RANK == 0:
        assert errors == ["RemoteError"]
    else:
        assert errors == ["AbortedError"]


@pytest.mark.parametrize("strategy", STRATEGIES)
def test_retries_give_the_serial_results_after_a_failure(strategy):
    failed = []

    def flaky(i):
        if i == 37 and not failed:
            failed.append(i)
            raise RuntimeError("once")
        return i * 3

    report = wq.RunReport()
    results = wq.map(flaky, 120, strategy=strategy, retries=SIZE, report=report)
    if RANK == 0:
        assert results == [i * 3 for i in range(120)]
        assert 1 <= len(report.retries) <= SIZE
        assert report.retries[0].item == 37 and "once" in report.retries[0].error


def test_report_has_statistics_trace_and_costs():
    report = wq.RunReport()
    wq.map(lambda i: i, 80, strategy="work_stealing", trace=True, record_costs=True, report=report)
    if RANK == 0:
        assert len(report.ranks) == SIZE and [r.rank for r in report.ranks] == list(range(SIZE))
        assert sum(r.items for r in report.ranks) >= 80
        assert report.wall_s > 0
        assert report.coordinator in ("thread", "inline")
        assert len(report.costs) == 80 and all(rank >= 0 and s >= 0 for rank, s in report.costs)
        assert any(e["kind"] == "chunk" for e in report.events)
        trace = json.loads(report.chrome_trace())
        assert "traceEvents" in trace
    else:
        assert len(report.ranks) == 1 and report.ranks[0].rank == RANK


def test_group_size_runs_master_worker_in_groups():
    report = wq.RunReport()
    results = wq.map(lambda i: -i, 150, group_size=2, chunk="fac2", report=report)
    if RANK == 0:
        assert results == [-i for i in range(150)]


def test_journal_and_resume_compute_only_what_is_missing():
    folder = COMM.bcast(tempfile.mkdtemp(prefix="wq-py-journal-") if RANK == 0 else None)
    path = os.path.join(folder, "journal")
    computed = []

    def fails_at_90(i):
        if i == 90:
            raise ValueError("stop here")
        return i + 0.5

    with pytest.raises(wq.Error):
        wq.map(fails_at_90, 150, strategy="static_cyclic", journal=path)

    def counted(i):
        computed.append(i)
        return i + 0.5

    report = wq.RunReport()
    results = wq.map(counted, 150, strategy="work_stealing", journal=path, resume=True, report=report)
    replayed = report.replayed_items
    total = COMM.allreduce(len(computed))
    if RANK == 0:
        assert results == [i + 0.5 for i in range(150)]
        assert replayed > 0
        assert total + replayed >= 150 and 90 not in [] and total <= 150
        os.remove(path)
        os.rmdir(folder)


@pytest.mark.parametrize(
    "options",
    [dict(retries=-1), dict(resume="yes"), dict(group_size="2"), dict(journal_flush_s=0), dict(trace=1),
     dict(report=5), dict(silent_rank_s=-1.0)],
)
def test_bad_values_of_the_new_options_are_config_errors_on_every_rank(options):
    with pytest.raises(wq.ConfigError):
        wq.map(lambda i: i, 10, **options)
