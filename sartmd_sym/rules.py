"""The numerical rules of a valid run, each written once as a broadcasting function.

Every function here works like a NumPy ufunc: called with floats it returns a float or a bool
(`config` and `runtime.simulate.prepare` call it so, and raise the `ConfigError` naming the
field when a rule fails), called with arrays it returns an array (`columns` calls it so, one
element per batch row). One function, one sequence of floating-point operations: a batch row's
numbers are bit-identical to its single run's because they are computed by the same code.

Non-finite intermediate values (an overflowing law, a division by zero) are not errors here: a
float path's ``OverflowError``/``ZeroDivisionError``/``ValueError`` becomes ``inf``, an array
path computes under ``np.errstate(all="ignore")``, and the rule's result says "not finite".

This module depends on NumPy and `sartmd_sym.constants` only.
"""

from __future__ import annotations

import math
from typing import Any, Callable

import numpy as np

from sartmd_sym.constants import limit_or_none

__all__ = [
    "MAX_MASS_RATIO",
    "RK4_REAL_AXIS_LIMIT",
    "RK4_SAFETY",
    "RK4_LIMIT",
    "number_ok",
    "integral_ok",
    "within_bounds",
    "damping_coefficient",
    "ratio_finite",
    "DeviceLaws",
    "device_laws",
    "laws_finite",
    "tunable_tunes",
    "mass_ratio_ok",
    "in_range",
    "lag_resolved",
    "follower_resolved",
    "rk4_step_ok",
    "first_command",
    "tuner_period",
    "actuator_limit",
    "performance_index",
    "resource_ratios",
]

#: Largest absorber effective mass over the primary mass (-): beyond it the 2-DOF mass matrix,
#: written in the stroke coordinate, loses its determinant to rounding.
MAX_MASS_RATIO = 1e9
#: Real-axis stability limit of the classical 4th-order Runge-Kutta method:
#: ``|lambda| * dt <= 2.785`` for real negative eigenvalues ``lambda`` (-).
RK4_REAL_AXIS_LIMIT = 2.785
#: The one safety factor on `RK4_REAL_AXIS_LIMIT` (-): `rk4_step_ok` refuses
#: ``omega_max * dt > RK4_REAL_AXIS_LIMIT * RK4_SAFETY`` (= 2.089), leaving a margin for the
#: damping's and the moving input's shift of the eigenvalues off the real axis.
RK4_SAFETY = 0.75
#: ``RK4_REAL_AXIS_LIMIT * RK4_SAFETY`` (-).
RK4_LIMIT = RK4_REAL_AXIS_LIMIT * RK4_SAFETY


def _scalar(x: Any) -> Any:
    """A 0-d result as a Python float or bool (the float path's type), an array as it is."""
    if isinstance(x, np.ndarray) and x.ndim == 0 or isinstance(x, np.generic):
        return x.item()
    return x


def _safe(compute: Callable[[], Any]) -> Any:
    """``compute()``; inf where a float path overflows or leaves a law's domain; an array path
    with NumPy's floating-point warnings off."""
    with np.errstate(all="ignore"):
        try:
            return _scalar(compute())
        except (OverflowError, ZeroDivisionError, ValueError):
            return math.inf


def _sqrt(x: Any) -> Any:
    return math.sqrt(x) if isinstance(x, float) else np.sqrt(x)


def number_ok(x: Any, allow_inf: bool = False) -> Any:
    """Whether ``x`` is a value a float field takes: finite, or ``+inf`` where the field allows it
    (``Field.allow_inf``: a limit that does not limit)."""
    with np.errstate(invalid="ignore"):
        return _scalar(np.isfinite(x) | (allow_inf & np.equal(x, math.inf)))


def integral_ok(x: Any) -> Any:
    """Whether the number ``x`` is an integer value (finite, no fractional part)."""
    with np.errstate(invalid="ignore"):
        return _scalar(np.isfinite(x) & np.equal(x, np.floor(x)))


