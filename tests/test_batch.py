"""Batch simulation (sartmd_sym.batch): identical to single runs, per-row, validated, flat memory."""

from __future__ import annotations

import tracemalloc

import numpy as np
import pandas as pd
import pytest

from sartmd_sym import batch, generated
from sartmd_sym.batch import (BatchError, designs_from_axes, result_columns, simulate_batch,
                               validate_designs)
from sartmd_sym.config import ConfigError, config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled
from helpers import paper_config


def short_base(t_end=0.5, **over):
    """The paper case, shortened (the 0.128 s STFT window fits in 0.5 s)."""
    return paper_config({"simulation.t_end": t_end, **over})


@pytest.fixture(scope="module")
def base():
    # a faster run-up reaches the tuning range (20-31 Hz) within 0.5 s, and off-tuning is on, so
    # the tuner's random draws (tuner.seed) matter
    return short_base(**{"tuner.off_tune": 0.1, "excitation.ramp_rate": 50.0,
                         "excitation.t_acc": 0.5})


@pytest.fixture(scope="module")
def designs():
    d = designs_from_axes({"absorber.coupling": ["inertial", "rack_on_primary"],
                           "absorber.gear_ratio": [2.0, 4.0],
                           "tuner.seed": [0, 7],
                           "primary.mass": [100.0, 120.0]})
    d.index = pd.Index(np.arange(len(d)) * 10 + 3, name="case")  # labels, not positions
    return d


@pytest.fixture(scope="module")
def batch_out(designs, base):
    return simulate_batch(designs, base, chunk_rows=5)


def row_config(base, designs, k):
    return with_overrides(base, {c: designs[c].iloc[k] for c in designs.columns})


def expected_row(cfg):
    res = simulate(cfg, record=False)
    ref = simulate(uncontrolled(cfg), record=False)
    out = {f"{b}.{k}": v for b, vals in res.summary().items() for k, v in vals.items()}
    out.update({f"pi.{k}": v for k, v in performance_indices(res, ref).items()})
    out["tuner_updates"] = res.tuner_updates
    out.update(resource_row(cfg))
    return out


def resource_row(cfg):
    """The batch's resource columns of ``cfg`` from `resources.resources` (zeros without a device)."""
    from sartmd_sym.resources import resources

    if cfg.absorber.kind == "none":
        return dict.fromkeys(batch.RESOURCE_COLUMNS, 0.0)
    return {k: v for k, v in resources(cfg).as_json().items() if k in batch.RESOURCE_COLUMNS}


def test_columns_and_index(batch_out, designs):
    assert list(batch_out.columns) == list(designs.columns) + result_columns()
    assert batch_out.index.equals(designs.index)
    pd.testing.assert_frame_equal(batch_out[designs.columns], designs)
    assert result_columns()[:2] == ["primary.x_max_cm", "primary.x_rms_cm"]
    assert result_columns()[-13:] == ["absorber.a_rms_cm_s2", "pi.d_max", "pi.v_max", "pi.a_max",
                                      "pi.d_rms", "pi.v_rms", "pi.a_rms", "tuner_updates", "mass", "inertance",
                                      "mass_ratio", "inertance_ratio", "effective_mass_ratio"]
    assert batch_out["tuner_updates"].dtype == np.int64


def test_batch_equals_simulate_row_by_row(batch_out, designs, base):
    for k in range(len(designs)):
        want = expected_row(row_config(base, designs, k))
        got = batch_out.iloc[k]
        for name, value in want.items():
            assert got[name] == value, (k, name)  # bit-identical, not approximately


def test_seed_and_design_change_results(batch_out):
    # off_tune > 0: the seed changes the tuner's draws, hence the response
    a, b = batch_out.iloc[4], batch_out.iloc[6]  # r_g = 4 (in tune), tuner.seed 0 vs 7
    assert a["tuner.seed"] != b["tuner.seed"] and a["primary.x_max_cm"] != b["primary.x_max_cm"]
    assert (batch_out["pi.d_rms"] > 0).all() and np.isfinite(batch_out[result_columns()]).all().all()


@pytest.mark.parametrize("k", [0, 5, 15])
def test_row_rerun_alone_is_identical(batch_out, designs, base, k):
    alone = simulate_batch(designs.iloc[[k]], base)
    pd.testing.assert_frame_equal(alone, batch_out.iloc[[k]], check_exact=True)


def test_chunk_size_does_not_change_results(batch_out, designs, base):
    pd.testing.assert_frame_equal(simulate_batch(designs, base, chunk_rows=1), batch_out,
                                  check_exact=True)


