"""The short-time Fourier frequency tracker of the ``stft`` tuner (paper eqs 29-30).

A sampled-data tracker with explicit state: a float64 ring buffer ``buf`` of
length ``window`` holding the most recent samples of a measured signal, and the
int ``count`` of samples pushed so far (``push`` returns the new count). At each
tracker update the last ``window`` samples, oldest first, have their mean
removed, are multiplied by a window ``win`` and zero-padded to ``nfft``; the DFT
is evaluated only at the bins ``k_lo..k_hi`` (bin ``k`` is at
``k * sample_rate / nfft`` Hz) and the strongest bin, optionally refined by
parabolic interpolation of ``log|X|**2``, gives the dominant frequency (Hz).

Times are in s, frequencies and sample rates in Hz; the signal may have any
unit (|X|**2 is in that unit squared).
"""

import math

import numpy as np

from sartmd_sym.excitations._shared import jit


def hamming(window):
    """Periodic Hamming window, equal to ``scipy.signal.get_window('hamming', window)``.

    Parameters
    ----------
    window : int
        Window length (samples), at least 2.

    Returns
    -------
    numpy.ndarray
        ``0.54 - 0.46 cos(2 pi n / window)`` for ``n = 0..window-1`` (dimensionless).

    Raises
    ------
    ValueError
        If ``window < 2``.
    """
    if window < 2:
        raise ValueError(f"window must be at least 2 samples, got {window!r}")
    n = np.arange(window)
    return 0.54 - 0.46 * np.cos(2.0 * np.pi * n / window)


def _bin_index(x, round_up):
    """Ceil (``round_up``) or floor of ``x``, snapping values within 1e-9 of an integer."""
    k = round(x)
    if abs(x - k) <= 1e-9 * max(1.0, abs(x)):
        return int(k)
    return int(math.ceil(x) if round_up else math.floor(x))


def band_bins(sample_rate, nfft, f_lo, f_hi):
    """Inclusive range of DFT bins whose frequencies lie in ``[f_lo, f_hi]``.

    Parameters
    ----------
    sample_rate : float
        Sample rate (Hz).
    nfft : int
        DFT length (samples); bin ``k`` is at ``k * sample_rate / nfft`` Hz.
    f_lo, f_hi : float
        Band edges (Hz), ``0 <= f_lo <= f_hi <= sample_rate / 2``.

    Returns
    -------
    tuple of int
        ``(k_lo, k_hi)``, the first and last bin inside the band.

    Raises
    ------
    ValueError
        If the band is outside ``[0, Nyquist]`` or contains no bin.
    """
    nyquist = 0.5 * sample_rate
    if not (0.0 <= f_lo <= f_hi <= nyquist):
        raise ValueError(f"band [{f_lo}, {f_hi}] Hz must satisfy 0 <= f_lo <= f_hi <= Nyquist = {nyquist} Hz")
    k_lo = _bin_index(f_lo * nfft / sample_rate, round_up=True)
    k_hi = _bin_index(f_hi * nfft / sample_rate, round_up=False)
    if k_lo > k_hi:
        raise ValueError(f"band [{f_lo}, {f_hi}] Hz contains no DFT bin (bin spacing {sample_rate / nfft} Hz)")
    return k_lo, k_hi


@jit
def push(buf, count, value):
    """Append one sample to the ring buffer.

    Parameters
    ----------
    buf : numpy.ndarray
        Ring buffer of length ``window`` (signal units), modified in place.
    count : int
        Number of samples pushed so far.
    value : float
        New sample (signal units).

    Returns
    -------
    int
        ``count + 1``; the sample is stored at ``buf[count % window]``.
    """
    buf[count % buf.shape[0]] = value
    return count + 1


