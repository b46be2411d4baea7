"""``runtime.parallel``: the spans a kernel's items are split into, one thread each."""

from __future__ import annotations

import threading

import numba
import pytest

from sartmd_sym.runtime import parallel


@pytest.mark.parametrize("n, threads, expected", [
    (10, 2, [(0, 5), (5, 10)]),
    (7, 2, [(0, 3), (3, 7)]),
    (1, 2, [(0, 1)]),
    (5, 8, [(0, 1), (1, 2), (2, 3), (3, 4), (4, 5)]),
    (0, 2, []),
    (9, 1, [(0, 9)]),
])
def test_spans_cover_the_items_once_in_order(n, threads, expected):
    got = parallel.spans(n, threads)
    assert got == expected
    sizes = [hi - lo for lo, hi in got]
    assert sum(sizes) == n and (not sizes or max(sizes) - min(sizes) <= 1)


def test_run_spans_runs_each_span_once_and_the_spans_at_once():
    """Every span runs once; with two threads the two spans run at the same time (each waits at a
    barrier for the other: run one after the other they would time out)."""
    spans = parallel.spans(11, numba.get_num_threads())
    barrier = threading.Barrier(len(spans))
    seen, lock = [], threading.Lock()

    def fn(lo, hi):
        barrier.wait(timeout=30)
        with lock:
            seen.append((lo, hi))

    parallel.run_spans(fn, 11)
    assert sorted(seen) == spans


def test_run_spans_follows_numba_threads_and_raises_a_spans_error():
    before = numba.get_num_threads()
    try:
        numba.set_num_threads(1)
        calls = []
        parallel.run_spans(lambda lo, hi: calls.append((lo, hi)), 6)
        assert calls == [(0, 6)]
    finally:
        numba.set_num_threads(before)

    def fn(lo, hi):
        if lo > 0:
            raise ValueError(f"span {lo}")

    if numba.get_num_threads() > 1:
        with pytest.raises(ValueError, match="span"):
            parallel.run_spans(fn, 4)
