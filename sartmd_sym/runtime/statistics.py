"""The output statistics of a run, declared once, and their compiled update, finish and checks.

A run's statistics vector (``stat_names``) is laid out from the declared lists:

- ``RESPONSE_STATISTICS`` over the responses q, q̇, q̈ of every coordinate (``RESPONSES``): every
  response's first statistic, then every response's second (``<q><kind>_max``, then
  ``<q><kind>_rms``);
- ``STOREY_STATISTICS`` per storey of a shear frame, after those: ``drift<i>_max``,
  ``drift<i>_rms`` for storey i = 1..N.

Each entry names its update (``PEAK``: the running max |.|, refined by the interpolated peaks;
``SQUARES``: the sum of squares) and its finish (``NONE``, or ``ROOT_MEAN``: √(sum / samples)).
The compiled kernels (``integrator._loop``, ``lanes._group``) update through :func:`peak` and
:func:`squares`, finish through :func:`finish` and check through :func:`overflowed`, all read
from these declarations; the batch's and the summaries' columns read ``stat_names``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

#: update codes
PEAK, SQUARES = 0, 1
#: finish codes
NONE, ROOT_MEAN = 0, 1


@dataclass(frozen=True)
class Statistic:
    """One declared statistic: its name suffix, its update and finish codes, and its unit rule
    (``"same"``: the unit of the quantity it summarises)."""

    suffix: str
    update: int
    finish: int
    unit: str = "same"

    def __post_init__(self) -> None:
        if not self.suffix.isidentifier():
            raise ValueError(f"statistic suffix {self.suffix!r} is not an identifier")
        if self.update not in (PEAK, SQUARES) or self.finish not in (NONE, ROOT_MEAN):
            raise ValueError(f"statistic {self.suffix!r}: unknown update or finish code")


#: the responses of a coordinate q: q, q̇, q̈ (name suffixes)
RESPONSES = ("", "_dot", "_ddot")
#: per response: max |.| (interpolated within each step when ``simulation.peaks`` asks), RMS
RESPONSE_STATISTICS = (Statistic("max", PEAK, NONE), Statistic("rms", SQUARES, ROOT_MEAN))
#: per storey of a frame run: the inter-storey drift's max |.| and RMS
STOREY_STATISTICS = (Statistic("max", PEAK, NONE), Statistic("rms", SQUARES, ROOT_MEAN))

#: the per-response statistics' name suffixes (``("max", "rms")``), for the summaries' columns
RESPONSE_SUFFIXES = tuple(s.suffix for s in RESPONSE_STATISTICS)
#: finish codes as the kernels read them: the block of every response's entry k is
#: [k n3, (k + 1) n3); storey i's entry k is at 2 n3 + 2 i + k
RESPONSE_FINISH = tuple(s.finish for s in RESPONSE_STATISTICS)
STOREY_FINISH = tuple(s.finish for s in STOREY_STATISTICS)
if [s.update for s in RESPONSE_STATISTICS] != [PEAK, SQUARES] or \
        [s.update for s in STOREY_STATISTICS] != [PEAK, SQUARES]:
    raise ValueError("the kernels accumulate a peak then a sum of squares per quantity")


def names(coords: tuple[str, ...], floors: int = 0) -> tuple[str, ...]:
    """Statistic names of a run with coordinates ``coords`` and ``floors`` storeys (0: none)."""
    resp = [f"{q}{k}" for q in coords for k in RESPONSES]
    out = tuple(f"{r}_{s.suffix}" for s in RESPONSE_STATISTICS for r in resp)
    return out + tuple(f"drift{i + 1}_{s.suffix}" for i in range(floors) for s in STOREY_STATISTICS)


def count(n: int, floors: int = 0) -> int:
    """Length of the statistics vector of n coordinates and ``floors`` storeys."""
    return 3 * n * len(RESPONSE_STATISTICS) + floors * len(STOREY_STATISTICS)


@njit(cache=True, inline="always")
def peak(running, a):
    """The running peak after a candidate ``a`` (a select: a NaN candidate never wins)."""
    return a if a > running else running


@njit(cache=True, inline="always")
def squares(running, r):
    """The running sum of squares after the sample ``r``."""
    return running + r * r


@njit(cache=True, inline="always")
def hermite_peak(p0, m0, p1, m1):
    """max |p(s)| over s in [0, 1] of the cubic Hermite with values p0, p1 and slopes m0, m1
    (slopes per unit s, i.e. the rates times the step): the ends and the interior roots of
    p'(s) = 3a s² + 2b s + m0, written as selects so a loop over lanes vectorizes."""
    a = 2.0 * (p0 - p1) + m0 + m1
    b = 3.0 * (p1 - p0) - 2.0 * m0 - m1
    x0, x1 = abs(p0), abs(p1)
    best = x1 if x1 > x0 else x0
    disc = b * b - 3.0 * a * m0
    root = math.sqrt(disc) if disc >= 0.0 else 0.0
    cubic = (a != 0.0) & (disc >= 0.0)
    den = 3.0 * a if a != 0.0 else 1.0
    s = (-b + root) / den
    v = abs(((a * s + b) * s + m0) * s + p0)
    best = v if cubic & (0.0 < s) & (s < 1.0) & (v > best) else best
    s = (-b - root) / den
    v = abs(((a * s + b) * s + m0) * s + p0)
    best = v if cubic & (0.0 < s) & (s < 1.0) & (v > best) else best
    s = -m0 / (2.0 * b if b != 0.0 else 1.0)
    v = abs((b * s + m0) * s + p0)
    best = v if (a == 0.0) & (b != 0.0) & (0.0 < s) & (s < 1.0) & (v > best) else best
    return best


