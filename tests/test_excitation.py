"""Tests for sartmd_sym.runtime.excitation (paper eqs 27-28), SI units throughout."""

import math

import numpy as np
import pytest

from sartmd_sym.runtime import excitation as ex

# Paper numbers: m = 0.1 kg, r = 0.2 m, ramp 12.5 Hz/s for 2 s up to 25 Hz.
M, R, RAMP, T_ACC, F_MAX = 0.1, 0.2, 12.5, 2.0, 25.0
NO_REC = np.empty(0)


def startup(tangential=False, f_max=F_MAX):
    return ex.pack_excitation(ex.STARTUP, unbalance_mass=M, eccentricity=R, ramp_rate=RAMP,
                              f_max=f_max, t_acc=T_ACC, tangential=tangential)


def test_layout():
    """Each kind packs its own parameters, in its module's documented order."""
    e = ex.pack_excitation(ex.STARTUP, unbalance_mass=1.0, eccentricity=2.0, ramp_rate=3.0,
                           f_max=4.0, t_acc=5.0, tangential=True, amplitude=7.0)
    assert e.dtype == np.float64
    np.testing.assert_array_equal(e, [1, 2, 3, 4, 5, 1])
    np.testing.assert_array_equal(ex.pack_excitation(ex.HARMONIC, amplitude=7.0, frequency=8.0), [7, 8])
    np.testing.assert_array_equal(ex.pack_excitation(ex.RECORD, record_sample_rate=9.0), [9])
    np.testing.assert_array_equal(ex.pack_excitation(ex.CHIRP, amplitude=2.0, f_start=1.0, f_end=3.0,
                                                     duration=4.0), [2, 1, 3, 4, 0, 0.5])


@pytest.mark.parametrize("kwargs", [dict(kind=99), dict(kind=-1), dict(kind=ex.STARTUP, t_acc=-1.0),
                                    dict(kind=ex.RECORD, record_sample_rate=0.0),
                                    dict(kind=ex.KANAI_TAJIMI, record_sample_rate=0.0),
                                    dict(kind=ex.CHIRP, amplitude=1.0, f_start=0.0, f_end=1.0, duration=1.0)])
def test_pack_rejects_bad_input(kwargs):
    kind = kwargs.pop("kind")
    with pytest.raises(ValueError):
        ex.pack_excitation(kind, **kwargs)


def test_unknown_code_is_an_error_in_compiled_code():
    with pytest.raises(ValueError, match="unknown excitation kind"):
        ex.force(0.1, len(ex.KINDS), np.zeros(6), NO_REC)
    with pytest.raises(ValueError, match="unknown excitation kind"):
        ex.frequency_hz(0.1, -1, np.zeros(6))


@pytest.mark.parametrize("f_max", [F_MAX, 30.0])  # 30 Hz: frequency jumps at t_acc
@pytest.mark.parametrize("t", [0.3, 1.0, T_ACC - 1e-3, T_ACC + 1e-3, 3.0, 7.5])
def test_phase_derivative_is_two_pi_f(t, f_max):
    e = startup(f_max=f_max)
    h = 1e-6
    dphi = (ex.startup_phase(t + h, e) - ex.startup_phase(t - h, e)) / (2 * h)
    expected = 2 * math.pi * (RAMP * t if t < T_ACC else f_max)
    assert ex.frequency_hz(t, ex.STARTUP, e) == pytest.approx(expected / (2 * math.pi), rel=1e-15)
    assert dphi == pytest.approx(expected, rel=1e-6)


def test_phase_closed_form_and_continuity():
    e = startup(f_max=30.0)
    assert ex.startup_phase(-1.0, e) == 0.0
    assert ex.startup_phase(1.0, e) == pytest.approx(math.pi * RAMP)
    phi_acc = math.pi * RAMP * T_ACC**2  # 50 pi
    assert ex.startup_phase(T_ACC - 1e-12, e) == pytest.approx(phi_acc, rel=1e-10)
    assert ex.startup_phase(T_ACC, e) == pytest.approx(phi_acc, rel=1e-15)
    assert ex.startup_phase(3.0, e) == pytest.approx(phi_acc + 2 * math.pi * 30.0, rel=1e-15)


