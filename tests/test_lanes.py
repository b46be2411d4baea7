"""The lane kernel (sartmd_sym.runtime.lanes): designs in SIMD lanes, bit-identical to the scalar
kernel on a batch mixing tuners, peak modes, actuator limits and varied parameters."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sartmd_sym import batch
from sartmd_sym.batch import simulate_batch
from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.runtime import lanes, statistics
from helpers import paper_config


@pytest.fixture(scope="module")
def base():
    return paper_config({"simulation.t_end": 0.4, "simulation.dt": 5e-4, "tuner.off_tune": 0.1,
                         "excitation.ramp_rate": 60.0, "excitation.t_acc": 0.4})


@pytest.fixture(scope="module")
def mixed(base):
    """19 designs of one model (one lane group, padded): STFT, fixed and
    ideal tuners, sampled and interpolated peaks, a force limit on some, numeric fields varied."""
    stft = dict(paper_case_dict()["tuner"], off_tune=0.1)
    tuners = [stft, {"kind": "fixed", "beta": 0.45}, {"kind": "ideal", "sample_rate": 1000.0,
                                                      "off_tune": 0.05}]
    rng = np.random.default_rng(5)
    n = 19
    return pd.DataFrame({
        "tuner": [tuners[i % 3] for i in range(n)],
        "simulation.peaks": ["interpolated" if i % 2 else "samples" for i in range(n)],
        "absorber.mass": rng.uniform(1.3, 1.8, n),
        "absorber.gear_ratio": rng.uniform(3.0, 5.0, n),
        "absorber.damping_ratio": rng.uniform(0.002, 0.02, n),
        "primary.stiffness": rng.uniform(2.3e6, 2.6e6, n),
        "actuator.time_constant": rng.uniform(0.01, 0.04, n),
        "actuator.force_max": np.where(np.arange(n) % 4 == 1, 2.0, np.inf),
    })


def test_lanes_equal_the_scalar_kernel_bit_for_bit(mixed, base, monkeypatch):
    calls = []
    real = lanes.run
    monkeypatch.setattr(lanes, "run", lambda *a: calls.append(a[1].shape[0]) or real(*a))
    got = simulate_batch(mixed, base, kernel="lanes")
    assert calls and max(calls) == len(mixed)  # every design row in one lane-kernel call
    monkeypatch.undo()
    want = simulate_batch(mixed, base, kernel="scalar")
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    # the mix matters: tuners, limits and parameters change the response
    assert got["primary.x_max_cm"].nunique() == len(mixed)
    assert (got["tuner_updates"][1::3] == 0).all() and (got["tuner_updates"][0::3] > 0).all()


def test_supports_only_one_dt_steps_and_excitation():
    cp = np.zeros(3, dtype=batch.core.CONTROL_DTYPE)
    e, rec, n_rec = np.zeros((3, 9)), np.zeros((3, 1)), np.zeros(3, np.int64)
    assert lanes.supports(cp, e, rec, n_rec, 0)
    assert not lanes.supports(cp, e, rec, n_rec, 10)  # histories: the scalar kernel
    other = cp.copy()
    other["dt"][1] = 1e-3
    assert not lanes.supports(other, e, rec, n_rec, 0)
    e2 = e.copy()
    e2[2, 0] = 1.0
    assert not lanes.supports(cp, e2, rec, n_rec, 0)
    mixed_order = cp.copy()
    mixed_order["order"][1] = 2  # one actuator order per call: the follower's rate is a state row
    assert not lanes.supports(mixed_order, e, rec, n_rec, 0)


def test_kernel_argument(base):
    with pytest.raises(ValueError, match="kernel must be one of 'auto', 'lanes', 'scalar'"):
        simulate_batch(pd.DataFrame({"absorber.mass": [1.5]}), base, kernel="simd")
    assert batch.lane_min_rows() == 2 * lanes.GROUP * batch.numba.get_num_threads()


def test_lane_kernel_memory_is_per_call(base, monkeypatch):
    """The lane kernel's working arrays are O(rows of a call): a 64-row call allocates a few
    times its packed input, not histories (a 0.4 s run's would be 801 x 13 x 8 B per design)."""
    import tracemalloc

    d = pd.DataFrame({"absorber.mass": np.linspace(1.3, 1.8, 64)})
    simulate_batch(d.iloc[:2], base, kernel="lanes")
    tracemalloc.start()
    try:
        simulate_batch(d, base, kernel="lanes")
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert peak < 64 * 801 * 13 * 8 / 4, f"peak traced memory {peak / 1e6:.2f} MB"


def test_uniform_peaks_take_the_vectorized_statistics(mixed, base):
    """All lanes alive and one peak mode: the branch-free statistics (selects), still equal."""
    d = mixed.drop(columns=["simulation.peaks"]).iloc[:9]
    cfg = with_overrides(base, {"simulation.peaks": "interpolated"})
    pd.testing.assert_frame_equal(simulate_batch(d, cfg, kernel="lanes"),
                                  simulate_batch(d, cfg, kernel="scalar"), check_exact=True)


def _hermite_peak_reference(p0, m0, p1, m1):
    """The cubic Hermite's max |p(s)| on [0, 1] written plainly with branches (the oracle of the
    one compiled, branch-free `statistics.hermite_peak`)."""
    a = 2.0 * (p0 - p1) + m0 + m1
    b = 3.0 * (p1 - p0) - 2.0 * m0 - m1
    best = max(abs(p0), abs(p1))
    if a != 0.0:
        disc = b * b - 3.0 * a * m0
        if disc >= 0.0:
            root = math.sqrt(disc)
            for s in ((-b + root) / (3.0 * a), (-b - root) / (3.0 * a)):
                if 0.0 < s < 1.0:
                    best = max(best, abs(((a * s + b) * s + m0) * s + p0))
    elif b != 0.0:
        s = -m0 / (2.0 * b)
        if 0.0 < s < 1.0:
            best = max(best, abs((b * s + m0) * s + p0))
    return best


def _parabola_peak_reference(y0, y1, y2):
    if abs(y1) >= abs(y0) and abs(y1) >= abs(y2):
        curv = y0 - 2.0 * y1 + y2
        if curv != 0.0:
            return abs(y1 - (y2 - y0) * (y2 - y0) / (8.0 * curv))
    return abs(y1)


def test_branch_free_peaks_equal_the_plain_formulas():
    rng = np.random.default_rng(1)
    cases = [tuple(rng.standard_normal(4)) for _ in range(300)]
    cases += [(1.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 2.0, 1.0),  # a = 0, b = 0
              (1.0, 2.0, 1.0, -2.0), (0.5, 3.0, 0.2, -3.0), (-1.0, 0.0, 1.0, 6.0)]
    for c in cases:
        assert statistics.hermite_peak(*c) == _hermite_peak_reference(*c), c
        assert statistics.parabola_peak(*c[:3]) == _parabola_peak_reference(*c[:3]), c
    assert statistics.parabola_peak(1.0, 2.0, 3.0) == 2.0  # curv = 0: the middle sample
    # a dense sampling of the cubic never exceeds the peak and comes within its grid's error
    for c in cases[:50]:
        p0, m0, p1, m1 = c
        s = np.linspace(0.0, 1.0, 20001)
        a, b = 2 * (p0 - p1) + m0 + m1, 3 * (p1 - p0) - 2 * m0 - m1
        dense = np.abs(((a * s + b) * s + m0) * s + p0).max()
        assert dense <= statistics.hermite_peak(*c) * (1 + 1e-12) + 1e-300
        assert statistics.hermite_peak(*c) - dense <= 1e-7 * (abs(a) + abs(b) + abs(m0) + 1)


def test_shared_stft_of_the_excitation_is_each_lane_s_own(base):
    """Every lane runs the same STFT of the excitation force (one sliding DFT for the group),
    with its own off-tuning draws, design and tuning law: still the scalar kernel's numbers."""
    rng = np.random.default_rng(9)
    n = 11
    d = pd.DataFrame({"absorber.gear_ratio": rng.uniform(3.0, 5.0, n),
                      "absorber.mass": rng.uniform(1.3, 1.8, n),
                      "tuner.off_tune": rng.uniform(0.0, 0.2, n), "tuner.seed": np.arange(n)})
    got = simulate_batch(d, base, kernel="lanes")
    pd.testing.assert_frame_equal(got, simulate_batch(d, base, kernel="scalar"), check_exact=True)
    assert got["tuner_updates"].min() > 0 and got["primary.x_max_cm"].nunique() == n


def test_ground_motion_rows_take_the_scalar_kernel_and_equal_simulate(base):
    """The lane step has no ground-motion input: base-excited rows are refused by `supports` and,
    even with kernel="lanes", each row equals its own `simulate` run (ẍ_g on every mass,
    absolute accelerations), bit for bit; the force-excited rows of the same designs differ."""
    cp = np.zeros(2, dtype=batch.core.CONTROL_DTYPE)
    e, rec, n_rec = np.zeros((2, 9)), np.zeros((2, 1)), np.zeros(2, np.int64)
    cp["base"][1] = 1
    assert not lanes.supports(cp, e, rec, n_rec, 0)

    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    cfg = with_overrides(base, {"excitation": {"kind": "base_harmonic", "amplitude": 2.0, "frequency": 25.0}})
    d = pd.DataFrame({"absorber.gear_ratio": np.linspace(3.0, 5.0, 3)})
    got = simulate_batch(d, cfg, kernel="lanes")
    for k in range(len(d)):
        row = with_overrides(cfg, {"absorber.gear_ratio": float(d["absorber.gear_ratio"].iloc[k])})
        res = simulate(row, record=False)
        want = {f"{b}.{key}": v for b, vals in res.summary().items() for key, v in vals.items()}
        want.update({f"pi.{key}": v for key, v in
                     performance_indices(res, simulate(uncontrolled(row), record=False)).items()})
        for name, value in want.items():
            assert got[name].iloc[k] == value, (k, name)
    forced = simulate_batch(d, base, kernel="lanes")
    assert (forced["primary.a_max_cm_s2"] != got["primary.a_max_cm_s2"]).all()


def test_hermite_bound_caps_every_interior_candidate():
    """The lane kernel skips a group's Hermite peaks when no lane's `statistics.hermite_bound` exceeds its
    running peak: exact only if the bound caps the computed peak (interior candidates included)."""
    rng = np.random.default_rng(3)
    scales = 10.0 ** rng.uniform(-12, 12, (4000, 1))
    cases = list(rng.standard_normal((4000, 4)) * scales)
    # near-harmonic steps (the kernel's case: small a and b), a = 0 and b = 0
    h = rng.uniform(1e-3, 0.3, 2000)
    ph = rng.uniform(0, 2 * np.pi, 2000)
    cases += list(np.stack([np.sin(ph), h * np.cos(ph), np.sin(ph + h), h * np.cos(ph + h)], 1))
    cases += [(1.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 0.0), (1.0, 1.0, 2.0, 1.0), (0.5, 3.0, 0.2, -3.0)]
    hits = 0
    for c in cases:
        c = tuple(float(v) for v in c)
        peak = statistics.hermite_peak(*c)
        ends = max(abs(c[0]), abs(c[2]))
        assert peak <= max(ends, statistics.hermite_bound(*c)), c
        hits += peak > ends
    assert hits > 100  # interior extrema do occur in the cases