@jit
def spectrum(buf, count, win, sample_rate, nfft, k_lo, k_hi, out):
    """Band-limited power spectrum ``|X_k|**2`` of the latest frame.

    The frame is the last ``window`` samples (oldest first), mean removed,
    multiplied by ``win`` and zero-padded to ``nfft``. ``|X_k|**2`` is computed with
    the Goertzel recurrence, s_j = y_j + 2 cos(θ_k) s_(j-1) - s_(j-2) with θ_k = 2π k / nfft,
    and ``|X_k|**2 = s1² + s2² - 2 cos(θ_k) s1 s2`` (the trailing zeros of the padding
    change only the phase of X_k, not its modulus): 3 flops per sample and bin, the bins
    advanced together so the loop has no long dependency chain.

    Parameters
    ----------
    buf : numpy.ndarray
        Ring buffer of length ``window`` (signal units).
    count : int
        Number of samples pushed so far.
    win : numpy.ndarray
        Window of length ``window`` (dimensionless).
    sample_rate : float
        Sample rate (Hz); accepted for symmetry with `dominant_frequency`, the
        result does not depend on it.
    nfft : int
        DFT length (samples), ``nfft >= window``.
    k_lo, k_hi : int
        Inclusive bin range (see `band_bins`).
    out : numpy.ndarray
        Output of length ``k_hi - k_lo + 1``; receives ``|X_k|**2`` (signal
        units squared), or NaN everywhere if ``count < window``.
    """
    window = buf.shape[0]
    n_bins = k_hi - k_lo + 1
    if count < window:
        out[:] = math.nan
        return
    mean = 0.0
    for j in range(window):
        mean += buf[j]
    mean /= window
    coef = np.empty(n_bins)
    s1 = np.zeros(n_bins)
    s2 = np.zeros(n_bins)
    for b in range(n_bins):
        coef[b] = 2.0 * math.cos(2.0 * math.pi * (k_lo + b) / nfft)
    idx = count % window
    for j in range(window):
        y = (buf[idx] - mean) * win[j]
        idx += 1
        if idx == window:
            idx = 0
        for b in range(n_bins):
            s0 = y + coef[b] * s1[b] - s2[b]
            s2[b] = s1[b]
            s1[b] = s0
    for b in range(n_bins):
        out[b] = s1[b] * s1[b] + s2[b] * s2[b] - coef[b] * s1[b] * s2[b]


@jit
def dominant_frequency(buf, count, win, sample_rate, nfft, k_lo, k_hi, interpolate):
    """Dominant frequency of the latest frame within bins ``k_lo..k_hi``.

    Parameters
    ----------
    buf, count, win, nfft, k_lo, k_hi
        As in `spectrum`.
    sample_rate : float
        Sample rate (Hz).
    interpolate : bool
        Refine the peak bin by parabolic interpolation of ``log|X|**2`` over its
        two neighbours (only if both lie in the band; offset clamped to
        [-0.5, 0.5] bin).

    Returns
    -------
    float
        Frequency (Hz) of the strongest bin; NaN if ``count < window`` or the
        band holds no power.
    """
    n_bins = k_hi - k_lo + 1
    power = np.empty(n_bins)
    spectrum(buf, count, win, sample_rate, nfft, k_lo, k_hi, power)
    return _peak_frequency(power, sample_rate, nfft, k_lo, interpolate)


@jit
def _peak_frequency(power, sample_rate, nfft, k_lo, interpolate):
    """Frequency (Hz) of the strongest of the band's bins ``power`` (bin ``k_lo`` first), refined
    by parabolic interpolation of log power; NaN if the band holds no power."""
    n_bins = power.shape[0]
    best = 0
    for i in range(1, n_bins):
        if power[i] > power[best]:
            best = i
    if not power[best] > 0.0:  # also catches NaN
        return math.nan
    offset = 0.0
    if interpolate and 0 < best < n_bins - 1 and power[best - 1] > 0.0 and power[best + 1] > 0.0:
        a = math.log(power[best - 1])
        b = math.log(power[best])
        c = math.log(power[best + 1])
        denom = a - 2.0 * b + c
        if denom < 0.0:
            offset = min(0.5, max(-0.5, 0.5 * (a - c) / denom))
    return (k_lo + best + offset) * sample_rate / nfft