def test_uncontrolled_once_per_distinct_primary(designs, base, monkeypatch):
    calls = []
    real = batch.uncontrolled

    def counting(cfg):
        calls.append(cfg.primary)
        return real(cfg)

    monkeypatch.setattr(batch, "uncontrolled", counting)
    for chunk_rows in (1, 4, 100):
        calls.clear()
        out = simulate_batch(designs, base, chunk_rows=chunk_rows)
        assert out.attrs["uncontrolled_runs"] == 2  # primary.mass 100 and 120 kg
        assert len(calls) == 2 and calls[0] != calls[1]


def test_bad_row_names_index_and_field(base, monkeypatch):
    d = pd.DataFrame({"absorber.beta_min": [0.3, 0.8, 0.2]}, index=[10, 17, 30])
    runs = []
    monkeypatch.setattr(batch, "_run_packed", lambda pk: runs.append(pk))
    with pytest.raises(BatchError) as info:
        simulate_batch(d, base)
    err = info.value
    assert str(err) == "row 17: absorber.beta_min: must be < absorber.beta_max (got 0.8 >= 0.7)"
    assert err.row == 17 and err.field == "absorber.beta_min"
    assert isinstance(err.__cause__, ConfigError) and isinstance(err, ValueError)
    assert runs == []  # refused before any simulation


def test_bad_time_step_is_a_batch_error(base):
    # a 1e11 N/m primary: omega*dt = 6.3 > RK4's limit, refused by prepare's time-step check
    d = pd.DataFrame({"primary.stiffness": [2467420.0, 1e11]}, index=["ok", "stiff"])
    with pytest.raises(BatchError) as info:
        simulate_batch(d, base)
    assert info.value.row == "stiff" and info.value.field == "simulation.dt"
    assert str(info.value).startswith("row stiff: simulation.dt: dt = 0.0002 s is too large")
    assert "\n" not in str(info.value)


def test_unknown_column(base):
    with pytest.raises(BatchError, match=r"^row 0: absorber.gear_ration: not a configuration "
                                         r"field \(did you mean 'absorber.gear_ratio'\?\)$"):
        simulate_batch(pd.DataFrame({"absorber.gear_ration": [3.0]}), base)


def test_blow_up_names_row_and_time(designs, base, monkeypatch):
    real = batch._run_packed

    def blow(pk):
        stats, info = real(pk)
        info[1, 1], info[1, 3] = 1234, 0.2468  # row 1 (label 13) blew up
        return stats, info

    monkeypatch.setattr(batch, "_run_packed", blow)
    with pytest.raises(BatchError) as info:
        simulate_batch(designs.iloc[:6], base)
    assert str(info.value) == "row 13: non-finite state at t = 0.2468 s (step 1234)"
    assert info.value.time == 0.2468 and info.value.field is None


def test_stale_stamp_recompiles_once(designs, base, monkeypatch):
    recompiles = []
    monkeypatch.setattr(core, "SOURCE_STAMP", core.SOURCE_STAMP + 1)  # as if a source changed
    monkeypatch.setattr(core, "is_stale", lambda: False)  # caught by the kernel's own report
    monkeypatch.setattr(batch, "_recompile_kernels", lambda: recompiles.append(1))
    with pytest.raises(RuntimeError, match="even after recompiling"):
        simulate_batch(designs.iloc[:3], base, chunk_rows=1)
    assert recompiles == [1]
    # a recompile that brings the code up to date: the batch then succeeds
    recompiles.clear()
    stamp = core.SOURCE_STAMP - 1
    monkeypatch.setattr(batch, "_recompile_kernels",
                        lambda: (recompiles.append(1), monkeypatch.setattr(core, "SOURCE_STAMP", stamp)))
    out = simulate_batch(designs.iloc[:3], base, chunk_rows=1)
    assert recompiles == [1] and len(out) == 3


def test_batch_error_pickles():  # dask sends worker errors back pickled
    import pickle

    err = pickle.loads(pickle.dumps(BatchError(17, "absorber.mass", "must be > 0", 0.5)))
    assert (err.row, err.field, err.message, err.time) == (17, "absorber.mass", "must be > 0", 0.5)
    assert str(err) == "row 17: absorber.mass: must be > 0"


def test_empty_batch(base):
    out = simulate_batch(pd.DataFrame({"absorber.mass": []}), base)
    assert len(out) == 0 and list(out.columns) == ["absorber.mass"] + result_columns()


