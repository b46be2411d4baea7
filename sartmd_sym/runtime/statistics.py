"""The output statistics of a run: one declared list, and the compiled code every kernel runs.

``STATISTICS`` is the list. Each entry (`Statistic`) declares a name suffix, a unit rule, a
compiled update ``(acc, value) -> acc`` run on every sample, a finish ``(acc, n_samples) ->
value`` run once at the end, the accumulator's initial value, and whether the interpolated peaks
refine it. Every entry summarises every response and every storey drift of a run, laid out as
``names`` says:

- the responses q, q̇, q̈ of every coordinate (``RESPONSES``; q̈ absolute on the structure's
  floors under base motion), entry k's block at [k·3n, (k + 1)·3n), coordinate c's response i
  at 3c + i in it: ``<q><response>_<suffix>``;
- then per storey of a shear frame (drift x_i − x_(i−1), floor 0 the ground) every entry:
  ``drift<i>_<suffix>``, storey i's entry k at K·3n + K·(i − 1) + k (K entries).

The update and finish are plain Python in the subset Numba compiles (functions or lambdas of
this module). `compile_statistics` writes the kernels' code from the list, one function per
path, with every entry unrolled into it, and compiles it: `start` (the initial values),
`sample` (one run's sample: ``integrator._loop``, and the lane kernel lane by lane), `sample_lanes`
(every lane of a group at once, loops over the lanes that vectorize), `finish` and
`overflowed`. So a statistic added to ``STATISTICS`` reaches both kernels, `names` (and with it
``integrator.stat_names``, the summaries and the batch's and sweep's columns) with no other edit.

Refined entries (``refined=True``): where ``simulation.peaks`` asks, the update is also fed,
between samples, the interpolated peaks |.| of each step (`hermite_peak` for q on [t − dt, t]
from the values and rates, and for q̇ from q̇ and its slope; `parabola_peak` for q̈ at t − dt).
Such an update must be a running maximum of |value| (a candidate not above the accumulator
leaves it unchanged): the lanes skip a coordinate's Hermite peaks when no lane's
`hermite_bound` exceeds its accumulator.
"""

from __future__ import annotations

import linecache
import math
import types
from dataclasses import dataclass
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


def _over_slots(K: int, signature: str, value: str) -> list[str]:
    """The source of ``def <signature>`` setting every accumulator of one run (entry k's slot
    ``s``) to ``value.format(k=k, slot=s)``."""
    resp = [f"        stats[{k} * n3 + j] = " + value.format(k=k, slot=f"stats[{k} * n3 + j]") for k in range(K)]
    storey = [f"        stats[j + {k}] = " + value.format(k=k, slot=f"stats[j + {k}]") for k in range(K)]
    return [f"def {signature}:", "    n3 = 3 * n", "    for j in range(n3):", *resp,
            "    for c in range(floors):", f"        j = {K} * n3 + {K} * c", *storey, "", ""]