# --------------------------------------------------------------------------- sliding DFT
#
# The same frames and the same band-limited |X_k|**2 as `spectrum`, in O(bins) per sample instead
# of O(window x bins) per estimate: Y(θ) = Σ_m y_m e^{-iθm} over the last `window` samples (oldest
# first) slides by one sample as Y' = e^{iθ}(Y − y_oldest) + y_new e^{-iθ(W-1)}. The periodic
# Hamming window is a 3-tap kernel in the frequency domain, w_m = 0.54 − 0.23 e^{iφm} − 0.23 e^{-iφm}
# with φ = 2π/W, so X(θ_k) = 0.54 Y(θ_k) − 0.23 Y(θ_k − φ) − 0.23 Y(θ_k + φ), each term with the
# frame's mean removed as Y(θ) − ȳ E(θ), E(θ) = Σ_m e^{-iθm}. Angles are kept as integers over
# nfft·W, so θ_k ± φ that coincide with other bins (nfft a multiple of W) are shared.


@jit
def sliding_setup(window, nfft, k_lo, k_hi):
    """Tables of the sliding DFT for bins ``k_lo``..``k_hi`` of a Hamming frame of ``window``
    samples zero-padded to ``nfft``.

    Returns
    -------
    rot, tail, E : float64[2, A]
        e^{iθ}, e^{-iθ(window-1)} and Σ_{m<window} e^{-iθm} of the A distinct angles θ, real
        parts in row 0 and imaginary parts in row 1.
    idx : int64[bins, 3]
        For each bin, the angles θ_k − φ, θ_k, θ_k + φ (φ = 2π / window) as indices into them.
    """
    n_bins = k_hi - k_lo + 1
    nums = np.empty(3 * n_bins, np.int64)
    idx = np.empty((n_bins, 3), np.int64)
    n = 0
    for b in range(n_bins):
        for d in range(3):
            j = (k_lo + b) * window + (d - 1) * nfft
            found = -1
            for a in range(n):
                if nums[a] == j:
                    found = a
                    break
            if found < 0:
                nums[n] = j
                found = n
                n += 1
            idx[b, d] = found
    rot = np.empty((2, n))
    tail = np.empty((2, n))
    E = np.zeros((2, n))
    denom = float(nfft) * float(window)
    for a in range(n):
        theta = 2.0 * math.pi * nums[a] / denom
        rot[0, a], rot[1, a] = math.cos(theta), math.sin(theta)
        tail[0, a], tail[1, a] = math.cos(theta * (window - 1)), -math.sin(theta * (window - 1))
        for m in range(window):
            E[0, a] += math.cos(theta * m)
            E[1, a] -= math.sin(theta * m)
    return rot, tail, E, idx


@jit(inline="always")
def sliding_layout(n_angles, window):
    """Offsets in the float state of the sliding DFT over ``n_angles`` angles and a frame of
    ``window`` samples: (Y, rot, tail, ph, E, buf, size). ``x[0]`` is the sum of the buffered
    samples; each of Y, rot, tail, ph, E is 2·A floats (the A real parts, then the A imaginary
    parts, as the rows of `sliding_setup`'s tables); buf is the ring buffer."""
    a2 = 2 * n_angles
    return 1, 1 + a2, 1 + 2 * a2, 1 + 3 * a2, 1 + 4 * a2, 1 + 5 * a2, 1 + 5 * a2 + window


