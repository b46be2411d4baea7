"""The short-time Fourier frequency tracker (paper eqs 29-30), compiled: the functions of
`sartmd_sym.tuners._stft` (the STFT tuner's plain-Python source, compiled by
generated/tuners.py), by their names there.

The reference transform (``push``, ``spectrum``, ``dominant_frequency``, over a ring buffer and a
window ``win``) and the sliding DFT the tuner runs (``sliding_init``, ``sliding_push``,
``sliding_spectrum``, ``sliding_dominant_frequency`` over the flat state of
``sliding_layout``); ``hamming`` and ``band_bins`` are plain Python. Times are in s, frequencies
and sample rates in Hz.
"""

from sartmd_sym.generated import tuners as _generated
from sartmd_sym.tuners._stft import band_bins, hamming, sliding_layout  # noqa: F401

_C = _generated.COMPILED
push = _C["sartmd_sym.tuners._stft", "push"]
spectrum = _C["sartmd_sym.tuners._stft", "spectrum"]
dominant_frequency = _C["sartmd_sym.tuners._stft", "dominant_frequency"]
sliding_setup = _C["sartmd_sym.tuners._stft", "sliding_setup"]
sliding_init = _C["sartmd_sym.tuners._stft", "sliding_init"]
sliding_push = _C["sartmd_sym.tuners._stft", "sliding_push"]
sliding_spectrum = _C["sartmd_sym.tuners._stft", "sliding_spectrum"]
sliding_dominant_frequency = _C["sartmd_sym.tuners._stft", "sliding_dominant_frequency"]