def test_argument_checks(base):
    with pytest.raises(ValueError, match="chunk_rows"):
        simulate_batch(pd.DataFrame({"absorber.mass": [1.0]}), base, chunk_rows=0)
    with pytest.raises(TypeError, match="DataFrame"):
        simulate_batch({"absorber.mass": [1.0]}, base)


def test_progress_bar(base, capsys):
    simulate_batch(pd.DataFrame({"absorber.mass": [1.0, 1.2]}), base, progress=True, chunk_rows=1)
    assert "2/2" in capsys.readouterr().err
    simulate_batch(pd.DataFrame({"absorber.mass": [1.0, 1.2]}), base)  # default: off (2 rows)
    assert capsys.readouterr().err == ""


def test_memory_flat_and_no_histories(monkeypatch):
    """4000 rows in chunks of 256: the kernel gets a 0-row hist and O(chunk) arrays.

    Bound: histories of a 0.1 s run are 501 rows x 13 channels x 8 B = 52 kB per design, so one
    chunk's worth would be 13 MB and the batch's 208 MB. What must remain is O(rows) output
    (4000 x 20 columns x 8 B = 0.64 MB, held a few times while the frame is assembled) plus
    O(chunk) working arrays; 8 MB is below a single chunk of histories.
    """
    base = short_base(0.1, **{"tuner.window": 64})
    designs = designs_from_axes({"absorber.gear_ratio": {"start": 2.0, "stop": 5.0, "num": 40},
                                 "absorber.mass": {"start": 1.0, "stop": 2.0, "num": 100}})
    assert len(designs) == 4000
    simulate_batch(designs.iloc[:2], base)  # load the compiled kernel outside the measurement
    calls = []
    real = batch._batch_kernel

    def spy(model_id, X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise, hist, STATS,
            n_stats, INFO):
        calls.append((X0.shape[0], hist.shape, max(a.nbytes for a in (X0, P, CP, E, REC, WIN, NOISE)),
                      model_id))
        return real(model_id, X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise, hist,
                    STATS, n_stats, INFO)

    monkeypatch.setattr(batch, "_batch_kernel", spy)
    tracemalloc.start()
    try:
        out = simulate_batch(designs, base, chunk_rows=256, kernel="scalar")  # the lanes' own: test_lanes
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    assert len(out) == 4000 and out["pi.d_max"].notna().all()
    model = base.absorber.model
    design_calls = [c for c in calls if c[3] == generated.MODEL_IDS[model]]
    assert len(design_calls) == 16  # ceil(4000 / 256)
    assert len(calls) == 17  # and one call for the single uncontrolled reference (its own model)
    assert all(h == (0, len(core.channel_names(model))) for _, h, _, m in design_calls)
    assert max(rows for rows, _, _, _ in calls) <= 256  # a chunk
    assert max(nbytes for _, _, nbytes, _ in calls) <= 256 * 64 * 8  # the padded 64-sample windows
    assert peak < 8e6, f"peak traced memory {peak / 1e6:.1f} MB"


# --------------------------------------------------------------------------- designs_from_axes


def test_axes_grid_product_order():
    d = designs_from_axes({"absorber.gear_ratio": [2, 3, 4],
                           "absorber.mass": {"start": 1.0, "stop": 2.0, "num": 4}})
    assert d.shape == (12, 2) and isinstance(d.index, pd.RangeIndex)
    assert d["absorber.gear_ratio"].tolist() == [2] * 4 + [3] * 4 + [4] * 4  # first slowest
    assert d["absorber.mass"].tolist()[:4] == np.linspace(1.0, 2.0, 4).tolist()
    assert d["absorber.gear_ratio"].dtype == np.int64


def test_axes_random_block_zipped_then_crossed():
    axes = {"absorber.coupling": ["inertial", "rack_on_primary"],
            "absorber.mass": {"dist": "uniform", "low": 1.0, "high": 2.0, "n": 5, "seed": 1},
            "tuner.off_tune": {"dist": "uniform", "low": 0.0, "high": 0.1, "n": 5, "seed": 2}}
    d = designs_from_axes(axes)
    assert d.shape == (10, 3) and list(d.columns) == list(axes)
    masses = np.random.default_rng(1).uniform(1.0, 2.0, 5).tolist()
    assert d["absorber.mass"].tolist() == masses * 2
    assert d["tuner.off_tune"].tolist() == np.random.default_rng(2).uniform(0.0, 0.1, 5).tolist() * 2
    assert d["absorber.coupling"].tolist() == ["inertial"] * 5 + ["rack_on_primary"] * 5
    pd.testing.assert_frame_equal(designs_from_axes(axes), d)  # seeded: reproducible
    assert len(designs_from_axes({"absorber.mass": {"start": 1, "stop": 1, "num": 1}})) == 1


