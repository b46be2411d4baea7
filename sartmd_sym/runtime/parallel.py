"""Both cores for a kernel over independent items: contiguous spans, one Python thread each.

A batch's rows (``batch``) and lane groups (``runtime.lanes``) are independent. Each kernel is a
serial compiled loop over the items ``[lo, hi)`` that releases the GIL (``nogil=True``);
:func:`run_spans` splits the items into ``numba.get_num_threads()`` contiguous spans (Numba's own
static schedule) and runs one span per thread. A ``prange`` over the items would give the same
schedule but compile the kernel a second time into Numba's parallel gufunc (about a third of the
lane kernel's cold compile on this machine).
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import numba


def spans(n: int, threads: int) -> list[tuple[int, int]]:
    """``[0, n)`` as at most ``threads`` contiguous, non-empty spans of sizes differing by one at most."""
    threads = max(1, min(threads, n))
    bounds = [n * k // threads for k in range(threads + 1)]
    return [(lo, hi) for lo, hi in zip(bounds[:-1], bounds[1:]) if hi > lo]


def run_spans(fn, n: int) -> None:
    """``fn(lo, hi)`` over the spans of ``[0, n)`` (:func:`spans`), one thread each of
    ``numba.get_num_threads()``; an exception in a span is raised here once every span ended."""
    parts = spans(n, numba.get_num_threads())
    if len(parts) <= 1:
        for lo, hi in parts:
            fn(lo, hi)
        return
    with ThreadPoolExecutor(len(parts)) as pool:
        futures = [pool.submit(fn, lo, hi) for lo, hi in parts]
    for f in futures:
        f.result()
