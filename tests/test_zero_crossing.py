"""The zero-crossing tuner (sartmd_sym/tuners/zero_crossing.py): its estimate against an
independent NumPy implementation and against the interpolation error bound on a sampled sine, in
the loop on a harmonic force, tracking a chirp within its derived lag bound, and the lane kernel
bit-identical to the scalar one.

The error bound. Samples of sin(θ) a step h = 2π f / fs apart, the zero between phases −α and β
(α + β = h): the linearly interpolated zero is off by αβ(β − α)/6 + O(h⁵) rad, at most
h³ / (36√3) (at β − α = h/√3). The estimate spans c − 1 half periods between its first and last
crossing, (c − 1) fs / (2 f) samples, and two endpoint errors of at most h³/(36√3) / h samples
each, so |f̂ / f − 1| <= h³ / (18√3 π (c − 1)).
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sartmd_sym.batch import simulate_batch
from sartmd_sym.runtime.simulate import simulate
from sartmd_sym.tuners import zero_crossing as zc
from helpers import paper_config

FS, WINDOW, HOP = 1000.0, 128, 10
TUNER = {"kind": "zero_crossing", "signal": "excitation", "sample_rate": FS, "window": WINDOW, "hop": HOP}


def crossings_numpy(y: np.ndarray) -> np.ndarray:
    """Crossing instants (samples) of ``y``: a sign change between neighbours, linearly interpolated."""
    neg = y < 0.0
    i = np.nonzero(neg[:-1] != neg[1:])[0]
    return i + y[i] / (y[i] - y[i + 1])


def estimate_numpy(y: np.ndarray, fs: float) -> float:
    tau = crossings_numpy(y)
    if tau.size < 2 or not tau[-1] > tau[0]:
        return math.nan
    return fs * (tau.size - 1) / (2.0 * (tau[-1] - tau[0]))


def bound(f: float, fs: float, half_periods: int) -> float:
    h = 2.0 * math.pi * f / fs
    return h**3 / (18.0 * math.sqrt(3.0) * math.pi * half_periods)


@pytest.mark.parametrize("f, phase", [(23.7, 0.0), (23.7, 1.1), (61.0, 0.3), (7.5, 2.0)])
def test_a_sampled_sine_within_the_interpolation_bound(f, phase):
    y = np.sin(2 * math.pi * f * np.arange(WINDOW) / FS + phase)
    x = np.empty(WINDOW)
    x[:] = y  # the ring buffer, full and unwrapped
    got = zc.crossing_frequency(x, WINDOW, WINDOW, FS)  # plain Python
    c = crossings_numpy(y).size
    assert c >= 2
    assert got == pytest.approx(estimate_numpy(y, FS), rel=1e-13)
    assert abs(got / f - 1.0) <= bound(f, FS, c - 1) + 1e-13
    # a wrapped buffer (the oldest sample at count % window) reads the same frames
    count = WINDOW + 37
    ring = np.empty(WINDOW)
    for j in range(count):
        ring[j % WINDOW] = y[j - (count - WINDOW)] if j >= count - WINDOW else 9.0
    assert zc.crossing_frequency(ring, count, WINDOW, FS) == got


def test_fewer_than_two_crossings_is_no_estimate():
    assert math.isnan(zc.crossing_frequency(np.array([1.0, 2.0, -1.0, -2.0]), 4, 4, FS))
    assert math.isnan(zc.crossing_frequency(np.ones(16), 16, 16, FS))
    assert zc.crossing_frequency(np.array([1.0, -1.0, 1.0]), 3, 3, FS) == pytest.approx(FS / 2.0)


def harmonic_run(f: float):
    cfg = paper_config({"simulation.t_end": 1.0}, tuner=TUNER,
                       excitation={"kind": "harmonic", "amplitude": 10.0, "frequency": f})
    return cfg, simulate(cfg)


def test_in_the_loop_the_estimates_are_the_numpy_ones_on_the_sampled_force():
    f = 22.0
    cfg, res = harmonic_run(f)
    every = cfg.steps_per_sample
    n_samples = int(round(cfg.simulation.t_end / cfg.simulation.dt)) // every + 1
    force = 10.0 * np.sin(2 * math.pi * f * (np.arange(n_samples) * every * cfg.simulation.dt))
    want = []
    for count in range(HOP, n_samples + 1, HOP):
        est = estimate_numpy(force[max(0, count - WINDOW):count], FS)
        if est == est:
            want.append(est)
    assert res.tuner_updates == len(want) > 80
    f_d = res.history["f_d"]
    assert f_d[-1] == pytest.approx(want[-1], rel=1e-13)
    c = int(2 * (WINDOW - 1) * f / FS)  # whole half periods a full window holds at least
    assert abs(f_d[-1] / f - 1.0) <= bound(f, FS, c - 1)
    # and the device is tuned to it: the paper's SARTMD law at the estimate
    from sartmd_sym.runtime import integrator
    from sartmd_sym.runtime.simulate import prepare

    plan = prepare(cfg)
    want_beta = integrator.tune_at(int(plan.cp["model"]), float(f_d[-1]), plan.p, plan.cp[()])
    assert res.final_state[-1] == pytest.approx(want_beta, rel=1e-4)


def test_it_tracks_a_chirp_within_its_lag_bound():
    """A linear chirp f(t) = f0 + k t: between crossings a phase of (c − 1)π passes, so the
    estimate is the mean of f over [tau_first, tau_last], f at their midpoint, which is within a
    quarter period 1/(4 f0) of the window's centre (W − 1)/(2 fs) before the update; the update
    is at most hop/fs old. So |f_d(t) − f(t − (W − 1)/(2 fs))| <= k (hop/fs + 1/(4 f0)) plus the
    interpolation bound."""
    f0, f1, t_end = 15.0, 30.0, 4.0
    cfg = paper_config({"simulation.t_end": t_end}, tuner=TUNER,
                       excitation={"kind": "chirp", "amplitude": 10.0, "f_start": f0, "f_end": f1})
    res = simulate(cfg)
    t, f_d = res.history["t"], res.history["f_d"]
    k = (f1 - f0) / t_end
    lag = (WINDOW - 1) / (2 * FS)
    on = t > WINDOW / FS + HOP / FS
    f_true = f0 + k * (t[on] - lag)
    tol = k * (HOP / FS + 1.0 / (4 * f0)) + f1 * bound(f1, FS, int(2 * (WINDOW - 1) * f0 / FS) - 1)
    err = np.abs(f_d[on] - f_true)
    assert err.max() <= tol
    # the lag is real: the estimate of f(t) itself misses by more than the bound allows
    assert np.max(np.abs(f_d[on] - (f0 + k * t[on]))) > k * lag > tol


def test_lanes_equal_the_scalar_kernel_bit_for_bit():
    """Every lane on the excitation with the same window (one update for the group), and lanes
    measuring the primary's displacement (each its own), off-tuned by their own seeds."""
    base = paper_config({"simulation.t_end": 0.4, "simulation.dt": 5e-4, "tuner.off_tune": 0.1,
                         "excitation.ramp_rate": 60.0, "excitation.t_acc": 0.4}, tuner=TUNER)
    rng = np.random.default_rng(3)
    n = 9
    shared = pd.DataFrame({"absorber.mass": rng.uniform(1.3, 1.8, n), "tuner.seed": np.arange(n)})
    got = simulate_batch(shared, base, kernel="lanes")
    pd.testing.assert_frame_equal(got, simulate_batch(shared, base, kernel="scalar"), check_exact=True)
    assert got["tuner_updates"].min() > 0 and got["primary.x_max_cm"].nunique() == n
    mixed = shared.assign(tuner=[dict(TUNER, signal="primary_displacement", off_tune=0.1) if i % 2 else
                                 dict(TUNER, off_tune=0.1) for i in range(n)])
    got = simulate_batch(mixed, base, kernel="lanes")
    pd.testing.assert_frame_equal(got, simulate_batch(mixed, base, kernel="scalar"), check_exact=True)
    assert got["primary.x_max_cm"].nunique() == n
