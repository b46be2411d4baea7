"""A harmonic force, or ground acceleration: ``amplitude sin(2 pi frequency t)`` for all t.

``e`` = [amplitude (N or m/s²), frequency (Hz)].
"""

from __future__ import annotations

import math

import numpy as np

from sartmd_sym.excitations._shared import AMPLITUDE, POSITIVE, TWO_PI, jit
from sartmd_sym.schema import REQUIRED, ExcitationSpec, Field

E_AMPLITUDE, E_FREQUENCY = range(2)

FIELDS = (
    AMPLITUDE,
    Field("excitation", "frequency", "float", "Hz",
          "Frequency of the force or ground acceleration, resolved by the step grid (at most "
          "1 / (2 simulation.dt)).", default=REQUIRED, **POSITIVE),
)


def pack(ex, rate: float, t_end: float) -> np.ndarray:
    """``e`` of the harmonic (module docstring)."""
    return np.array([ex.amplitude or 0.0, ex.frequency or 0.0], dtype=np.float64)


@jit
def value(t, e, rec):
    """``amplitude sin(2 pi frequency t)`` (N or m/s²)."""
    return e[E_AMPLITUDE] * math.sin(TWO_PI * e[E_FREQUENCY] * t)


@jit
def frequency(t, e):
    """The constant frequency (Hz)."""
    return e[E_FREQUENCY]


def frequencies(ex, t_end: float) -> tuple:
    return (("excitation.frequency", ex.frequency, "the harmonic frequency"),)


_COMMON = dict(fields=FIELDS, frequency_known=True, is_broadband=False, pack=pack, value=value,
               frequency=frequency, frequencies=frequencies)
KINDS = (
    ExcitationSpec(name="harmonic", title="amplitude sin(2 pi frequency t), a force", is_base=False, **_COMMON),
    ExcitationSpec(name="base_harmonic", title="amplitude sin(2 pi frequency t), the ground's acceleration",
                   is_base=True, **_COMMON),
)
