"""Helpers the kind modules share: the record interpolation and the amplitude field."""

from __future__ import annotations

import math

import numba

from sartmd_sym.schema import REQUIRED, Field

TWO_PI = 2.0 * math.pi

#: Positive, excluded zero (``lo = 0``, open).
POSITIVE = {"lo": 0.0, "lo_open": True}

#: The amplitude of a single-frequency force or ground acceleration (harmonic, chirp).
AMPLITUDE = Field("excitation", "amplitude", "float", "N or m/s^2",
                  "Amplitude of the force, or of the ground's acceleration for a ground motion.",
                  default=REQUIRED)


@numba.njit(cache=True)
def record_value(t, fs, rec):
    """Linear interpolation of ``rec`` sampled at ``fs`` (Hz) at time ``t`` (s); 0 before the
    first sample and after the last (N or m/s²)."""
    n = rec.shape[0]
    if n == 0 or t < 0.0:
        return 0.0
    x = t * fs
    if x > n - 1:
        return 0.0
    k = int(math.floor(x))
    if k >= n - 1:
        return rec[n - 1]
    w = x - k
    return (1.0 - w) * rec[k] + w * rec[k + 1]
