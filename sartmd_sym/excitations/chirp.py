"""A chirp: a force (``chirp``) or ground acceleration (``base_chirp``) ``amplitude sin(phi(t))``
whose frequency sweeps from ``f_start`` to ``f_end`` over ``duration`` (default the run's
``simulation.t_end``), then stays at ``f_end``; the standard test of a frequency tracker.

With T the duration, f0 = f_start and f1 = f_end:

- ``sweep = "linear"``: ``f(t) = f0 + k t``, ``k = (f1 - f0) / T``, and
  ``phi(t) = 2 pi (f0 t + k t**2 / 2)``;
- ``sweep = "log"`` (exponential in time, equal time per octave): ``f(t) = f0 exp(r t)``,
  ``r = ln(f1 / f0) / T``, and ``phi(t) = 2 pi f0 expm1(r t) / r`` (``2 pi f0 t`` when r = 0);

for ``t > T``, ``phi(t) = phi(T) + 2 pi f1 (t - T)``; the value is 0 for ``t < 0``. The phase is
``2 pi int_0^t f dtau`` in closed form, and the true frequency ``f(t)`` is known (the ideal tuner
tracks it).

``e`` = [amplitude, f0 (Hz), f1 (Hz), T (s), 1.0 for log else 0.0, k (Hz/s) or r (1/s)].
"""

from __future__ import annotations

import math

import numpy as np

from sartmd_sym.excitations._shared import AMPLITUDE, POSITIVE, TWO_PI, jit
from sartmd_sym.schema import REQUIRED, ExcitationSpec, Field

E_AMPLITUDE, E_F_START, E_F_END, E_DURATION, E_LOG, E_RATE = range(6)

FIELDS = (
    AMPLITUDE,
    Field("excitation", "f_start", "float", "Hz", "Frequency of the chirp at t = 0.", default=REQUIRED, **POSITIVE),
    Field("excitation", "f_end", "float", "Hz",
          "Frequency of the chirp at the end of the sweep, held after it.", default=REQUIRED, **POSITIVE),
    Field("excitation", "duration", "float", "s",
          "Duration of the sweep from f_start to f_end; omitted means simulation.t_end.", **POSITIVE),
    Field("excitation", "sweep", "str", "-",
          "Law of the sweep: 'linear' (f linear in t) or 'log' (log f linear in t, equal time per octave).",
          default="linear", choices=("linear", "log")),
)


def pack(ex, rate: float, t_end: float) -> np.ndarray:
    """``e`` of the chirp (module docstring); the duration defaults to ``t_end`` (s)."""
    f0, f1 = float(ex.f_start), float(ex.f_end)
    duration = float(ex.duration if ex.duration is not None else t_end)
    if not (f0 > 0.0 and f1 > 0.0 and duration > 0.0):
        raise ValueError(f"a chirp needs f_start, f_end, duration > 0, got {f0!r}, {f1!r}, {duration!r}")
    log = ex.sweep == "log"
    slope = math.log(f1 / f0) / duration if log else (f1 - f0) / duration
    return np.array([ex.amplitude, f0, f1, duration, 1.0 if log else 0.0, slope], dtype=np.float64)


@jit
def _sweep_phase(t, e):
    """``2 pi int_0^t f`` (rad) for ``0 <= t <= T``."""
    f0, slope = e[E_F_START], e[E_RATE]
    if e[E_LOG] != 0.0:
        if slope == 0.0:
            return TWO_PI * f0 * t
        return TWO_PI * f0 * math.expm1(slope * t) / slope
    return TWO_PI * (f0 * t + 0.5 * slope * t * t)


@jit
def phase(t, e):
    """The chirp's phase ``phi(t) = 2 pi int_0^t f dtau`` (rad); 0 for ``t <= 0``."""
    if t <= 0.0:
        return 0.0
    duration = e[E_DURATION]
    if t <= duration:
        return _sweep_phase(t, e)
    return _sweep_phase(duration, e) + TWO_PI * e[E_F_END] * (t - duration)


@jit
def value(t, e, rec):
    """``amplitude sin(phi(t))`` (N or m/s²); 0 for ``t < 0``."""
    if t < 0.0:
        return 0.0
    return e[E_AMPLITUDE] * math.sin(phase(t, e))


@jit
def frequency(t, e):
    """The instantaneous frequency ``f(t)`` (Hz): f_start for ``t <= 0``, f_end after the sweep."""
    if t <= 0.0:
        return e[E_F_START]
    if t >= e[E_DURATION]:
        return e[E_F_END]
    if e[E_LOG] != 0.0:
        return e[E_F_START] * math.exp(e[E_RATE] * t)
    return e[E_F_START] + e[E_RATE] * t


def frequencies(ex, t_end: float) -> tuple:
    """f_start, and the frequency the sweep reaches within the run (Hz)."""
    duration = ex.duration if ex.duration is not None else t_end
    reached = min(t_end, duration) / duration
    f1 = ex.f_start * (ex.f_end / ex.f_start) ** reached if ex.sweep == "log" else \
        ex.f_start + (ex.f_end - ex.f_start) * reached
    return (("excitation.f_start", ex.f_start, "f_start"),
            ("excitation.f_end", f1, "the sweep reaches"))


_COMMON = dict(fields=FIELDS, frequency_known=True, is_broadband=False, pack=pack, value=value,
               frequency=frequency, frequencies=frequencies)
KINDS = (
    ExcitationSpec(name="chirp", title="amplitude sin(phi(t)), a force whose frequency sweeps from f_start "
                   "to f_end", is_base=False, **_COMMON),
    ExcitationSpec(name="base_chirp", title="the same chirp as the ground's acceleration", is_base=True,
                   **_COMMON),
)
