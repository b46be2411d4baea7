"""Rotating-unbalance machine start-up (paper eqs 27-28), a force on a floor.

The forcing frequency ramps linearly, ``f(t) = ramp_rate * t`` for ``0 <= t < t_acc`` and
``f(t) = f_max`` after. With ``omega = 2 pi f`` and the phase ``phi(t) = int_0^t omega dtau``
(closed form, continuous at ``t_acc`` even if ``ramp_rate * t_acc != f_max``) the force is
``P = m r (omega**2 sin(phi) - T domega/dt cos(phi))`` (N), ``T = 1`` if the tangential term is
enabled, else 0, and ``P = 0`` for ``t < 0``.

``e`` = [m (kg), r (m), ramp_rate (Hz/s), f_max (Hz), t_acc (s), 1.0 if tangential else 0.0].
"""

from __future__ import annotations

import math

import numpy as np

from sartmd_sym.excitations._shared import POSITIVE, TWO_PI, jit
from sartmd_sym.schema import REQUIRED, ExcitationSpec, Field

E_UNBALANCE_MASS, E_ECCENTRICITY, E_RAMP_RATE, E_F_MAX, E_T_ACC, E_TANGENTIAL = range(6)

FIELDS = (
    Field("excitation", "unbalance_mass", "float", "kg", "Unbalanced rotating mass m of the machine.",
          default=REQUIRED, **POSITIVE),
    Field("excitation", "eccentricity", "float", "m", "Eccentricity r of the unbalanced mass.",
          default=REQUIRED, **POSITIVE),
    Field("excitation", "ramp_rate", "float", "Hz/s",
          "Rate of the frequency run-up; the frequency it reaches, ramp_rate * min(t_acc, t_end), is "
          "resolved by the step grid (at most 1 / (2 simulation.dt)).", default=REQUIRED, **POSITIVE),
    Field("excitation", "f_max", "float", "Hz",
          "Rotation frequency after the run-up; resolved by the step grid if reached (t_acc < t_end).",
          default=REQUIRED, **POSITIVE),
    Field("excitation", "t_acc", "float", "s", "Duration of the run-up.", default=REQUIRED, **POSITIVE),
    Field("excitation", "tangential", "bool", "-", "Include the tangential force term -m r domega/dt cos(phi).",
          default=False),
)


def pack(ex, rate: float, t_end: float) -> np.ndarray:
    """``e`` of the start-up (module docstring) from the section ``ex``."""
    if (ex.t_acc or 0.0) < 0.0:
        raise ValueError(f"t_acc must be >= 0 s, got {ex.t_acc!r}")
    return np.array([ex.unbalance_mass or 0.0, ex.eccentricity or 0.0, ex.ramp_rate or 0.0, ex.f_max or 0.0,
                     ex.t_acc or 0.0, 1.0 if ex.tangential else 0.0], dtype=np.float64)


@jit
def startup_phase(t, e):
    """Rotor phase ``phi(t) = int_0^t 2 pi f dtau`` (rad): ``pi ramp_rate t**2`` for ``t < t_acc``,
    then ``pi ramp_rate t_acc**2 + 2 pi f_max (t - t_acc)``; 0 for ``t <= 0``."""
    if t <= 0.0:
        return 0.0
    ramp = e[E_RAMP_RATE]
    t_acc = e[E_T_ACC]
    if t < t_acc:
        return math.pi * ramp * t * t
    return math.pi * ramp * t_acc * t_acc + TWO_PI * e[E_F_MAX] * (t - t_acc)


@jit
def value(t, e, rec):
    """The start-up force ``P(t)`` (N)."""
    if t < 0.0:
        return 0.0
    mr = e[E_UNBALANCE_MASS] * e[E_ECCENTRICITY]
    phi = startup_phase(t, e)
    if t < e[E_T_ACC]:
        omega = TWO_PI * e[E_RAMP_RATE] * t
        omega_dot = TWO_PI * e[E_RAMP_RATE]
    else:
        omega = TWO_PI * e[E_F_MAX]
        omega_dot = 0.0
    p = mr * omega * omega * math.sin(phi)
    if e[E_TANGENTIAL] != 0.0:
        p -= mr * omega_dot * math.cos(phi)
    return p


@jit
def frequency(t, e):
    """``ramp_rate t`` during the ramp, ``f_max`` after it, 0 for ``t < 0`` (Hz)."""
    if t < 0.0:
        return 0.0
    if t < e[E_T_ACC]:
        return e[E_RAMP_RATE] * t
    return e[E_F_MAX]


def frequencies(ex, t_end: float) -> tuple:
    """The run-up's highest frequency, and f_max if the run reaches it (Hz)."""
    out = [("excitation.ramp_rate", ex.ramp_rate * min(ex.t_acc, t_end),
            "the run-up reaches ramp_rate * min(t_acc, t_end) =")]
    if ex.t_acc < t_end:
        out.append(("excitation.f_max", ex.f_max, "f_max"))
    return tuple(out)


KINDS = (ExcitationSpec(name="machine_startup", title="rotating unbalance whose frequency ramps as "
                        "f = ramp_rate t up to f_max", fields=FIELDS, is_base=False, frequency_known=True,
                        is_broadband=False, pack=pack, value=value, frequency=frequency,
                        frequencies=frequencies),)
