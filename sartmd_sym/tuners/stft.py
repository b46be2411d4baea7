"""The STFT tuner: the dominant frequency of a short-time Fourier transform of the measured
``signal`` (paper eqs 29-30), every ``hop`` samples once the window is full.

The transform is a sliding DFT (`sartmd_sym.tuners._stft`: O(bins) per sample): the last
``window`` samples, their mean removed, under a periodic Hamming window, zero-padded to
``nfft``, at the bins of ``band`` only; the strongest bin, refined by parabolic interpolation
of its log power (``interpolate``), is the estimate. Its state: the floats of
`_stft.sliding_layout` and the integers [angles, bins, count, the bins' angle indices].
"""

from __future__ import annotations

import math

from sartmd_sym.schema import Field, TunerSpec
from sartmd_sym.tuners import _stft
from sartmd_sym.tuners._shared import (HOP, OFF_TUNE, SAMPLE_RATE, SIGNAL, WINDOW, WINDOW_CONTROL, every_hop,
                                       jit)
from sartmd_sym.tuners._stft import sliding_dominant_frequency, sliding_init, sliding_push

#: Relative widening of the device's achievable band for the default ``band`` (-): the default is
#: ``[f_lo / (1 + BAND_MARGIN), f_hi * (1 + BAND_MARGIN)]``, ``f_hi`` clipped to the controller's
#: Nyquist frequency ``sample_rate / 2`` (`sartmd_sym.config.default_band_hz`).
BAND_MARGIN = 0.25

FIELDS = (
    SIGNAL, SAMPLE_RATE, WINDOW, HOP,
    Field("tuner", "nfft", "int", "samples", "DFT length, zero padding included; >= window; omitted: window.",
          lo=1.0),
    Field("tuner", "interpolate", "bool", "-", "Refine the STFT peak by parabolic interpolation.", default=True),
    Field("tuner", "band", "pair", "Hz",
          "Frequency search band [f_lo, f_hi] of the stft tuner, 0 <= f_lo < f_hi <= sample_rate / 2; "
          f"omitted: the device's achievable band widened by BAND_MARGIN = {BAND_MARGIN:g}: "
          f"[f_lo / {1 + BAND_MARGIN:g}, f_hi * {1 + BAND_MARGIN:g}], f_hi clipped to sample_rate / 2."),
    *OFF_TUNE,
)

CONTROL = WINDOW_CONTROL + (
    ("nfft", "int64", "DFT length (samples)"),
    ("k_lo", "int64", "first DFT bin of the band"),
    ("k_hi", "int64", "last DFT bin of the band"),
    ("interpolate", "int64", "1: parabolic peak interpolation"),
)


def load(values: dict, ctx) -> dict:
    """``nfft`` (default ``window``) and ``band`` (default the device's) checked against the
    window, the Nyquist frequency and the DFT bins."""
    window, nfft, sample_rate = values["window"], values["nfft"], values["sample_rate"]
    if nfft is None:
        nfft = window
    if not nfft >= window:
        raise ctx.error("nfft", f"must be >= tuner.window = {window} (got {nfft})")
    band = values["band"]
    if band is None:
        band = ctx.default_band(sample_rate)
        given = f"the default band [{ctx.num(band[0])}, {ctx.num(band[1])}] Hz (from the absorber's achievable band)"
    else:
        given = f"[{ctx.num(band[0])}, {ctx.num(band[1])}] Hz"
    f_lo, f_hi = band
    if not f_lo >= 0.0:
        raise ctx.error("band", f"f_lo must be >= 0 Hz (got {ctx.num(f_lo)})")
    if not f_lo < f_hi:
        raise ctx.error("band", f"must satisfy f_lo < f_hi (got {given})")
    nyquist = 0.5 * sample_rate
    if not f_hi <= nyquist:
        raise ctx.error("band", f"f_hi = {ctx.num(f_hi)} Hz exceeds the Nyquist frequency tuner.sample_rate / 2 "
                                f"= {ctx.num(nyquist)} Hz")
    k_lo = _stft._bin_index(f_lo * nfft / sample_rate, round_up=True)
    k_hi = _stft._bin_index(f_hi * nfft / sample_rate, round_up=False)
    if not k_lo <= k_hi:
        raise ctx.error("band", f"{given} contains no DFT bin (bin spacing sample_rate / nfft = "
                                f"{ctx.num(sample_rate / nfft)} Hz)")
    return dict(values, nfft=nfft, band=(f_lo, f_hi))


def fill(tuner, ctx) -> dict:
    """The control record's STFT entries: the window, hop, DFT length and band bins."""
    try:
        k_lo, k_hi = _stft.band_bins(tuner.sample_rate, tuner.nfft, *tuner.band)
    except ValueError as err:
        raise ctx.error("band", str(err)) from None
    return dict(window=tuner.window, hop=tuner.hop, nfft=tuner.nfft, k_lo=k_lo, k_hi=k_hi,
                interpolate=1 if tuner.interpolate else 0)


def n_updates(tuner, n_samples: int) -> int:
    """Every ``hop`` samples once the window is full."""
    return max(n_samples - tuner.window, -1) // tuner.hop + 1


@jit
def size(cp):
    """Floats and integers of the sliding DFT's state (at most three angles per bin)."""
    bins = max(cp.k_hi, cp.k_lo) - cp.k_lo + 1
    return 1 + 30 * bins + max(cp.window, 1), 3 + 3 * bins


@jit
def init(cp, x, k):
    """The sliding DFT's tables, its sums at zero."""
    sliding_init(x, k, max(cp.window, 1), max(cp.nfft, 1), cp.k_lo, max(cp.k_hi, cp.k_lo))


@jit(inline="always")
def update(cp, x, k, s, f_true):
    """``s`` into the sliding DFT; the dominant frequency (Hz) when an estimate is due, else NaN."""
    window = max(cp.window, 1)
    count = sliding_push(x, k, window, s)
    f = math.nan
    if count >= window and (count - window) % cp.hop == 0:
        fs = 1.0 / (cp.sample_every * cp.dt)
        f = sliding_dominant_frequency(x, k, window, fs, max(cp.nfft, 1), cp.k_lo, cp.interpolate > 0)
    return f


KIND = TunerSpec(name="stft", title="tunes to the dominant frequency of signal estimated by a short-time "
                 "Fourier transform", fields=FIELDS, updates=True, needs_frequency=False, measures=True,
                 size=size, init=init, update=update, samples_per_update=every_hop, n_updates=n_updates,
                 control=CONTROL, fill=fill, load=load, derived=("nfft", "band"))
