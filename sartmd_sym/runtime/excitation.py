"""External excitation of the primary structure (paper eqs 27-28).

Three kinds of forcing are supported, selected by an integer code:

``STARTUP = 0``
    Rotating-unbalance machine start-up. The forcing frequency ramps linearly,
    ``f(t) = ramp_rate * t`` for ``0 <= t < t_acc`` and ``f(t) = f_max`` after.
    With ``omega = 2 pi f`` and the phase ``phi(t) = int_0^t omega dtau``
    (closed form, continuous at ``t_acc`` even if ``ramp_rate * t_acc != f_max``)
    the force is ``P = m r (omega**2 sin(phi) - T domega/dt cos(phi))`` where
    ``T = 1`` if the tangential term is enabled, else 0, and ``P = 0`` for ``t < 0``.
``HARMONIC = 1``
    ``P = amplitude * sin(2 pi frequency t)`` for all ``t``.
``RECORD = 2``
    A sampled force record ``rec[k]`` at times ``k / record_sample_rate``,
    linearly interpolated; ``P = 0`` before ``t = 0`` and after the last sample.

Ground motions return the ground's acceleration ẍ_g (m/s²) instead of a force:

``BASE_HARMONIC = 3``
    ``ẍ_g = amplitude * sin(2 pi frequency t)``.
``BASE_RECORD = 4``, ``KANAI_TAJIMI = 5``
    A sampled acceleration record (read from a file, or the Kanai–Tajimi sample drawn when the
    run is prepared, ``kanai_tajimi_record``), interpolated as ``RECORD``.

Parameters travel in a float64 array ``e`` (build it with `pack_excitation`)
so that the Numba kernels can be called from a compiled integrator:

=====  ========================  ============================================
index  constant                  meaning (SI units)
=====  ========================  ============================================
0      ``E_UNBALANCE_MASS``      unbalanced mass ``m`` (kg)
1      ``E_ECCENTRICITY``        eccentricity ``r`` (m)
2      ``E_RAMP_RATE``           frequency ramp rate (Hz/s)
3      ``E_F_MAX``               frequency after the ramp (Hz)
4      ``E_T_ACC``               ramp duration (s)
5      ``E_TANGENTIAL``          1.0 to include the tangential term, else 0.0
6      ``E_AMPLITUDE``           harmonic force amplitude (N)
7      ``E_FREQUENCY``           harmonic frequency (Hz)
8      ``E_RECORD_SAMPLE_RATE``  record sample rate (Hz)
=====  ========================  ============================================

The record samples themselves (N) are passed separately as a float64 array
``rec``; pass ``np.empty(0)`` when the kind is not ``RECORD``.
"""

import math

import numba
import numpy as np

STARTUP = 0
HARMONIC = 1
RECORD = 2
BASE_HARMONIC = 3
BASE_RECORD = 4
KANAI_TAJIMI = 5
KINDS = (STARTUP, HARMONIC, RECORD, BASE_HARMONIC, BASE_RECORD, KANAI_TAJIMI)

E_UNBALANCE_MASS = 0
E_ECCENTRICITY = 1
E_RAMP_RATE = 2
E_F_MAX = 3
E_T_ACC = 4
E_TANGENTIAL = 5
E_AMPLITUDE = 6
E_FREQUENCY = 7
E_RECORD_SAMPLE_RATE = 8
E_SIZE = 9

TWO_PI = 2.0 * math.pi


