"""Tests for sartmd_sym.runtime.stft (paper eqs 29-30), SI units throughout."""

import math

import numpy as np
import pytest
import scipy.signal

from sartmd_sym.runtime import stft as st


def fill(x, window):
    """Push all samples of ``x`` through a fresh ring buffer; return (buf, count)."""
    buf, count = np.zeros(window), 0
    for v in x:
        count = st.push(buf, count, v)
    return buf, count


def test_hamming_matches_scipy():
    for n in (2, 7, 256, 512, 1001):
        np.testing.assert_allclose(st.hamming(n), scipy.signal.get_window("hamming", n), rtol=0, atol=1e-15)
    with pytest.raises(ValueError, match="window"):
        st.hamming(1)


def test_band_bins():
    # fs = 1000 Hz, nfft = 512: bin spacing 1.953125 Hz.
    assert st.band_bins(1000.0, 512, 10.0, 100.0) == (6, 51)
    assert st.band_bins(1000.0, 512, 1.953125 * 5, 1.953125 * 9) == (5, 9)  # edges on bins are inside
    assert st.band_bins(1000.0, 512, 0.0, 500.0) == (0, 256)
    for lo, hi in ((10.0, 10.5), (100.0, 600.0), (-1.0, 10.0), (50.0, 40.0)):
        with pytest.raises(ValueError, match="band"):
            st.band_bins(1000.0, 512, lo, hi)


def test_push_ring_buffer():
    buf = np.zeros(4)
    count = 0
    for v in range(1, 7):
        count = st.push(buf, count, float(v))
    assert count == 6
    np.testing.assert_array_equal(buf, [5.0, 6.0, 3.0, 4.0])


def test_spectrum_matches_rfft():
    rng = np.random.default_rng(1)
    window, nfft, fs = 200, 512, 1000.0
    x = 0.7 + np.sin(2 * np.pi * 37.0 * np.arange(333) / fs) + 0.5 * rng.standard_normal(333)
    buf, count = fill(x, window)
    win = st.hamming(window)
    frame = x[-window:]
    ref = np.abs(np.fft.rfft((frame - frame.mean()) * win, nfft)) ** 2
    k_lo, k_hi = 3, 180
    out = np.empty(k_hi - k_lo + 1)
    st.spectrum(buf, count, win, fs, nfft, k_lo, k_hi, out)
    np.testing.assert_allclose(out, ref[k_lo:k_hi + 1], rtol=1e-9)


