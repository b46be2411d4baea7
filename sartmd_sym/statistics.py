"""The output statistics of a run, declared: one list every kernel's statistics code is written from.

``STATISTICS`` is the list. Each entry (`Statistic`) declares a name suffix, a unit rule, an
update ``(acc, value) -> acc`` run on every sample, a finish ``(acc, n_samples) -> value`` run
once at the end, the accumulator's initial value, and whether the interpolated peaks refine it.
Every entry summarises every response and every storey drift of a run, laid out as `names` says:

- the responses q, q̇, q̈ of every coordinate (``RESPONSES``; q̈ absolute on the structure's
  floors under base motion), entry k's block at [k·3n, (k + 1)·3n), coordinate c's response i
  at 3c + i in it: ``<q><response>_<suffix>``;
- then per storey of a shear frame (drift x_i − x_(i−1), floor 0 the ground) every entry:
  ``drift<i>_<suffix>``, storey i's entry k at K·3n + K·(i − 1) + k (K entries).

The update and finish are plain Python in the subset Numba compiles (functions or lambdas of
this module). ``sartmd derive`` writes the kernels' code from the list into
``generated/statistics.py`` (`sartmd_sym.codegen.statistics.statistics_source`), one function per
path with every entry unrolled into it: `start`, `sample` (one run's sample), `sample_lanes`
(every lane of a group at once), `finish` and `overflowed`; `sartmd_sym.runtime.statistics`
re-exports them and refuses a list edited since (`source_digest`). So a statistic added here
reaches both kernels, `names` (and with it ``integrator.stat_names``, the summaries and the
batch's and sweep's columns) after ``sartmd derive``, with no other edit.

Refined entries (``refined=True``): where ``simulation.peaks`` asks, the update is also fed,
between samples, the interpolated peaks |.| of each step (`hermite_peak` for q on [t − dt, t]
from the values and rates, and for q̇ from q̇ and its slope; `parabola_peak` for q̈ at t − dt).
Such an update must be a running maximum of |value| (a candidate not above the accumulator
leaves it unchanged): the lanes skip a coordinate's Hermite peaks when no lane's
`hermite_bound` exceeds its accumulator.
"""

from __future__ import annotations

import hashlib
import math
import types
from dataclasses import dataclass
from pathlib import Path
from typing import Callable

from numba import njit

#: the responses of a coordinate q: q, q̇, q̈ (name suffixes)
RESPONSES = ("", "_dot", "_ddot")
#: unit rules: the unit of the quantity summarised, or dimensionless
UNIT_RULES = ("same", "-")
#: rows of the statistics' state between samples (`new_hold`): q, q̇, q̈ and the velocity's
#: slope at the previous sample, and q̈ at the one before
HOLD_ROWS = 5


@dataclass(frozen=True)
class Statistic:
    """One declared statistic.

    Attributes
    ----------
    suffix : str
        Name suffix: ``<quantity>_<suffix>`` (an identifier).
    update : callable
        ``(acc, value) -> acc`` on every sample ``value`` (the quantity's SI unit), compiled.
    finish : callable
        ``(acc, n_samples) -> statistic`` at the end of the run, compiled.
    init : float
        The accumulator's value before the first sample.
    unit : str
        Unit rule (``UNIT_RULES``): ``"same"`` the quantity's unit, ``"-"`` dimensionless.
    refined : bool
        The interpolated peaks refine it (a running maximum of |value|).
    """

    suffix: str
    update: Callable
    finish: Callable
    init: float = 0.0
    unit: str = "same"
    refined: bool = False

    def __post_init__(self) -> None:
        if not self.suffix.isidentifier():
            raise ValueError(f"statistic suffix {self.suffix!r} is not an identifier")
        if self.unit not in UNIT_RULES:
            raise ValueError(f"statistic {self.suffix!r}: unit rule {self.unit!r} is not one of {UNIT_RULES}")
        for role in ("update", "finish"):
            fn = getattr(self, role)
            if not isinstance(fn, types.FunctionType) or fn.__code__.co_argcount != 2:
                raise ValueError(f"statistic {self.suffix!r}: {role} must be a function of two arguments")
        if not isinstance(self.init, float):
            raise ValueError(f"statistic {self.suffix!r}: init must be a float")

    def unit_of(self, unit: str) -> str:
        """The SI unit of this statistic of a quantity in ``unit``."""
        return unit if self.unit == "same" else "-"


def running_max(acc, value):
    """The running max |.| (a select: a NaN sample never wins)."""
    a = abs(value)
    return a if a > acc else acc


def sum_of_squares(acc, value):
    """The running sum of squares."""
    return acc + value * value


def as_is(acc, n_samples):
    """The accumulator itself."""
    return acc


def root_mean(acc, n_samples):
    """√(sum / samples): the RMS of a sum of squares."""
    return math.sqrt(acc / n_samples)


#: The declared statistics: every response and storey drift of a run gets each, in this order.
STATISTICS = (
    Statistic("max", update=running_max, finish=as_is, refined=True),
    Statistic("rms", update=sum_of_squares, finish=root_mean),
)

#: the statistics' name suffixes (``("max", "rms")``), for the summaries' columns
SUFFIXES = tuple(s.suffix for s in STATISTICS)


def check(entries: tuple) -> None:
    """Refuse a list of statistics the kernels cannot lay out: no entry, or a suffix twice."""
    if not entries or not all(isinstance(s, Statistic) for s in entries):
        raise ValueError("STATISTICS must be a non-empty tuple of Statistic")
    suffixes = [s.suffix for s in entries]
    if len(set(suffixes)) != len(suffixes):
        raise ValueError(f"statistic suffixes repeat: {suffixes}")


def names(coords: tuple[str, ...], floors: int = 0, entries: tuple = STATISTICS) -> tuple[str, ...]:
    """Statistic names of a run with coordinates ``coords`` and ``floors`` storeys (0: none)."""
    resp = [f"{q}{k}" for q in coords for k in RESPONSES]
    out = tuple(f"{r}_{s.suffix}" for s in entries for r in resp)
    return out + tuple(f"drift{i + 1}_{s.suffix}" for i in range(floors) for s in entries)


def units(coord_units: tuple[str, ...], floors: int = 0, entries: tuple = STATISTICS) -> tuple[str, ...]:
    """SI units of ``names`` for coordinates in ``coord_units`` (the storey drifts in m)."""
    resp = [u for unit in coord_units for u in (unit, f"{unit}/s", f"{unit}/s^2")]
    out = tuple(s.unit_of(u) for s in entries for u in resp)
    return out + tuple(s.unit_of("m") for _ in range(floors) for s in entries)


def count(n: int, floors: int = 0, entries: tuple = STATISTICS) -> int:
    """Length of the statistics vector of n coordinates and ``floors`` storeys."""
    return len(entries) * (3 * n + floors)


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


def entry(entries: tuple, k: int) -> Statistic:
    """Entry ``k`` of ``entries`` as the generated code binds it; where the list has lost
    entries since the file was written, the first one in their place (so the stale file still
    imports, and `sartmd_sym.runtime.statistics.check_generated` refuses the run, as the run
    never compiles it)."""
    return entries[k] if k < len(entries) else entries[0]


def source_digest() -> str:
    """sha256 of this module's source: the digest ``generated/statistics.py`` is written with, so
    a list edited without ``sartmd derive`` is refused (`sartmd_sym.runtime.statistics.check_generated`)."""
    return hashlib.sha256(Path(__file__).read_bytes()).hexdigest()