def pack_excitation(kind, *, unbalance_mass=0.0, eccentricity=0.0, ramp_rate=0.0,
                    f_max=0.0, t_acc=0.0, tangential=False, amplitude=0.0,
                    frequency=0.0, record_sample_rate=0.0):
    """Pack excitation parameters into the float64 array ``e``.

    Parameters
    ----------
    kind : int
        ``STARTUP``, ``HARMONIC`` or ``RECORD``.
    unbalance_mass : float
        Unbalanced mass ``m`` (kg), STARTUP.
    eccentricity : float
        Eccentricity ``r`` (m), STARTUP.
    ramp_rate : float
        Frequency ramp rate (Hz/s), STARTUP.
    f_max : float
        Frequency after the ramp (Hz), STARTUP.
    t_acc : float
        Ramp duration (s), STARTUP; must be >= 0.
    tangential : bool
        Include the tangential term ``-m r domega/dt cos(phi)`` (N), STARTUP.
    amplitude : float
        Force amplitude (N), HARMONIC.
    frequency : float
        Forcing frequency (Hz), HARMONIC.
    record_sample_rate : float
        Sample rate of the force record (Hz), RECORD; must be > 0.

    Returns
    -------
    numpy.ndarray
        Float64 array of length ``E_SIZE`` laid out as in the module docstring.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if kind == STARTUP and t_acc < 0.0:
        raise ValueError(f"t_acc must be >= 0 s, got {t_acc!r}")
    if kind in (RECORD, BASE_RECORD, KANAI_TAJIMI) and not record_sample_rate > 0.0:
        raise ValueError(f"record_sample_rate must be > 0 Hz, got {record_sample_rate!r}")
    e = np.zeros(E_SIZE)
    e[E_UNBALANCE_MASS] = unbalance_mass
    e[E_ECCENTRICITY] = eccentricity
    e[E_RAMP_RATE] = ramp_rate
    e[E_F_MAX] = f_max
    e[E_T_ACC] = t_acc
    e[E_TANGENTIAL] = 1.0 if tangential else 0.0
    e[E_AMPLITUDE] = amplitude
    e[E_FREQUENCY] = frequency
    e[E_RECORD_SAMPLE_RATE] = record_sample_rate
    return e


@numba.njit(cache=True)
def startup_phase(t, e):
    """Rotor phase ``phi(t) = int_0^t 2 pi f dtau`` (rad) of the start-up.

    Parameters
    ----------
    t : float
        Time (s).
    e : numpy.ndarray
        Packed parameters (see module docstring).

    Returns
    -------
    float
        ``pi ramp_rate t**2`` for ``t < t_acc``, then
        ``pi ramp_rate t_acc**2 + 2 pi f_max (t - t_acc)``; 0 for ``t < 0`` (rad).
    """
    if t <= 0.0:
        return 0.0
    ramp = e[E_RAMP_RATE]
    t_acc = e[E_T_ACC]
    if t < t_acc:
        return math.pi * ramp * t * t
    return math.pi * ramp * t_acc * t_acc + TWO_PI * e[E_F_MAX] * (t - t_acc)


@numba.njit(cache=True)
def _record_value(t, fs, rec):
    """Linear interpolation of ``rec`` sampled at ``fs`` (Hz) at time ``t`` (s); N."""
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


@numba.njit(cache=True)
def force(t, kind, e, rec):
    """External force on the primary structure at time ``t``.

    Parameters
    ----------
    t : float
        Time (s).
    kind : int
        ``STARTUP``, ``HARMONIC`` or ``RECORD``.
    e : numpy.ndarray
        Packed parameters (see module docstring).
    rec : numpy.ndarray
        Force record samples (N) for ``RECORD``; ignored otherwise.

    Returns
    -------
    float
        Force ``P(t)`` (N).
    """
    if kind == STARTUP:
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
    if kind == HARMONIC or kind == BASE_HARMONIC:
        return e[E_AMPLITUDE] * math.sin(TWO_PI * e[E_FREQUENCY] * t)
    if kind == RECORD or kind == BASE_RECORD or kind == KANAI_TAJIMI:
        return _record_value(t, e[E_RECORD_SAMPLE_RATE], rec)
    raise ValueError("unknown excitation kind")


@numba.njit(cache=True)
def frequency_hz(t, kind, e):
    """True instantaneous forcing frequency at time ``t``.

    Parameters
    ----------
    t : float
        Time (s).
    kind : int
        ``STARTUP``, ``HARMONIC`` or ``RECORD``.
    e : numpy.ndarray
        Packed parameters (see module docstring).

    Returns
    -------
    float
        Frequency (Hz): ``ramp_rate t`` during the start-up ramp, ``f_max``
        after it, 0 for ``t < 0``; the constant ``frequency`` for HARMONIC;
        NaN for RECORD (unknown).
    """
    if kind == STARTUP:
        if t < 0.0:
            return 0.0
        if t < e[E_T_ACC]:
            return e[E_RAMP_RATE] * t
        return e[E_F_MAX]
    if kind == HARMONIC or kind == BASE_HARMONIC:
        return e[E_FREQUENCY]
    if kind == RECORD or kind == BASE_RECORD or kind == KANAI_TAJIMI:
        return math.nan
    raise ValueError("unknown excitation kind")


def kanai_tajimi_record(omega_g, zeta_g, s0, seed, fs, duration, envelope="none", t1=0.0, t2=0.0,
                        decay=0.0):
    """A seeded sample of Kanai–Tajimi ground acceleration (m/s²) at ``fs`` Hz over ``duration`` s:
    soil frequency ``omega_g`` (rad/s), damping ratio ``zeta_g`` (-), bedrock white-noise PSD
    ``s0``, random phases from ``seed``, and the ``envelope`` ("none" or "jennings", with its
    times ``t1``, ``t2`` in s and ``decay`` in 1/s).

    Stationary part: white noise of two-sided PSD ``s0`` (m²/s³, per rad/s) through the soil
    filter (Kanai 1957, Tajimi 1960), so that the two-sided PSD of ẍ_g is

        S(ω) = s0 (ω_g⁴ + 4 ζ_g² ω_g² ω²) / ((ω_g² − ω²)² + 4 ζ_g² ω_g² ω²),

    drawn by the spectral representation (Shinozuka & Deodatis 1991) with the one-sided
    G = 2 S: ẍ_g(t_j) = Σ_k √(2 G(ω_k) Δω) cos(ω_k t_j + φ_k), ω_k = k Δω on (0, π fs), φ_k
    uniform on [0, 2π) from ``seed``, summed by an inverse real FFT of length m ≥ 2n (the
    sample is one period of the sum, so it does not repeat within the record). Its variance is
    ∫ S dω over the band. ``envelope = "jennings"`` multiplies by the shape of Jennings et al.
    (1968): (t/t1)² for t < t1, 1 up to t2, exp(−decay (t − t2)) after.

    Returns float64[n], n = round(duration fs) + 1 samples at t_k = k/fs.
    """
    n = int(round(duration * fs)) + 1
    m = 1
    while m < 2 * n:  # FFT length: the record is one period of the spectral sum, >= twice as long
        m *= 2
    dw = 2.0 * math.pi * fs / m
    w = dw * np.arange(m // 2 + 1)
    wg2 = omega_g * omega_g
    two = 2.0 * zeta_g * omega_g * w
    S = s0 * (wg2 * wg2 + two * two) / ((wg2 - w * w) ** 2 + two * two)
    amp = np.sqrt(2.0 * (2.0 * S) * dw)  # one-sided G = 2 S
    amp[0] = 0.0
    amp[-1] = 0.0
    phase = np.random.default_rng(seed).uniform(0.0, 2.0 * math.pi, m // 2 + 1)
    # irfft(X)[j] = (2/m) Re Σ_{0<k<m/2} X_k e^{2πi kj/m} when X_0 = X_{m/2} = 0, and
    # ω_k t_j = 2π kj/m: the cosine sum is (m/2) irfft(A e^{iφ})
    a = np.fft.irfft(amp * np.exp(1j * phase), m)[:n] * (m / 2.0)
    if envelope == "jennings":
        t = np.arange(n) / fs
        env = np.where(t < t1, (t / t1) ** 2 if t1 > 0 else 1.0,
                       np.where(t <= t2, 1.0, np.exp(-decay * (t - t2))))
        a = a * env
    return np.ascontiguousarray(a)
