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
    if kind not in (STARTUP, HARMONIC, RECORD):
        raise ValueError(f"kind must be STARTUP, HARMONIC or RECORD, got {kind!r}")
    if kind == STARTUP and t_acc < 0.0:
        raise ValueError(f"t_acc must be >= 0 s, got {t_acc!r}")
    if kind == RECORD and not record_sample_rate > 0.0:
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
    if kind == HARMONIC:
        return e[E_AMPLITUDE] * math.sin(TWO_PI * e[E_FREQUENCY] * t)
    if kind == RECORD:
        return _record_value(t, e[E_RECORD_SAMPLE_RATE], rec)
    raise ValueError("excitation kind must be STARTUP, HARMONIC or RECORD")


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
    if kind == HARMONIC:
        return e[E_FREQUENCY]
    if kind == RECORD:
        return math.nan
    raise ValueError("excitation kind must be STARTUP, HARMONIC or RECORD")