def within_bounds(f, x: Any) -> Any:
    """Whether ``x`` lies within the declared bounds of the field ``f`` (``schema.Field``: lo, hi,
    strict when ``lo_open``/``hi_open``); True for an unbounded field. NaN fails a bound."""
    ok: Any = True
    with np.errstate(invalid="ignore"):
        if f.lo is not None:
            ok = ok & ((x > f.lo) if f.lo_open else (x >= f.lo))
        if f.hi is not None:
            ok = ok & ((x < f.hi) if f.hi_open else (x <= f.hi))
    return _scalar(ok)


def damping_coefficient(ratio: Any, stiffness: Any, mass: Any) -> Any:
    """The viscous damping coefficient ``c = 2 zeta sqrt(k m)`` (N s/m) of the damping ratio
    ``ratio`` (-) on the stiffness ``stiffness`` (N/m) and the mass ``mass`` (kg): the primary's
    (K, M) and a device's (its derived k and M̄ at the nominal tunable value)."""
    return _safe(lambda: 2.0 * ratio * _sqrt(stiffness * mass))


def ratio_finite(num: Any, den: Any) -> Any:
    """Whether ``num / den`` is finite (the primary's K/M, a device's k/M̄)."""
    return _scalar(np.isfinite(_safe(lambda: num / den)))


class DeviceLaws(tuple):
    """The derived laws of a device at the ends of its tunable range: ``(m_ends, per_input,
    w2_ends)`` — the effective masses M̄(s) (kg), the mass per unit input squared (None when the
    tunable has no scale parameter) and k(s)/M̄(s) (1/s²), each end a float or an array."""

    __slots__ = ()

    @property
    def masses(self) -> tuple:
        return self[0]

    @property
    def per_input(self) -> Any:
        return self[1]

    @property
    def w2(self) -> tuple:
        return self[2]


def device_laws(laws: dict, params: dict, ends: tuple, scale: str | None = None) -> DeviceLaws:
    """`DeviceLaws` of the device whose generated laws are ``laws`` (``registry.LAWS[kind]``:
    ``mass``, ``stiffness`` of (s, params)) with parameters ``params`` (symbol -> float or array)
    at the tunable values ``ends`` ((lo, hi); (0, 0) for a passive device); ``scale`` is the
    tunable's scale parameter (the input is tunable × scale), None for none."""
    m = tuple(_safe(lambda s=s: laws["mass"](s, params)) for s in ends)
    per_input = None
    if scale is not None:
        per_input = _safe(lambda: (m[1] - laws["mass"](0.0, params)) / (params[scale] * ends[1]) ** 2)
    w2 = tuple(_safe(lambda s=s: laws["stiffness"](s, params) / laws["mass"](s, params)) for s in ends)
    return DeviceLaws((m, per_input, w2))


def _all_finite(*xs: Any) -> Any:
    ok: Any = True
    for x in xs:
        ok = ok & np.isfinite(x)
    return _scalar(ok)


def laws_finite(d: DeviceLaws) -> tuple:
    """(masses finite, mass per input finite, k/M̄ finite) of `device_laws`' result: the three
    things a device's laws must be over its tunable range."""
    per = True if d.per_input is None else _all_finite(d.per_input)
    return _all_finite(*d.masses), per, _all_finite(*d.w2)


def tunable_tunes(d: DeviceLaws) -> Any:
    """Whether the tunable input changes the device's natural frequency: k/M̄ differs at the two
    ends of its range."""
    return _scalar(np.not_equal(d.w2[0], d.w2[1]))


def mass_ratio_ok(m_hi: Any, primary_mass: Any) -> Any:
    """Whether the largest effective mass ``m_hi`` (kg) is at most `MAX_MASS_RATIO` times the
    primary's mass (kg)."""
    return _scalar(np.less_equal(m_hi, MAX_MASS_RATIO * primary_mass))


def in_range(x: Any, lo: Any, hi: Any) -> Any:
    """Whether ``lo <= x <= hi`` (a tunable value in the device's tunable range)."""
    with np.errstate(invalid="ignore"):
        return _scalar(np.less_equal(lo, x) & np.less_equal(x, hi))


