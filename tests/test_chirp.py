"""The ``chirp`` / ``base_chirp`` excitation kinds (sartmd_sym/excitations/chirp.py), SI units.

Closed forms checked against independent computations: the phase against a numerical integral of
f (scipy.integrate.quad), the value at sample times against A sin(phi), the ideal tuner against
the device's derived law at f(t), a linear SDOF's response to a slow sweep against the
quasi-stationary amplitude 1/sqrt((1 - r²)² + (2ζr)²); then the batch and the sweep run it.
"""

from __future__ import annotations

import math
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from scipy.integrate import quad

from sartmd_sym.config import ConfigError, config_from_dict
from sartmd_sym.excitations import chirp as C
from sartmd_sym.runtime import excitation as ex

NO_REC = np.empty(0)
A, F0, F1, T = 3.0, 2.0, 11.0, 4.0


def packed(sweep, f0=F0, f1=F1, duration=T):
    return ex.pack_excitation(ex.CHIRP, amplitude=A, f_start=f0, f_end=f1, duration=duration, sweep=sweep)


def f_of(t, sweep, f0=F0, f1=F1, duration=T):
    """The frequency law written independently of the module (Hz)."""
    if t >= duration:
        return f1
    if sweep == "log":
        return f0 * (f1 / f0) ** (t / duration)
    return f0 + (f1 - f0) * t / duration


@pytest.mark.parametrize("sweep", ["linear", "log"])
@pytest.mark.parametrize("t", [0.0, 1e-3, 0.37, 1.9, 3.999, 4.0, 4.5, 9.25])
def test_phase_is_the_integral_of_two_pi_f(sweep, t):
    e = packed(sweep)
    integral, err = quad(lambda tau: f_of(tau, sweep), 0.0, min(t, T), epsabs=1e-13, epsrel=1e-13)
    expected = 2 * math.pi * (integral + F1 * max(t - T, 0.0))
    assert C.phase(t, e) == pytest.approx(expected, rel=1e-12, abs=1e-12)
    assert ex.frequency_hz(t, ex.CHIRP, e) == pytest.approx(f_of(t, sweep), rel=1e-14)


@pytest.mark.parametrize("sweep", ["linear", "log"])
def test_frequency_is_the_phase_rate(sweep):
    e = packed(sweep)
    h = 1e-6
    for t in (0.5, 2.0, 3.5, 6.0):
        rate = (C.phase(t + h, e) - C.phase(t - h, e)) / (2 * math.pi * 2 * h)
        assert rate == pytest.approx(ex.frequency_hz(t, ex.CHIRP, e), rel=1e-7)


def test_log_sweep_of_equal_ends_is_a_harmonic():
    e = packed("log", f0=5.0, f1=5.0)
    for t in (0.1, 2.2, 7.0):
        assert C.phase(t, e) == pytest.approx(2 * math.pi * 5.0 * t, rel=1e-14)


@pytest.mark.parametrize("sweep", ["linear", "log"])
def test_value_at_sample_times(sweep):
    e = packed(sweep)
    ts = np.arange(0.0, 6.0, 1e-3)
    # independent closed forms of the phase
    if sweep == "linear":
        k = (F1 - F0) / T
        phi = 2 * math.pi * np.where(ts <= T, F0 * ts + k * ts**2 / 2, F0 * T + k * T**2 / 2 + F1 * (ts - T))
    else:
        r = math.log(F1 / F0) / T
        phi_t = 2 * math.pi * F0 * (np.exp(r * np.minimum(ts, T)) - 1) / r
        phi = phi_t + 2 * math.pi * F1 * np.maximum(ts - T, 0.0)
    for kind in (ex.CHIRP, ex.BASE_CHIRP):
        got = np.array([ex.force(t, kind, e, NO_REC) for t in ts])
        np.testing.assert_allclose(got, A * np.sin(phi), rtol=0, atol=1e-11 * A)
    assert ex.force(-0.1, ex.CHIRP, e, NO_REC) == 0.0


def test_spec_flags():
    force, base = ex.SPECS["chirp"], ex.SPECS["base_chirp"]
    assert not force.is_base and base.is_base
    for s in (force, base):
        assert s.frequency_known and not s.is_broadband and not s.is_random


# ----------------------------------------------------------------------------- configuration

VS_TMD = {"kind": "vs_tmd", "mass": 4.0, "stiffness_min": 1.0e5, "stiffness_max": 2.0e5, "damping_ratio": 0.1}


def doc(**excitation):
    return {"primary": {"mass": 100.0, "stiffness": 2467420.0, "damping_ratio": 0.02},
            "absorber": dict(VS_TMD),
            "tuner": {"kind": "ideal", "sample_rate": 1000.0},
            "actuator": {"time_constant": 0.002},
            "excitation": {"kind": "chirp", "amplitude": 100.0, "f_start": 27.0, "f_end": 33.0, "sweep": "log",
                           **excitation},
            "simulation": {"t_end": 1.0, "dt": 2e-4}}


def test_config_reads_a_chirp_and_defaults_the_duration():
    cfg = config_from_dict(doc())
    e = cfg.excitation
    assert (e.kind, e.f_start, e.f_end, e.sweep, e.duration) == ("chirp", 27.0, 33.0, "log", None)
    packed_e = ex.pack(e, 0.0, cfg.simulation.t_end)[1]
    assert packed_e[C.E_DURATION] == 1.0  # the run's t_end
    assert config_from_dict(doc(sweep="linear", duration=0.5)).excitation.duration == 0.5


