"""The lane kernel (sartmd_sym.runtime.lanes): designs in SIMD lanes, bit-identical to the scalar
kernel on a batch mixing tuners, peak modes, actuator limits and varied parameters, on SDOF hosts
and shear frames, under a force or ground motion."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from sartmd_sym import batch
from sartmd_sym.batch import simulate_batch
from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.runtime import lanes, statistics
from sartmd_sym.runtime.simulate import prepare, run_plan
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


def test_supports_one_kind_of_structure_and_excitation_input():
    """Force and ground motion, SDOF hosts and frames all run in lanes, one of each per call."""
    cp = np.zeros(2, dtype=batch.core.CONTROL_DTYPE)
    e, rec, n_rec = np.zeros((2, 9)), np.zeros((2, 1)), np.zeros(2, np.int64)
    for name in ("base", "floors"):
        both = cp.copy()
        both[name] = 1
        assert lanes.supports(both, e, rec, n_rec, 0)
        both[name][1] = 0
        assert not lanes.supports(both, e, rec, n_rec, 0)
    floors = cp.copy()
    floors["floors"] = 3
    floors["host_floor"][1] = 1  # where the device, its reference and the force are: per lane
    floors["force_floor"][0] = 2
    assert lanes.supports(floors, e, rec, n_rec, 0)


def _lanes_equal_simulate(cfgs):
    """Run ``cfgs`` (one model, one excitation) as one lane-kernel call and check every lane
    against its own single run (`run_plan`, what `simulate` runs) bit for bit: statistics (drifts
    included), tuner updates and the actuator's budget. Returns the lanes' statistics."""
    plans = [prepare(c) for c in cfgs]
    pk = batch._pack(plans)
    assert lanes.supports(pk.CP, pk.E, pk.REC, pk.n_rec, 0)
    names = batch.core.stat_names(*pk.layout)
    stats, info = lanes.run(int(pk.CP[0]["model"]), pk.X0, pk.P, pk.CP, pk.E, pk.REC, pk.n_rec, pk.n_win,
                            pk.NOISE, pk.n_noise, len(names))
    assert (info[:, 0] == batch.core.SOURCE_STAMP).all() and (info[:, 1] == -1).all()
    for k, plan in enumerate(plans):
        res = run_plan(plan, record=False)
        assert list(res.stats) == list(names)
        assert np.array_equal(stats[k], np.array(list(res.stats.values()))), k
        assert info[k, 2] == res.tuner_updates
        if res.actuator is not None:
            budget = info[k, batch.core.INFO_BUDGET:]
            assert np.array_equal(budget, np.array(list(res.actuator.values()))), k
    return stats, names


FRAME = {"kind": "shear_frame", "masses": [2000.0, 1500.0, 1000.0], "stiffnesses": [4.0e6, 3.0e6, 2.0e6],
         "damping_ratios": [0.02, 0.03]}
FRAME_SARTMD = {"kind": "sartmd", "mass": 10.0, "stiffness": 1e4, "damping_ratio": 0.1, "gear_ratio": 2.0,
                "r1": 0.05, "beta_min": 0.5, "beta_max": 2.0, "reference": "host"}
FRAME_STFT = {"kind": "stft", "signal": "primary_displacement", "sample_rate": 1000.0, "window": 128, "hop": 10,
              "nfft": 256, "band": [0.5, 6.0], "interpolate": True, "off_tune": 0.1}
FRAME_TUNERS = [FRAME_STFT, {"kind": "ideal", "sample_rate": 1000.0, "off_tune": 0.05}, {"kind": "fixed", "beta": 1.4},
                dict(FRAME_STFT, signal="excitation")]


def _frame_rows(excitation, absorber=FRAME_SARTMD, actuator=None, n=7, t_end=0.6, tuners=FRAME_TUNERS):
    """``n`` configs of a 3-storey frame: the device on floor 3 or 2, tuners, peak modes, a force
    limit on some rows and a power limit on one, the device's mass varied."""
    actuator = actuator or {"time_constant": 0.02, "beta_rate_max": 5.0}
    out = []
    for k in range(n):
        act = dict(actuator)
        if k % 3 == 1:
            act["force_max"] = 0.5
        if k == 2:
            act["power_max"] = 0.05
        dev = dict(absorber, mass=absorber["mass"] * (1.0 + 0.05 * k))
        if "floor" not in dev:
            dev["floor"] = 3 - k % 2
        out.append(config_from_dict({
            "structure": FRAME, "absorber": dev, "tuner": tuners[k % len(tuners)], "actuator": act,
            "excitation": excitation,
            "simulation": {"t_end": t_end, "dt": 1e-3, "peaks": "interpolated" if k % 2 else "samples"}}))
    return out


FORCE_ON_FLOOR_1 = {"kind": "harmonic", "amplitude": 800.0, "frequency": 2.2, "floor": 1}


@pytest.mark.parametrize("actuator", [{"time_constant": 0.02, "beta_rate_max": 5.0},
                                      {"order": 2, "bandwidth": 100.0, "beta_rate_max": 5.0}],
                         ids=["lag", "follower"])