@pytest.mark.parametrize("axes, field, text", [
    ({}, "axes", "no axes"),
    ({"absorber.gear_ration": [1, 2]}, "axes.absorber.gear_ration",
     "not a configuration field (did you mean 'absorber.gear_ratio'?)"),
    ({"absorber.mass": []}, "axes.absorber.mass", "empty list"),
    ({"absorber.mass": {"start": 1, "stop": 2, "num": 0}}, "axes.absorber.mass", "'num' must be >= 1"),
    ({"absorber.mass": {"start": 1, "stop": 2, "nun": 3}}, "axes.absorber.mass",
     "unknown key 'nun' in the axis spec (expected start, stop, num) (did you mean 'num'?)"),
    ({"absorber.mass": {"start": 1, "stop": 2}}, "axes.absorber.mass", "missing key 'num'"),
    ({"absorber.mass": {"start": 1, "stop": float("nan"), "num": 2}}, "axes.absorber.mass",
     "'stop' must be a finite number"),
    ({"absorber.mass": {"dist": "normal", "low": 1, "high": 2, "n": 3}}, "axes.absorber.mass",
     "unknown dist 'normal'"),
    ({"absorber.mass": {"dist": "uniform", "low": 1, "high": 2, "n": 3, "sed": 1}},
     "axes.absorber.mass", "unknown key 'sed'"),
    ({"absorber.mass": {"dist": "uniform", "low": 1, "high": 2, "n": 3},
      "tuner.seed": {"dist": "uniform", "low": 0, "high": 9, "n": 4}}, "axes.tuner.seed",
     "need the same n (got n = 4, but absorber.mass has n = 3)"),
    ({"absorber.mass": 1.5}, "axes.absorber.mass", "axis spec must be"),
    ({"excitation.samples": [1.0]}, "axes.excitation.samples", "not settable"),
])
def test_axes_validation(axes, field, text):
    with pytest.raises(ConfigError) as info:
        designs_from_axes(axes)
    assert info.value.field == field and text in info.value.message
    assert "\n" not in str(info.value)


# --------------------------------------------------------------------------- column-wise path


def _count_configs(monkeypatch):
    calls = []
    real = batch.with_overrides

    def counting(cfg, overrides, **kw):
        calls.append(dict(overrides))
        return real(cfg, overrides, **kw)

    monkeypatch.setattr(batch, "with_overrides", counting)
    return calls


@pytest.mark.parametrize("tuner", ["stft", "fixed"])
def test_numeric_columns_are_applied_column_wise_and_bit_identical(base, monkeypatch, tuner):
    """Rows differing in numeric fields only (device, damping ratio, primary, actuator, tuner):
    one configuration for the whole table (the template), every row equal to its own run."""
    rng = np.random.default_rng(3)
    n = 5
    d = pd.DataFrame({"absorber.mass": rng.uniform(1.3, 1.8, n),
                      "absorber.damping_ratio": rng.uniform(0.002, 0.02, n),
                      "absorber.gear_ratio": rng.uniform(3.0, 5.0, n),
                      "primary.stiffness": rng.uniform(2.3e6, 2.6e6, n),
                      "actuator.time_constant": rng.uniform(0.01, 0.05, n),
                      "actuator.beta_rate_max": rng.uniform(2.0, 8.0, n)},
                     index=pd.Index([5, 1, 9, 2, 7], name="case"))
    if tuner == "stft":
        d["tuner.off_tune"] = rng.uniform(0.0, 0.2, n)
        d["tuner.seed"] = np.arange(n) + 3
        cfg = base
    else:
        d["tuner.beta"] = rng.uniform(0.3, 0.7, n)
        cfg = with_overrides(base, {"tuner": {"kind": "fixed", "beta": 0.5}})
    calls = _count_configs(monkeypatch)
    out = simulate_batch(d, cfg)
    assert len(calls) == 1  # the template; every other row column-wise
    assert out.attrs["uncontrolled_runs"] == n  # primary.stiffness differs in every row
    monkeypatch.undo()
    for k in range(n):
        want = expected_row(row_config(cfg, d, k))
        for name, value in want.items():
            assert out.iloc[k][name] == value, (k, name)  # bit-identical