def lag_resolved(time_constant: Any, dt: Any) -> Any:
    """Whether the step ``dt`` (s) resolves the first-order actuator lag: ``time_constant >= dt``."""
    return _scalar(np.greater_equal(time_constant, dt))


def follower_resolved(bandwidth: Any, dt: Any) -> Any:
    """Whether the step ``dt`` (s) resolves the second-order follower of natural frequency
    ``bandwidth`` (rad/s): its equivalent lag 2 / bandwidth at least dt, ``bandwidth dt <= 2``."""
    return _scalar(np.less_equal(bandwidth * dt, 2.0))


def rk4_step_ok(omega_max: Any, dt: Any, limit: float = RK4_LIMIT) -> Any:
    """Whether RK4 is stable at the step ``dt`` (s) for the stiffest mode ``omega_max`` (rad/s):
    ``omega_max`` finite and ``omega_max dt <= limit`` (default `RK4_LIMIT`)."""
    with np.errstate(invalid="ignore", over="ignore"):
        return _scalar(np.isfinite(omega_max) & np.less_equal(omega_max * dt, limit))


def first_command(w_at_lo: Any, w_at_hi: Any, lo: Any, hi: Any) -> Any:
    """The STFT tuner's first command before its first estimate: the end of the tunable range
    (``lo``, ``hi``) with the lowest natural frequency (``w_at_lo``, ``w_at_hi``, rad/s)."""
    return _scalar(np.where(np.less_equal(w_at_lo, w_at_hi), lo, hi))


def tuner_period(sample_every: Any, dt: Any, samples_per_update: Any) -> Any:
    """Seconds between two tuner updates: ``sample_every`` integrator steps of ``dt`` (s) per
    controller sample, times the tuner kind's ``samples_per_update`` (``hop`` for stft and
    zero_crossing, 1 for ideal)."""
    return _scalar(np.asarray(sample_every, dtype=float) * dt * samples_per_update)


def actuator_limit(x: Any) -> Any:
    """An actuator limit's value in the compiled control record: ``x`` where finite, else
    `constants.NO_LIMIT` (the stand-in for ∞)."""
    if np.ndim(x) == 0:
        return limit_or_none(float(x))
    return np.vectorize(limit_or_none, otypes=[float])(x)


def performance_index(num: Any, den: Any) -> Any:
    """A performance index ``num / den`` (-): NaN where the uncontrolled response ``den`` is 0."""
    if isinstance(den, (int, float)) and isinstance(num, (int, float)):
        return num / den if den != 0.0 else math.nan
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(den != 0.0, num / np.where(den != 0.0, den, 1.0), math.nan)


def resource_ratios(m: Any, b: Any, rho: Any, host: Any) -> tuple:
    """A device's resources on a host of mass ``host`` (kg): ``(ok, b, m/host, b/host, m_eq/host)``
    from its physical mass ``m`` (kg), its inertance before the clip ``b`` = M̄(s0) − m (kg) and
    ``rho``, the motion of the inertance's reference terminal per unit host motion (None: a device
    without inertance, b = 0 and m_eq = m). m_eq = (m + b (1 − ρ))² / (m + b) is the classical TMD
    it amounts to (`resources.equivalent_tmd_mass`). ``ok`` fails where a value is not finite or
    b < −1e−12 max(m, 1) (a mass law below the device's own mass: not a device); ``b`` is then
    clipped at 0."""
    with np.errstate(all="ignore"):
        m, host = np.asarray(m, float), np.asarray(host, float)
        if rho is None:
            b, m_eq = np.zeros_like(m), m
        else:
            b = np.asarray(b, float)
            m_eq = (m + b * (1.0 - rho)) ** 2 / (m + b)
        ok = np.isfinite(m) & np.isfinite(b) & np.isfinite(m_eq) & ~(b < -1e-12 * np.maximum(m, 1.0))
        b = np.maximum(b, 0.0)
        return tuple(_scalar(x) for x in (ok, b, m / host, b / host, m_eq / host))
