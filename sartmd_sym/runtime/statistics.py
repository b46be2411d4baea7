"""The statistics every kernel runs: the declared list (``sartmd_sym.statistics``) and its
compiled code (``generated/statistics.py``), with the blow-up checks of the state.

Re-exported here for the kernels: the declarations (`Statistic`, ``STATISTICS``, `names`,
`units`, `count`, the peak rules) and the compiled `start`, `sample`, `sample_lanes`, `finish`
and `overflowed`. `check_generated` refuses a list edited since ``sartmd derive`` wrote the
compiled code (it would lay the statistics out under the wrong names).
"""

from __future__ import annotations

import math

from numba import njit

from sartmd_sym.generated import statistics as _generated
from sartmd_sym.statistics import (  # noqa: F401 - the kernels' names for the declarations
    HOLD_ROWS, RESPONSES, STATISTICS, SUFFIXES, UNIT_RULES, Statistic, as_is, check, count, hermite_bound,
    hermite_peak, names, parabola_peak, root_mean, running_max, source_digest, sum_of_squares, units)

start, sample, sample_lanes = _generated.start, _generated.sample, _generated.sample_lanes
finish, overflowed = _generated.finish, _generated.overflowed


class StaleStatistics(RuntimeError):
    """generated/statistics.py was not written from the declared list: run ``sartmd derive``."""


def check_generated() -> None:
    """Raise `StaleStatistics` unless generated/statistics.py was written from
    ``sartmd_sym/statistics.py`` as it is."""
    if _generated.SUFFIXES != SUFFIXES or _generated.DIGEST != source_digest():
        raise StaleStatistics("the declared statistics changed since generated/statistics.py was written "
                              f"(statistics {SUFFIXES}, generated for {_generated.SUFFIXES}): run `sartmd derive`")


@njit(cache=True, inline="always")
def finite_state(z, dz, m):
    """True when the first ``m`` entries of the state ``z`` and of its rate ``dz`` are finite (else
    the run has blown up at this step and its statistics stop before it)."""
    finite = True
    for j in range(m):
        if not math.isfinite(z[j]) or not math.isfinite(dz[j]):
            finite = False
    return finite


@njit(cache=True, inline="always")
def finite_lanes(Z, K, m, chk):
    """True when the first ``m`` rows of every lane's state ``Z`` and rate ``K`` are finite: a
    loop over the lanes that vectorizes (``x * 0`` is NaN exactly when x is not finite; ``chk``
    a scratch row of the lanes)."""
    L = Z.shape[1]
    for l in range(L):
        chk[l] = 0.0
    for j in range(m):
        for l in range(L):
            chk[l] += Z[j, l] * 0.0 + K[j, l] * 0.0
    finite = True
    for l in range(L):
        if chk[l] != chk[l]:
            finite = False
    return finite
