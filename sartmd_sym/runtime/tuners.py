"""The tuners, declared once: each kind's compiled init and update over explicit state, the
tuning law they feed, and the load-time check of a run's tuner code.

A tuner is a sampled-data controller: at every ``sample_every``-th step it may produce a frequency
estimate f (Hz; NaN: none this sample), and every estimate retunes the device (:func:`retune`:
the off-tuning draw applied, then the tuning law :func:`tune`). The kinds (``schema.TunerKind``
codes, ``TUNERS`` their declarations):

- ``fixed``: no estimate; the command is ``s_fixed`` from the start (:func:`initial_command`);
- ``stft``: the dominant frequency of a sliding DFT of the measured signal (:func:`stft_update`
  over the state ``Y, ph, buf, count, total`` and the tables of ``stft.sliding_setup``), every
  ``hop`` samples once the window is full;
- ``ideal``: the excitation's true frequency at the sample instant (:func:`ideal_update`).

Both compiled kernels (``integrator._loop`` one design, ``lanes._group`` a lane group) call these
functions; a code not in ``TUNERS`` is refused by :func:`check_code` before any kernel runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from numba import njit

from sartmd_sym.generated import dispatch
from sartmd_sym.runtime import excitation as exc
from sartmd_sym.runtime import stft
from sartmd_sym.schema import TunerKind

FIXED, STFT, IDEAL = int(TunerKind.FIXED), int(TunerKind.STFT), int(TunerKind.IDEAL)


@dataclass(frozen=True)
class TunerSpec:
    """A declared tuner kind: its code (``schema.TunerKind``), its TOML name, whether it updates
    the command at all (``updates``) and whether it needs the excitation's frequency to be known
    (``needs_frequency``: the ideal tuner)."""

    code: int
    name: str
    updates: bool
    needs_frequency: bool
    doc: str

    def __post_init__(self) -> None:
        if TunerKind(self.code).toml != self.name:
            raise ValueError(f"tuner {self.name!r}: code {self.code} is TunerKind "
                             f"{TunerKind(self.code).toml!r}")


#: every tuner kind the kernels run, by code
TUNERS = {spec.code: spec for spec in (
    TunerSpec(FIXED, "fixed", False, False, "the command held at s_fixed"),
    TunerSpec(STFT, "stft", True, False, "dominant frequency of a sliding DFT of the measured signal"),
    TunerSpec(IDEAL, "ideal", True, True, "the excitation's true frequency at each sample instant"),
)}
if set(TUNERS) != {int(k) for k in TunerKind}:
    raise ValueError("every schema.TunerKind needs a declared tuner (runtime.tuners.TUNERS)")


def check_code(code) -> None:
    """Refuse a tuner code no declared tuner has (ValueError naming ``tuner``)."""
    values = [int(c) for c in (code.ravel() if hasattr(code, "ravel") else [code])]
    for c in values:
        if c not in TUNERS:
            raise ValueError(f"tuner: unknown tuner kind code {c} "
                             f"(known: {', '.join(f'{k} {s.name}' for k, s in TUNERS.items())})")


@njit(cache=True, inline="always")
def initial_command(tuner, s_fixed, s0):
    """The command at t = 0: the fixed tuner's ``s_fixed``, else the initial tunable ``s0``."""
    return s_fixed if tuner == FIXED else s0


@njit(cache=True, inline="always")
def stft_update(Y, rot, tail, ph, buf, E, idx, count, total, s, window, hop, fs, nfft, k_lo,
                interpolate):
    """One sample ``s`` into the sliding DFT (state ``Y, ph, buf, count, total``); returns the new
    ``count, total`` and the dominant frequency (Hz) when an estimate is due, else NaN."""
    count, total = stft.sliding_push(Y, rot, tail, ph, buf, count, total, s)
    f = math.nan
    if count >= window and (count - window) % hop == 0:
        f = stft.sliding_dominant_frequency(Y, E, idx, count, total, window, fs, nfft, k_lo,
                                            interpolate)
    return count, total, f


@njit(cache=True, inline="always")
def ideal_update(t, exc_kind, e):
    """The excitation's frequency (Hz) at ``t`` when it is known and positive, else NaN."""
    f = exc.frequency_hz(t, exc_kind, e)
    return f if f > 0.0 else math.nan


@njit(cache=True, inline="always")
def retune(model_id, f, noise, n_upd, p, cp):
    """The estimate ``f`` (Hz) off-tuned by the run's ``n_upd``-th draw of ``noise`` (cycled), and
    the command :func:`tune` gives for it: (f_p in Hz, command)."""
    f_p = f * (1.0 + noise[n_upd % noise.shape[0]]) if noise.shape[0] else f
    return f_p, tune(model_id, f_p, p, cp)


@njit(cache=True, inline="always")
def tune(model_id, f_hz, p, cp):
    """The tuning law of model ``model_id`` (parameters ``p``, control record ``cp``): the
    tunable value whose derived natural frequency is 2π ``f_hz``.

    Outside the achievable band [ω(s_lo), ω(s_hi)] (either order) the nearer end of the range;
    inside it the generated inverse (closed form, or bisection for a law SymPy cannot invert),
    clipped to the range against rounding.
    """
    omega = 2.0 * math.pi * f_hz
    lo, hi = cp.s_lo, cp.s_hi
    w_lo, w_hi = cp.w_at_lo, cp.w_at_hi
    if w_lo <= w_hi:
        s_wmin, s_wmax, wmin, wmax = lo, hi, w_lo, w_hi
    else:
        s_wmin, s_wmax, wmin, wmax = hi, lo, w_hi, w_lo
    if not omega > wmin:  # also NaN, and 0 Hz
        return s_wmin
    if omega >= wmax:
        return s_wmax
    s = dispatch.tunable_for_frequency(model_id, omega, p, lo, hi)
    if s != s:
        return s_wmin
    return min(max(s, lo), hi)