def test_startup_force_closed_form():
    e = startup()
    amp = M * R * (2 * math.pi * F_MAX) ** 2
    assert amp == pytest.approx(493.48, abs=5e-3)
    # phi(3 s) = 50 pi + 50 pi = 100 pi, so P(3) = 0 and P(3 + 1/100 s) = +amp.
    assert ex.force(3.0, ex.STARTUP, e, NO_REC) == pytest.approx(0.0, abs=1e-9)
    assert ex.force(3.01, ex.STARTUP, e, NO_REC) == pytest.approx(amp, rel=1e-12)
    assert ex.force(3.03, ex.STARTUP, e, NO_REC) == pytest.approx(-amp, rel=1e-12)
    # During the ramp, t = 1 s: f = 12.5 Hz, phi = 12.5 pi -> sin(phi) = 1.
    assert ex.force(1.0, ex.STARTUP, e, NO_REC) == pytest.approx(M * R * (2 * math.pi * 12.5) ** 2, rel=1e-12)
    assert ex.force(-0.5, ex.STARTUP, e, NO_REC) == 0.0
    # Envelope over one full period after t_acc.
    ts = np.linspace(3.0, 3.0 + 1 / F_MAX, 4001)
    p = np.array([ex.force(t, ex.STARTUP, e, NO_REC) for t in ts])
    assert np.abs(p).max() == pytest.approx(amp, rel=1e-6)


@pytest.mark.parametrize("t", [0.37, 1.1, 1.93, 2.5, 4.2])
def test_tangential_term(t):
    plain, tang = startup(False), startup(True)
    phi = math.pi * RAMP * t**2 if t < T_ACC else ex.startup_phase(t, plain)
    omega_dot = 2 * math.pi * RAMP if t < T_ACC else 0.0
    diff = ex.force(t, ex.STARTUP, tang, NO_REC) - ex.force(t, ex.STARTUP, plain, NO_REC)
    assert diff == pytest.approx(-M * R * omega_dot * math.cos(phi), abs=1e-12)
    if t < T_ACC:
        assert abs(diff) > 1e-3  # the term is really present during the ramp


def test_harmonic():
    e = ex.pack_excitation(ex.HARMONIC, amplitude=150.0, frequency=4.0)
    assert ex.force(1 / 16, ex.HARMONIC, e, NO_REC) == pytest.approx(150.0, rel=1e-15)
    assert ex.force(3 / 16, ex.HARMONIC, e, NO_REC) == pytest.approx(-150.0, rel=1e-15)
    assert ex.force(0.1, ex.HARMONIC, e, NO_REC) == pytest.approx(150.0 * math.sin(0.8 * math.pi), rel=1e-14)
    assert ex.frequency_hz(0.3, ex.HARMONIC, e) == 4.0


def test_record_interpolation():
    fs = 50.0
    rec = 3.0 - 2.0 * np.arange(11) / fs  # linear ramp in time: 3 - 2 t (N), t in [0, 0.2] s
    e = ex.pack_excitation(ex.RECORD, record_sample_rate=fs)
    ts = np.linspace(0.0, 0.2, 97)
    p = np.array([ex.force(t, ex.RECORD, e, rec) for t in ts])
    np.testing.assert_allclose(p, 3.0 - 2.0 * ts, rtol=0, atol=1e-14)
    assert ex.force(0.2, ex.RECORD, e, rec) == rec[-1]
    for t in (-1e-9, -1.0, 0.2 + 1e-9, 5.0):
        assert ex.force(t, ex.RECORD, e, rec) == 0.0
    assert ex.force(0.1, ex.RECORD, e, NO_REC) == 0.0
    assert math.isnan(ex.frequency_hz(0.1, ex.RECORD, e))


def test_startup_frequency_before_start():
    assert ex.frequency_hz(-0.1, ex.STARTUP, startup()) == 0.0


def test_jennings_envelope_multiplies_the_stationary_sample():
    """The enveloped record is the stationary one (same seed) times Jennings et al.'s shape:
    (t/t1)² before t1, 1 up to t2, exp(−decay (t − t2)) after — sample by sample, exactly."""
    from sartmd_sym.runtime.excitation import kanai_tajimi_record

    args = dict(omega_g=15.6, zeta_g=0.6, s0=0.01, seed=4, fs=200.0, duration=10.0)
    flat = kanai_tajimi_record(**args)
    env = kanai_tajimi_record(**args, envelope="jennings", t1=2.0, t2=6.0, decay=0.8)
    t = np.arange(len(flat)) / 200.0
    shape = np.where(t < 2.0, (t / 2.0) ** 2, np.where(t <= 6.0, 1.0, np.exp(-0.8 * (t - 6.0))))
    assert np.array_equal(env, flat * shape)
    assert env[0] == 0.0 and np.array_equal(env[(t >= 2.0) & (t <= 6.0)], flat[(t >= 2.0) & (t <= 6.0)])
    assert abs(env[-1]) <= math.exp(-0.8 * 4.0) * np.max(np.abs(flat)) + 1e-300