def test_agrees_with_scipy_short_time_fft():
    fs, window, nfft, hop, n = 1000.0, 256, 512, 32, 4000
    t = np.arange(n) / fs
    rng = np.random.default_rng(0)
    # a chirp, instantaneous frequency 40 + 30 t Hz (40 -> 160 Hz over 4 s)
    x = (np.sin(2 * np.pi * (40.0 * t + 15.0 * t**2)) + 0.3 * np.sin(2 * np.pi * 210.0 * t)
         + 0.2 * rng.standard_normal(n) + 0.5)
    win = st.hamming(window)
    k_lo, k_hi = st.band_bins(fs, nfft, 20.0, 180.0)
    sft = scipy.signal.ShortTimeFFT(win, hop, fs, mfft=nfft, scale_to=None)
    spec = sft.spectrogram(x, detr="constant")  # same per-frame mean removal
    # Slice p covers samples [p*hop - m_num_mid, p*hop - m_num_mid + window).
    p_first = -(-sft.m_num_mid // hop)
    p_last = (n - window + sft.m_num_mid) // hop
    p_index = np.arange(sft.p_min, sft.p_max(n))
    buf, count = np.zeros(window), 0
    out = np.empty(k_hi - k_lo + 1)
    exact, n_frames = 0, 0
    for p in range(p_first, p_last + 1):
        end = p * hop - sft.m_num_mid + window  # one past the frame's last sample
        assert 0 <= end - window and end <= n
        while count < end:
            count = st.push(buf, count, x[count])
        col = spec[:, p - sft.p_min]
        assert p_index[p - sft.p_min] == p
        st.spectrum(buf, count, win, fs, nfft, k_lo, k_hi, out)
        np.testing.assert_allclose(out, col[k_lo:k_hi + 1], rtol=1e-8, atol=1e-10 * col.max())
        f_ref = (k_lo + np.argmax(col[k_lo:k_hi + 1])) * fs / nfft
        f_ours = st.dominant_frequency(buf, count, win, fs, nfft, k_lo, k_hi, False)
        assert abs(f_ours - f_ref) <= fs / nfft + 1e-9
        exact += f_ours == f_ref
        n_frames += 1
        # and the tracker follows the chirp at the frame centre (within ~2 bins)
        t_mid = (end - window / 2) / fs
        assert abs(f_ours - (40.0 + 30.0 * t_mid)) < 2 * fs / nfft
    assert n_frames > 100, n_frames
    assert exact >= 0.95 * n_frames


def test_interpolation_between_bins():
    fs, window, nfft = 1000.0, 512, 512
    f0 = 25.3  # bin spacing 1.953 Hz; 25.3 Hz lies 0.95 bins from bin 12
    x = 2.0 * np.sin(2 * np.pi * f0 * np.arange(900) / fs + 0.4)
    buf, count = fill(x, window)
    win = st.hamming(window)
    k_lo, k_hi = st.band_bins(fs, nfft, 5.0, 100.0)
    coarse = st.dominant_frequency(buf, count, win, fs, nfft, k_lo, k_hi, False)
    fine = st.dominant_frequency(buf, count, win, fs, nfft, k_lo, k_hi, True)
    assert coarse == pytest.approx(13 * fs / nfft)
    assert abs(fine - f0) < 0.05
    assert abs(fine - f0) < 0.2 * abs(coarse - f0)


def test_interpolation_skipped_at_band_edge():
    fs, window, nfft = 1000.0, 256, 512
    x = np.sin(2 * np.pi * 60.7 * np.arange(400) / fs)
    buf, count = fill(x, window)
    win = st.hamming(window)
    k_lo, k_hi = st.band_bins(fs, nfft, 5.0, 58.0)  # peak clipped to the top bin
    f = st.dominant_frequency(buf, count, win, fs, nfft, k_lo, k_hi, True)
    assert f == k_hi * fs / nfft


def test_not_enough_data_is_nan():
    window, nfft, fs = 64, 128, 1000.0
    buf, count = fill(np.sin(np.arange(window - 1)), window)
    win = st.hamming(window)
    out = np.zeros(10)
    st.spectrum(buf, count, win, fs, nfft, 1, 10, out)
    assert np.isnan(out).all()
    assert math.isnan(st.dominant_frequency(buf, count, win, fs, nfft, 1, 10, True))
    count = st.push(buf, count, 0.5)
    assert not math.isnan(st.dominant_frequency(buf, count, win, fs, nfft, 1, 10, True))


def test_constant_signal_is_nan():
    window = 32
    buf, count = fill(np.full(50, 3.0), window)
    assert math.isnan(st.dominant_frequency(buf, count, st.hamming(window), 100.0, 64, 1, 20, False))


def test_wraparound_equals_linear_buffer():
    rng = np.random.default_rng(2)
    window, nfft, fs = 100, 256, 500.0
    x = np.sin(2 * np.pi * 47.0 * np.arange(1037) / fs) + 0.3 * rng.standard_normal(1037)
    ring, count = fill(x, window)
    assert count % window != 0  # really wrapped mid-buffer
    linear = x[-window:].copy()
    win = st.hamming(window)
    k_lo, k_hi = st.band_bins(fs, nfft, 10.0, 200.0)
    a, b = np.empty(k_hi - k_lo + 1), np.empty(k_hi - k_lo + 1)
    st.spectrum(ring, count, win, fs, nfft, k_lo, k_hi, a)
    st.spectrum(linear, window, win, fs, nfft, k_lo, k_hi, b)
    np.testing.assert_allclose(a, b, rtol=1e-12)
    for interp in (False, True):
        fa = st.dominant_frequency(ring, count, win, fs, nfft, k_lo, k_hi, interp)
        fb = st.dominant_frequency(linear, window, win, fs, nfft, k_lo, k_hi, interp)
        assert fa == pytest.approx(fb, rel=1e-12)
        assert abs(fa - 47.0) < fs / nfft


@pytest.mark.parametrize("window, nfft, hop", [(256, 512, 32), (200, 512, 7), (128, 128, 1)])
def test_sliding_dft_agrees_with_scipy_short_time_fft_on_every_frame(window, nfft, hop):
    """The in-loop tracker's sliding DFT (Hamming applied as a 3-tap kernel in the frequency
    domain) against ``scipy.signal.ShortTimeFFT`` on every frame, and against the Goertzel
    spectrum, for nfft a multiple of the window (shared angles) and not."""
    fs, n = 1000.0, 3000
    t = np.arange(n) / fs
    rng = np.random.default_rng(1)
    sig = (np.sin(2 * np.pi * (40.0 * t + 15.0 * t**2)) + 0.2 * rng.standard_normal(n) + 0.5)
    win = st.hamming(window)
    k_lo, k_hi = st.band_bins(fs, nfft, 20.0, 180.0)
    sft = scipy.signal.ShortTimeFFT(win, hop, fs, mfft=nfft, scale_to=None)
    spec = sft.spectrogram(sig, detr="constant")
    rot, tail, E, idx = st.sliding_setup(window, nfft, k_lo, k_hi)
    assert rot.shape[1] == (k_hi - k_lo + 1 + 2 * (nfft // window) if nfft % window == 0
                            else 3 * (k_hi - k_lo + 1))  # the angles θ_k ± 2π/W, shared when on bins
    bins = k_hi - k_lo + 1
    x, k = np.empty(1 + 30 * bins + window), np.empty(3 + 3 * bins, np.int64)
    st.sliding_init(x, k, window, nfft, k_lo, k_hi)  # the tuner's flat state: the same tables
    o_y, o_rot, o_tail, o_ph, o_e, o_buf, size = st.sliding_layout(rot.shape[1], window)
    assert k[0] == rot.shape[1] and k[1] == bins and k[2] == 0 and x[0] == 0.0
    np.testing.assert_array_equal(x[o_rot:o_tail], rot.ravel())
    np.testing.assert_array_equal(x[o_e:o_buf], E.ravel())
    np.testing.assert_array_equal(k[3:3 + 3 * bins], idx.ravel())
    count = 0
    gbuf, gcount = np.zeros(window), 0
    out, gout = np.empty(k_hi - k_lo + 1), np.empty(k_hi - k_lo + 1)
    p_first = -(-sft.m_num_mid // hop)
    p_last = (n - window + sft.m_num_mid) // hop
    frames = 0
    for p in range(p_first, p_last + 1):
        end = p * hop - sft.m_num_mid + window
        while count < end:
            count = st.sliding_push(x, k, window, sig[count])
            gcount = st.push(gbuf, gcount, sig[gcount])
        col = spec[:, p - sft.p_min]
        st.sliding_spectrum(x, k, window, out)
        np.testing.assert_allclose(out, col[k_lo:k_hi + 1], rtol=1e-8, atol=1e-10 * col.max())
        st.spectrum(gbuf, gcount, win, fs, nfft, k_lo, k_hi, gout)
        np.testing.assert_allclose(out, gout, rtol=1e-9, atol=1e-12 * gout.max())
        f_s = st.sliding_dominant_frequency(x, k, window, fs, nfft, k_lo, True)
        f_g = st.dominant_frequency(gbuf, gcount, win, fs, nfft, k_lo, k_hi, True)
        assert f_s == pytest.approx(f_g, rel=1e-12)
        frames += 1
    assert frames > 10