@pytest.mark.parametrize("change, field, words", [
    ({"f_end": 3000.0}, "excitation.f_end", "Nyquist"),
    ({"f_start": 3000.0, "f_end": 10.0}, "excitation.f_start", "Nyquist"),
    ({"f_start": 0.0}, "excitation.f_start", "> 0"),
    ({"sweep": "cubic"}, "excitation.sweep", "linear"),
    ({"frequency": 3.0}, "excitation.frequency", "only for"),
    ({"floor": 1, "kind": "base_chirp"}, "excitation.floor", "only for"),
])
def test_config_refuses(change, field, words):
    with pytest.raises(ConfigError) as err:
        config_from_dict(doc(**change))
    assert err.value.field == field and words in err.value.message


def test_nyquist_reads_the_frequency_the_run_reaches():
    """A sweep longer than the run is checked at the frequency reached at t_end, not f_end."""
    d = doc(f_end=5000.0, duration=1000.0, sweep="linear")  # reaches 27 + 4973/1000 Hz
    assert config_from_dict(d).excitation.f_end == 5000.0


# ----------------------------------------------------------------------------- runs

@pytest.fixture(scope="module")
def tracked():
    from sartmd_sym.runtime.simulate import simulate

    cfg = config_from_dict(doc())
    return cfg, simulate(cfg)


def test_ideal_tuner_tracks_the_sweep(tracked):
    """The ideal tuner reads f(t) at every controller sample, exactly, and the stiffness follows
    the derived law k_v = m (2 pi f)² behind the actuator's lag (tau = 2 ms, samples 1 ms apart)."""
    cfg, res = tracked
    h = res.history
    t, fd, k = h["t"], h["f_d"], h["k_v"]
    f = 27.0 * (33.0 / 27.0) ** t
    samples = np.flatnonzero(np.abs(t * 1000.0 - np.round(t * 1000.0)) < 1e-6)
    np.testing.assert_allclose(fd[samples], f[samples], rtol=1e-14)
    m = cfg.absorber.mass
    late = t > 0.05
    lagged = m * (2 * math.pi * 27.0 * (33.0 / 27.0) ** (t - 0.002)) ** 2
    assert np.max(np.abs(k[late] / lagged[late] - 1.0)) < 1e-3
    assert k[-1] / k[0] > 1.45  # it moved over the sweep: (33/27)^2 = 1.494


def test_slow_sweep_through_a_linear_sdof_peaks_at_its_natural_frequency():
    """A linear SDOF (f_n = 1 Hz, zeta = 0.05) under a slow linear chirp 0.7 -> 1.3 Hz over 300 s
    (0.002 Hz/s): the response envelope is the quasi-stationary 1/sqrt((1-r²)²+(2ζr)²) times A/K
    before resonance, and the peak is that curve's maximum 1/(2ζ sqrt(1-ζ²)) near r = 1."""
    from sartmd_sym.runtime.simulate import simulate

    fn, zeta, mass, amp = 1.0, 0.05, 100.0, 10.0
    stiffness = mass * (2 * math.pi * fn) ** 2
    cfg = config_from_dict({"primary": {"mass": mass, "stiffness": stiffness, "damping_ratio": zeta},
                            "absorber": {"kind": "none"},
                            "excitation": {"kind": "chirp", "amplitude": amp, "f_start": 0.7, "f_end": 1.3,
                                           "duration": 300.0},
                            "simulation": {"t_end": 300.0, "dt": 0.01}})
    h = simulate(cfg).history
    t, x = h["t"], h["x"]
    f = 0.7 + 0.6 * t / 300.0
    static = amp / stiffness

    def quasi(r):
        return static / math.sqrt((1 - r * r) ** 2 + (2 * zeta * r) ** 2)

    i = int(np.argmax(np.abs(x)))
    assert abs(x[i]) == pytest.approx(static / (2 * zeta * math.sqrt(1 - zeta**2)), rel=0.03)
    assert f[i] / fn == pytest.approx(1.0, abs=0.02)
    for r in (0.8, 0.9):
        window = np.abs(f - r * fn) < 0.004
        assert np.max(np.abs(x[window])) == pytest.approx(quasi(r), rel=0.03)


def test_batch_and_sweep_run_a_chirp(tracked, tmp_path):
    import pandas as pd

    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.config import config_to_dict
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    cfg, res = tracked
    table = simulate_batch(pd.DataFrame({"excitation.f_end": [31.0, 33.0]}), cfg)
    single = performance_indices(res, simulate(uncontrolled(cfg), record=False))
    assert table["pi.d_max"].tolist()[1] == single["d_max"]  # the row of the configured f_end, bit for bit
    assert table["pi.d_max"].tolist()[0] != single["d_max"]
    from sartmd_sym.features.design import toml_text

    (tmp_path / "base.toml").write_text(toml_text(config_to_dict(cfg)), encoding="utf-8")
    (tmp_path / "sweep.toml").write_text(textwrap.dedent('''
        base = "base.toml"
        [axes]
        "excitation.f_end" = [31.0, 33.0]
    '''), encoding="utf-8")
    out = subprocess.run([sys.executable, "-m", "sartmd_sym.cli", "sweep", "sweep.toml", "--out", "out"],
                         cwd=tmp_path, capture_output=True, text=True, timeout=900)
    assert out.returncode == 0, out.stderr
    swept = next((tmp_path / "out").glob("results.*"))
    from sartmd_sym.sweep import read_table

    rows = read_table(swept)
    assert rows["pi.d_max"].tolist() == table["pi.d_max"].tolist()