def _lines(entries: tuple) -> list[str]:
    """The source of the kernels' statistics functions for ``entries`` (see `compile_statistics`)."""
    K = len(entries)
    every = range(K)
    refined = [k for k in every if entries[k].refined]
    out = [
        *_over_slots(K, "start(stats, n, floors)", "_i{k}"),
        *_over_slots(K, "finish(stats, n, floors, n_samples)", "_f{k}({slot}, n_samples)"),
        "def overflowed(stats, n, floors):",
        f"    for j in range({K} * (3 * n + floors)):",
        "        if not math.isfinite(stats[j]):",
        "            return True",
        "    return False",
        "",
        "",
        "def sample(stats, z, acc, a0, slope, s0, hold, n, floors, dt, step, peaks):",
        "    n3 = 3 * n",
        "    for c in range(floors):",
        "        d = z[c] - (z[c - 1] if c > 0 else 0.0)",
        f"        j = {K} * n3 + {K} * c",
        *[f"        stats[j + {k}] = _u{k}(stats[j + {k}], d)" for k in every],
        "    for c in range(n):",
        "        for i in range(3):",
        "            r = z[c] if i == 0 else (z[n + c] if i == 1 else acc[a0 + c])",
        "            j = 3 * c + i",
        *[f"            stats[{k} * n3 + j] = _u{k}(stats[{k} * n3 + j], r)" for k in every],
    ]
    if refined:
        out += [
            "        if peaks and step >= 1:",
            "            j = 3 * c",
            "            a = hermite_peak(hold[0, c], hold[1, c] * dt, z[c], z[n + c] * dt)",
            *[f"            stats[{k} * n3 + j] = _u{k}(stats[{k} * n3 + j], a)" for k in refined],
            "            a = hermite_peak(hold[1, c], hold[4, c] * dt, z[n + c], slope[s0 + c] * dt)",
            *[f"            stats[{k} * n3 + j + 1] = _u{k}(stats[{k} * n3 + j + 1], a)" for k in refined],
            "            if step >= 2:",
            "                a = parabola_peak(hold[3, c], hold[2, c], acc[a0 + c])",
            *[f"                stats[{k} * n3 + j + 2] = _u{k}(stats[{k} * n3 + j + 2], a)" for k in refined],
            "    if peaks:",
            "        for c in range(n):",
            "            hold[3, c] = hold[2, c]",
            "            hold[0, c], hold[1, c], hold[2, c] = z[c], z[n + c], acc[a0 + c]",
            "            hold[4, c] = slope[s0 + c]",
        ]
    out += [
        "",
        "",
        "def sample_lanes(stats, Z, acc, a0, slope, s0, hold, n, floors, dt, step, peaks):",
        "    L = Z.shape[1]",
        "    n3 = 3 * n",
        "    hermite = peaks and step >= 1",
        "    parabola = peaks and step >= 2",
        "    for c in range(floors):",
        f"        j = {K} * n3 + {K} * c",
        "        for l in range(L):",
        "            d = Z[c, l] - (Z[c - 1, l] if c > 0 else 0.0)",
        *[f"            stats[j + {k}, l] = _u{k}(stats[j + {k}, l], d)" for k in every],
        "    for c in range(n):",
        "        j = 3 * c",
        "        need_q = 0",
        "        need_v = 0",
        "        for l in range(L):",
        "            r0, r1, r2 = Z[c, l], Z[n + c, l], acc[a0 + c, l]",
        *[f"            v{k}_{i} = _u{k}(stats[{k} * n3 + j + {i}, l], r{i})" for k in every for i in range(3)],
    ]
    if refined:
        q_any = " | ".join(f"(bound > v{k}_0)" for k in refined)
        v_any = " | ".join(f"(bound > v{k}_1)" for k in refined)
        out += [
            "            if hermite:",
            "                bound = hermite_bound(hold[0, c, l], hold[1, c, l] * dt, r0, r1 * dt)",
            f"                need_q += 1 if {q_any} else 0",
            "                bound = hermite_bound(hold[1, c, l], hold[4, c, l] * dt, r1, slope[s0 + c, l] * dt)",
            f"                need_v += 1 if {v_any} else 0",
            "            if parabola:",
            "                a = parabola_peak(hold[3, c, l], hold[2, c, l], r2)",
            *[f"                v{k}_2 = _u{k}(v{k}_2, a)" for k in refined],
        ]
    out += [f"            stats[{k} * n3 + j + {i}, l] = v{k}_{i}" for k in every for i in range(3)]
    if refined:
        out += [
            "        if need_q > 0:",
            "            for l in range(L):",
            "                a = hermite_peak(hold[0, c, l], hold[1, c, l] * dt, Z[c, l], Z[n + c, l] * dt)",
            *[f"                stats[{k} * n3 + j, l] = _u{k}(stats[{k} * n3 + j, l], a)" for k in refined],
            "        if need_v > 0:",
            "            for l in range(L):",
            "                a = hermite_peak(hold[1, c, l], hold[4, c, l] * dt, Z[n + c, l], slope[s0 + c, l] * dt)",
            *[f"                stats[{k} * n3 + j + 1, l] = _u{k}(stats[{k} * n3 + j + 1, l], a)" for k in refined],
            "        if peaks:",
            "            for l in range(L):",
            "                hold[3, c, l] = hold[2, c, l]",
            "                hold[0, c, l], hold[1, c, l], hold[2, c, l] = Z[c, l], Z[n + c, l], acc[a0 + c, l]",
            "                hold[4, c, l] = slope[s0 + c, l]",
        ]
    return out


#: what each compiled function does (`compile_statistics`)
_DOCS = {
    "start": "Set every accumulator of one run (``stats`` of `count` (n, floors) entries) to its init.",
    "finish": "Finish one run's accumulators in place after ``n_samples`` samples.",
    "overflowed": "True when any statistic of one run is not finite (its accumulator overflowed "
                  "though the state did not).",
    "sample": "One sample of one run: ``z`` its state (q at [c], q̇ at [n + c]), ``acc[a0 + c]`` the "
              "acceleration it summarises, ``slope[s0 + c]`` q̇'s rate for the Hermite peak of q̇ "
              "(relative, as q̇), ``hold`` (HOLD_ROWS, n) the previous samples, ``peaks`` "
              "interpolated peaks on, ``step`` the sample's index, ``dt`` the step (s).",
    "sample_lanes": "`sample` for every lane l of a group (column l of ``stats``, ``Z``, ``acc``, "
                    "``slope``, ``hold[:, :, l]``), every lane alive and of one peak mode: loops "
                    "over the lanes written as selects, and a coordinate's Hermite peaks only where "
                    "some lane's `hermite_bound` exceeds its accumulator (the skipped peaks change "
                    "no result).",
}


def compile_statistics(entries: tuple) -> types.SimpleNamespace:
    """The kernels' statistics functions for the declared ``entries``, compiled (inlined where
    called): ``start``, ``sample``, ``sample_lanes``, ``finish``, ``overflowed`` (``_DOCS``).
    Their source is written from the entries with each entry's update unrolled in (``_lines``;
    ``.source`` holds it) — the same floating-point operations per accumulator whichever path
    runs, so the lane kernel stays bit-identical to the single run."""
    check(entries)
    source = "\n".join(_lines(entries)) + "\n"
    filename = f"<statistics compiled from {__name__}.STATISTICS>"
    linecache.cache[filename] = (len(source), None, source.splitlines(True), filename)
    space = {"__name__": __name__, "math": math, "hermite_peak": hermite_peak, "hermite_bound": hermite_bound,
             "parabola_peak": parabola_peak}
    for k, s in enumerate(entries):
        space[f"_u{k}"] = njit(inline="always")(s.update)
        space[f"_f{k}"] = njit(inline="always")(s.finish)
        space[f"_i{k}"] = s.init
    exec(compile(source, filename, "exec"), space)  # noqa: S102 - the source is written above
    out = {"source": source, "entries": entries}
    for name, doc in _DOCS.items():
        fn = space[name]
        fn.__doc__ = doc
        out[name] = njit(inline="always")(fn)
    return types.SimpleNamespace(**out)


_KERNELS = compile_statistics(STATISTICS)
start, sample, sample_lanes = _KERNELS.start, _KERNELS.sample, _KERNELS.sample_lanes
finish, overflowed = _KERNELS.finish, _KERNELS.overflowed