@njit(cache=True, inline="always")
def hermite_bound(p0, m0, p1, m1):
    """An upper bound of every interior candidate :func:`hermite_peak` computes (the same a and
    b): for 0 < s < 1 each rounded step of abs(((a s + b) s + m0) s + p0) stays below the rounded
    partial sums of |a| + |b| + |m0| + |p0| (rounding is monotone, |x s| <= |x|). Its peak can
    therefore raise a running maximum only where this bound exceeds it; inf on overflow."""
    a = 2.0 * (p0 - p1) + m0 + m1
    b = 3.0 * (p1 - p0) - 2.0 * m0 - m1
    return ((abs(a) + abs(b)) + abs(m0)) + abs(p0)


@njit(cache=True, inline="always")
def parabola_peak(y0, y1, y2):
    """|vertex| of the parabola through equally spaced samples y0, y1, y2 when the middle one is
    the largest in magnitude (a local extremum), else |y1| (selects)."""
    a1 = abs(y1)
    curv = y0 - 2.0 * y1 + y2
    v = abs(y1 - (y2 - y0) * (y2 - y0) / (8.0 * (curv if curv != 0.0 else 1.0)))
    return v if (a1 >= abs(y0)) & (a1 >= abs(y2)) & (curv != 0.0) else a1


@njit(cache=True, inline="always")
def finish(stats, n, floors, n_samples):
    """Finish the accumulated statistics of one run in place (``stats`` of ``count(n, floors)``
    entries, ``n_samples`` samples): every declared ``ROOT_MEAN`` entry becomes √(sum/samples)."""
    n3 = 3 * n
    for k in range(len(RESPONSE_FINISH)):
        if RESPONSE_FINISH[k] == ROOT_MEAN:
            for j in range(k * n3, (k + 1) * n3):
                stats[j] = math.sqrt(stats[j] / n_samples)
    for k in range(len(STOREY_FINISH)):
        if STOREY_FINISH[k] == ROOT_MEAN:
            for c in range(floors):
                j = 2 * n3 + 2 * c + k
                stats[j] = math.sqrt(stats[j] / n_samples)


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
def overflowed(stats):
    """True when any statistic is not finite (its squares overflowed though the state did not)."""
    for j in range(stats.shape[0]):
        if not math.isfinite(stats[j]):
            return True
    return False