def test_column_wise_errors_are_the_rows_own(base):
    """A numeric column's bad value is refused with the scalar path's one-line error, for the
    first bad row in table order, whichever check catches it."""
    fixed = with_overrides(base, {"tuner": {"kind": "fixed", "beta": 0.5}})
    d = pd.DataFrame({"tuner.beta": [0.5, 0.6, 0.9, 0.5],
                      "actuator.time_constant": [0.02, 1e-5, 0.02, -1.0]}, index=[4, 3, 2, 1])
    with pytest.raises(BatchError) as info:
        simulate_batch(d, fixed)
    assert str(info.value) == ("row 3: actuator.time_constant: must be >= simulation.dt = 0.0002 s "
                               "so the integrator resolves the lag (got 1e-05)")
    with pytest.raises(BatchError, match=r"^row 2: tuner.beta: must lie in \[absorber.beta_min, "
                                         r"absorber.beta_max\] = \[0.3, 0.7\] \(got 0.9\)$"):
        simulate_batch(d.iloc[[0, 2, 3]], fixed)
    with pytest.raises(BatchError, match=r"^row 1: actuator.time_constant: must be > 0"):
        validate_designs(d.iloc[[3]], fixed)
    with pytest.raises(BatchError, match=r"^row 0: absorber.mass: must be a finite number \(got nan\)$"):
        simulate_batch(pd.DataFrame({"absorber.mass": [np.nan]}), base)


@pytest.mark.parametrize("kernel, path", [("auto", "columns"), ("scalar", "columns"), ("auto", "rows")])
def test_resource_columns_are_each_rows_own_resources(kernel, path, monkeypatch):
    """The batch's ``mass``, ``inertance`` and ratio columns equal `resources` of every
    row's own configuration, bit for bit, column-wise and through the scalar path: a TMDI whose
    mass, inertance, reference and host differ by row, a SARTMD (inertance M̄(β) − m at the fixed
    tuner's β), a TMD, and a row without a device (zeros)."""
    if path == "rows":  # every row through with_overrides and prepare (frames, rows a check did not clear)
        from sartmd_sym import columns

        real = columns.column_plan

        def refuse_all(*args):
            cp = real(*args)
            cp.ok[:] = False
            return cp

        monkeypatch.setattr(columns, "column_plan", refuse_all)
    base = with_overrides(short_base(t_end=0.2), {"absorber": {
        "kind": "tmdi", "mass": 2.0, "inertance": 3.0, "reference": "ground", "stiffness": 1.0e5,
        "damping_ratio": 0.1}, "tuner": None, "actuator": None})
    rng = np.random.default_rng(19)
    n = 12
    d = pd.DataFrame({"absorber.mass": rng.uniform(1.0, 3.0, n), "absorber.inertance": rng.uniform(0.5, 4.0, n),
                      "absorber.reference": ["ground", "host"] * (n // 2),
                      "primary.mass": rng.uniform(90.0, 110.0, n)})
    out = simulate_batch(d, base, kernel=kernel)
    sart = with_overrides(short_base(t_end=0.2), {"tuner": {"kind": "fixed", "beta": 0.5}})
    s = pd.DataFrame({"absorber.mass": [1.4, 1.6, 1.8], "tuner.beta": [0.35, 0.5, 0.65],
                      "absorber.m_case": [0.0, 0.2, 0.4], "absorber.gear_ratio": [3.0, 4.0, 5.0]})
    out_s = simulate_batch(s, sart, kernel=kernel)
    tmd = with_overrides(base, {"absorber": {"kind": "tmd", "mass": 2.0, "stiffness": 1.0e5, "damping_ratio": 0.1}})
    t = pd.DataFrame({"absorber.mass": [1.0, 2.5], "absorber.kind": ["tmd", "none"]})
    out_t = simulate_batch(t, tmd, kernel=kernel)
    for table, cfg, rows in ((out, base, d), (out_s, sart, s), (out_t, tmd, t)):
        for k in range(len(rows)):
            want = resource_row(row_config(cfg, rows, k))
            for name, value in want.items():
                assert table.iloc[k][name] == value, (k, name)  # bit-identical
    np.testing.assert_allclose(out["inertance"], d["absorber.inertance"], rtol=1e-13)  # (m + b) - m
    assert (out["mass_ratio"] == d["absorber.mass"] / d["primary.mass"]).all()
    host = d["absorber.reference"] == "host"
    m, b = d["absorber.mass"], d["absorber.inertance"]
    np.testing.assert_allclose(out["effective_mass_ratio"][host], (m**2 / (m + b) / d["primary.mass"])[host],
                               rtol=1e-14)
    np.testing.assert_allclose(out["effective_mass_ratio"][~host], ((m + b) / d["primary.mass"])[~host],
                               rtol=1e-14)
    assert out_t.iloc[1][list(batch.RESOURCE_COLUMNS)].tolist() == [0.0] * 5