def test_frame_lanes_equal_simulate(actuator):
    """A 3-storey frame, the force on floor 1, the device on floor 3 or 2, mixed tuners, limits and
    peak modes, both actuator orders: every lane is its single run, bit for bit (drifts too)."""
    stats, names = _lanes_equal_simulate(_frame_rows(FORCE_ON_FLOOR_1, actuator=actuator))
    assert names[-6:] == ("drift1_max", "drift1_rms", "drift2_max", "drift2_rms", "drift3_max", "drift3_rms")
    assert len({tuple(r) for r in stats}) == stats.shape[0]  # the rows differ
    assert (stats[:, -6:] > 0).all()


@pytest.mark.parametrize("reference", ["floor:1", "ground"])
def test_frame_lanes_with_a_referenced_rack_equal_simulate(reference):
    """The rack on floor 1 (a device model of three coordinates: the host and the reference
    floors, the device's own gathered from the frame) and on the ground, under the force on
    floor 1 and without actuator limits on most rows."""
    dev = dict(FRAME_SARTMD, reference=reference, floor=3)
    _lanes_equal_simulate(_frame_rows(FORCE_ON_FLOOR_1, absorber=dev, n=5))


def test_ground_motion_frame_lanes_equal_simulate():
    _lanes_equal_simulate(_frame_rows({"kind": "base_harmonic", "amplitude": 0.8, "frequency": 2.5}, n=6))
    kt = {"kind": "kanai_tajimi", "omega_g": 15.6, "zeta_g": 0.6, "s0": 0.01, "seed": 3}
    _lanes_equal_simulate(_frame_rows(kt, n=5, tuners=[FRAME_TUNERS[0], FRAME_TUNERS[2], FRAME_TUNERS[3]]))


def _sdof_ground_rows(base, excitation, n=7):
    tuners = [dict(paper_case_dict()["tuner"], off_tune=0.1), {"kind": "fixed", "beta": 0.45}]
    if excitation["kind"] == "base_harmonic":
        tuners.append({"kind": "ideal", "sample_rate": 1000.0, "off_tune": 0.05})
    out = []
    for k in range(n):
        out.append(with_overrides(base, {
            "excitation": excitation, "tuner": tuners[k % len(tuners)], "absorber.gear_ratio": 3.0 + 0.3 * k,
            "simulation.peaks": "interpolated" if k % 2 else "samples",
            "actuator.force_max": 2.0 if k % 3 == 1 else math.inf}))
    return out


@pytest.mark.parametrize("kind", ["base_harmonic", "kanai_tajimi", "base_record"])
def test_ground_motion_lanes_equal_simulate(base, kind, tmp_path):
    """Ground motion on the SDOF host: ẍ_g on the model's ground input, absolute accelerations of
    the host in the statistics (the velocity's Hermite peak on the relative slope): every lane is
    its single run, bit for bit."""
    from sartmd_sym.experiments.buildings import write_synthetic_at2

    excitation = {"base_harmonic": {"kind": "base_harmonic", "amplitude": 2.0, "frequency": 25.0},
                  "kanai_tajimi": {"kind": "kanai_tajimi", "omega_g": 150.0, "zeta_g": 0.3, "s0": 0.01,
                                   "seed": 4},
                  "base_record": {"kind": "base_record",
                                  "file": str(write_synthetic_at2(tmp_path / "r.AT2", 0.5, 7))}}[kind]
    stats, names = _lanes_equal_simulate(_sdof_ground_rows(base, excitation))
    assert len({tuple(r) for r in stats}) == stats.shape[0]


def test_a_ground_motion_frame_batch_in_lanes_equals_the_scalar_kernel(monkeypatch):
    """simulate_batch of frame rows under ground motion (host floor, tuner, limits varied per row):
    one lane-kernel call for the design rows, the result table equal to the scalar kernel's."""
    doc = {"structure": FRAME, "absorber": dict(FRAME_SARTMD, floor=3), "tuner": FRAME_TUNERS[0],
           "actuator": {"time_constant": 0.02, "beta_rate_max": 5.0},
           "excitation": {"kind": "base_harmonic", "amplitude": 0.8, "frequency": 2.5},
           "simulation": {"t_end": 0.6, "dt": 1e-3}}
    cfg = config_from_dict(doc)
    n = 9
    d = pd.DataFrame({"absorber.floor": [3 - k % 2 for k in range(n)],
                      "absorber.mass": np.linspace(8.0, 12.0, n),
                      "tuner": [FRAME_TUNERS[k % 3] for k in range(n)],
                      "actuator.force_max": np.where(np.arange(n) % 4 == 1, 0.5, np.inf)})
    calls = []
    real = lanes.run
    monkeypatch.setattr(lanes, "run", lambda *a: calls.append(a[1].shape[0]) or real(*a))
    got = simulate_batch(d, cfg, kernel="lanes")
    assert calls and max(calls) == n
    monkeypatch.undo()
    pd.testing.assert_frame_equal(got, simulate_batch(d, cfg, kernel="scalar"), check_exact=True)
    assert got["pi.d_max"].nunique() == n and "drift1.max_cm" in got.columns


def test_ground_motion_rows_in_lanes_equal_simulate(base):
    """Base-excited rows run in lanes and each row equals its own `simulate` run (ẍ_g on every
    mass, absolute accelerations), bit for bit; the force-excited rows of the same designs differ."""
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