@jit
def sliding_init(x, k, window, nfft, k_lo, k_hi):
    """Fill the state of a sliding DFT (bins ``k_lo..k_hi`` of a Hamming frame of ``window``
    samples zero-padded to ``nfft``): ``x`` the floats (`sliding_layout`, sized for
    ``A <= 3 bins`` angles), ``k`` the integers [A, bins, count, idx (bins x 3, row-major)]."""
    rot, tail, E, idx = sliding_setup(window, nfft, k_lo, k_hi)
    n = rot.shape[1]
    o_y, o_rot, o_tail, o_ph, o_e, o_buf, size = sliding_layout(n, window)
    for j in range(size):
        x[j] = 0.0
    for r in range(2):
        for a in range(n):
            x[o_rot + r * n + a] = rot[r, a]
            x[o_tail + r * n + a] = tail[r, a]
            x[o_e + r * n + a] = E[r, a]
    for a in range(n):
        x[o_ph + a] = 1.0
    k[0] = n
    k[1] = idx.shape[0]
    k[2] = 0
    for b in range(idx.shape[0]):
        for d in range(3):
            k[3 + 3 * b + d] = idx[b, d]


@jit(inline="always")
def sliding_push(x, k, window, value):
    """Push one sample ``value`` into the sliding sums and the ring buffer of the state ``x``,
    ``k`` (`sliding_init`): Y' = e^{iθ}(Y − y_oldest) + y_new e^{-iθ(W-1)} once the frame is
    full, the running phase e^{-iθ·count} while it fills; returns the new count."""
    n = k[0]
    count = k[2]
    o_y, o_rot, o_tail, o_ph, o_e, o_buf, size = sliding_layout(n, window)
    total = x[0]
    slot = count % window
    if count < window:
        for a in range(n):
            x[o_y + a] += value * x[o_ph + a]
            x[o_y + n + a] += value * x[o_ph + n + a]
            re = x[o_ph + a] * x[o_rot + a] + x[o_ph + n + a] * x[o_rot + n + a]  # ph · conj(rot)
            im = x[o_ph + n + a] * x[o_rot + a] - x[o_ph + a] * x[o_rot + n + a]
            x[o_ph + a] = re
            x[o_ph + n + a] = im
        total += value
    else:
        old = x[o_buf + slot]
        for a in range(n):
            re = x[o_y + a] - old
            im = x[o_y + n + a]
            x[o_y + a] = x[o_rot + a] * re - x[o_rot + n + a] * im + value * x[o_tail + a]
            x[o_y + n + a] = x[o_rot + a] * im + x[o_rot + n + a] * re + value * x[o_tail + n + a]
        total += value - old
    x[o_buf + slot] = value
    x[0] = total
    k[2] = count + 1
    return count + 1


@jit
def sliding_spectrum(x, k, window, out):
    """Band-limited |X_k|**2 of the latest full frame from the sliding sums of the state ``x``,
    ``k``; the same numbers as `spectrum` up to rounding. Writes ``out`` (float64[bins])."""
    n = k[0]
    o_y, o_rot, o_tail, o_ph, o_e, o_buf, size = sliding_layout(n, window)
    mean = x[0] / window
    for b in range(k[1]):
        i0, i1, i2 = k[3 + 3 * b], k[4 + 3 * b], k[5 + 3 * b]
        re = (0.54 * (x[o_y + i1] - mean * x[o_e + i1])
              - 0.23 * (x[o_y + i0] - mean * x[o_e + i0] + x[o_y + i2] - mean * x[o_e + i2]))
        im = (0.54 * (x[o_y + n + i1] - mean * x[o_e + n + i1])
              - 0.23 * (x[o_y + n + i0] - mean * x[o_e + n + i0] + x[o_y + n + i2] - mean * x[o_e + n + i2]))
        out[b] = re * re + im * im


@jit
def sliding_dominant_frequency(x, k, window, sample_rate, nfft, k_lo, interpolate):
    """`dominant_frequency` of the latest frame from the sliding sums of the state ``x``, ``k``;
    NaN before the first frame is full."""
    if k[2] < window:
        return math.nan
    power = np.empty(k[1])
    sliding_spectrum(x, k, window, power)
    return _peak_frequency(power, sample_rate, nfft, k_lo, interpolate)
