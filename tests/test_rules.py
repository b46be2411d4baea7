"""sartmd_sym.rules: each rule one broadcasting function, the same numbers on floats and arrays,
and the one function config, simulate.prepare and the batch's columns call."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest

from sartmd_sym import config as C
from sartmd_sym import columns, rules
from sartmd_sym.constants import NO_LIMIT
from sartmd_sym.generated import registry

ROOT = Path(__file__).resolve().parents[1] / "sartmd_sym"


def _elementwise(fn, *columns):
    """``fn`` of every row's floats, as an array (the single runs' values)."""
    return np.array([fn(*(float(c[i]) if np.ndim(c) else c for c in columns))
                     for i in range(len(next(c for c in columns if np.ndim(c))))])


def test_damping_coefficient_closed_form_and_bit_identical_over_columns():
    # the paper's primary: 2 * 0.05 * sqrt(2467.42e3 * 100) = 1570.80... N s/m
    c = rules.damping_coefficient(0.05, 2467.42e3, 100.0)
    assert type(c) is float and c == 2.0 * 0.05 * math.sqrt(2467.42e3 * 100.0)
    assert c == pytest.approx(1570.8023427535, rel=1e-12)
    rng = np.random.default_rng(0)
    z, k, m = rng.uniform(0, 1, 50), rng.uniform(1, 1e7, 50), rng.uniform(0.1, 1e3, 50)
    col = rules.damping_coefficient(z, k, m)
    assert np.array_equal(col, _elementwise(rules.damping_coefficient, z, k, m))
    assert rules.damping_coefficient(0.5, 1e300, 1e300) == math.inf  # K M overflows: inf, no warning
    assert C.PrimaryConfig(mass=100.0, stiffness=2467.42e3, damping_ratio=0.05).c == c


def test_bounds_are_the_fields():
    f = C._fields("primary")["damping_ratio"]  # 0 <= zeta < 1
    x = np.array([-0.1, 0.0, 0.5, 1.0, np.nan])
    assert rules.within_bounds(f, x).tolist() == [False, True, True, False, False]
    assert [rules.within_bounds(f, float(v)) for v in x] == [False, True, True, False, False]
    assert rules.within_bounds(C._fields("primary")["mass"], 0.0) is False  # > 0
    assert rules.within_bounds(C._fields("tuner")["band"], -5.0) is True  # no declared bounds


def test_number_and_integer_values():
    x = np.array([1.0, np.inf, -np.inf, np.nan, 2.5])
    assert rules.number_ok(x, True).tolist() == [True, True, False, False, True]
    assert rules.number_ok(x).tolist() == [True, False, False, False, True]
    assert [rules.number_ok(float(v), True) for v in x] == [True, True, False, False, True]
    assert rules.integral_ok(x).tolist() == [True, False, False, False, False]
    assert rules.integral_ok(8.0) is True and rules.integral_ok(8.5) is False
    for value, text in ((math.nan, "must be a finite number (got nan)"), (-math.inf, "(got -inf)")):
        with pytest.raises(C.ConfigError, match=re.escape(text)):
            C.with_overrides(C.config_from_dict(C.paper_case_dict()), {"primary.mass": value})
    with pytest.raises(C.ConfigError, match=re.escape("tuner.window: must be an integer (got 8.5)")):
        C.with_overrides(C.config_from_dict(C.paper_case_dict()), {"tuner.window": 8.5})


def test_comparisons_float_and_column():
    lo, hi = 0.3, 0.7
    x = np.array([0.2, 0.3, 0.5, 0.7, 0.8, np.nan])
    assert rules.in_range(x, lo, hi).tolist() == [False, True, True, True, False, False]
    assert rules.in_range(0.7, lo, hi) is True and rules.in_range(0.71, lo, hi) is False
    assert rules.lag_resolved(np.array([1e-4, 2e-4, 3e-4]), 2e-4).tolist() == [False, True, True]
    assert rules.follower_resolved(np.array([9999.0, 10000.0, 10001.0]), 2e-4).tolist() == [True, True, False]
    assert rules.follower_resolved(10000.0, 2e-4) is True
    assert rules.mass_ratio_ok(np.array([1e11, 1e11 + 1e-5 * 1e11]), 100.0).tolist() == [True, False]
    assert rules.ratio_finite(1e308, 1e-10) is False and rules.ratio_finite(2467.42e3, 100.0) is True
    assert rules.rk4_step_ok(np.array([1e4, 1.0443e4, 1.0444e4, np.inf, np.nan]), 2e-4).tolist() == [True, True, False, False, False]
    assert rules.rk4_step_ok(rules.RK4_LIMIT / 2e-4 * 1.001, 2e-4) is False
    assert rules.RK4_LIMIT == C.RK4_REAL_AXIS_LIMIT * C.RK4_SAFETY == 2.785 * 0.75


def test_first_command_period_limits_and_index():
    assert rules.first_command(1.0, 2.0, 0.3, 0.7) == 0.3 and rules.first_command(2.0, 1.0, 0.3, 0.7) == 0.7
    assert rules.first_command(np.array([1.0, 2.0]), np.array([2.0, 1.0]), 0.3, 0.7).tolist() == [0.3, 0.7]
    assert rules.tuner_period(5.0, 2e-4, 10) == 5.0 * 2e-4 * 10
    assert rules.tuner_period(5.0, 2e-4, 1) == 5.0 * 2e-4
    assert rules.actuator_limit(math.inf) == NO_LIMIT and rules.actuator_limit(5.0) == 5.0
    assert rules.actuator_limit(np.array([5.0, np.inf])).tolist() == [5.0, NO_LIMIT]
    assert rules.performance_index(1.0, 4.0) == 0.25 and math.isnan(rules.performance_index(1.0, 0.0))
    out = rules.performance_index(np.array([1.0, 2.0, 3.0]), np.array([4.0, 0.0, 3.0]))
    assert out[0] == 0.25 and math.isnan(out[1]) and out[2] == 1.0


def test_device_laws_float_and_column_are_the_same_numbers():
    cfg = C.config_from_dict(C.paper_case_dict())
    ab = cfg.absorber
    laws = registry.LAWS["sartmd"]
    ends = ab.tunable_range
    d = rules.device_laws(laws, dict(ab.params), ends, "R1")
    assert d.masses == (ab.effective_mass(ends[0]), ab.effective_mass(ends[1]))
    assert d.w2[0] == pytest.approx(ab.natural_frequency(ends[0]) ** 2, rel=1e-14)
    assert rules.laws_finite(d) == (True, True, True) and rules.tunable_tunes(d) is True
    g = np.array([2.0, 4.0, 6.0, 0.0])
    col = rules.device_laws(laws, {**ab.params, "r_g": g}, ends, "R1")
    for i, gi in enumerate(g):
        one = rules.device_laws(laws, {**ab.params, "r_g": float(gi)}, ends, "R1")
        assert [m[i] for m in col.masses] == list(one.masses)
        assert [w[i] for w in col.w2] == list(one.w2)
    assert rules.tunable_tunes(col).tolist() == [True, True, True, False]  # r_g = 0: beta does not tune
    with pytest.raises(C.ConfigError, match="absorber.gear_ratio: must be nonzero"):
        C.with_overrides(cfg, {"absorber.gear_ratio": 0.0})


def test_resource_ratios_closed_form_and_bit_identical_over_columns():
    ok, b, mr, br, er = rules.resource_ratios(2.0, 3.0, 0.0, 10.0)
    assert (ok, b, mr, br) == (True, 3.0, 0.2, 0.3) and er == pytest.approx(0.5, rel=1e-15)  # m_eq = m + b
    assert rules.resource_ratios(2.0, 3.0, 1.0, 10.0)[4] == pytest.approx(0.08, rel=1e-14)  # (m)^2/(m+b)
    assert rules.resource_ratios(2.0, None, None, 4.0) == (True, 0.0, 0.5, 0.0, 0.5)  # no inertance
    assert rules.resource_ratios(2.0, -1.0, 0.0, 4.0)[0] is False  # a mass law below the device's mass
    assert rules.resource_ratios(2.0, -1e-13, 0.0, 4.0)[:2] == (True, 0.0)  # rounding: clipped to 0
    m, b, rho = np.array([2.0, 1.0, 5.0]), np.array([3.0, 0.5, -4.0]), 0.3
    cols = columns.resource_values(m, b, rho, 10.0)
    for i in range(2):
        one = rules.resource_ratios(float(m[i]), float(b[i]), rho, 10.0)
        assert cols[i].tolist() == [float(m[i]), *one[1:]]
    assert np.isnan(cols[2]).all()


def test_the_rules_are_written_once():
    """A source test: config, columns, simulate and batch call the rules; none re-writes them."""
    cols = (ROOT / "columns.py").read_text()
    cfg = (ROOT / "config.py").read_text()
    sim = (ROOT / "runtime" / "simulate.py").read_text()
    batch = (ROOT / "batch.py").read_text()
    sweep = (ROOT / "sweep.py").read_text()
    for src in (cols, cfg, sim, batch, sweep):
        assert "2.0 * zeta * math.sqrt" not in src and "2.0 * z * np.sqrt" not in src
        assert "* dt <= 2.0" not in src and "_MAX_MASS_RATIO" not in src
        assert "get_close_matches" not in src
        assert not re.search(r"if tuner\.kind == .stft. else 1\)", src)
    assert "np.where(np.isfinite(x), x, NO_LIMIT)" not in cols
    assert "f0 if f0 == f0" not in cols and "_ideal_s0" not in cols
    assert "(x > f.lo) if f.lo_open" not in cols and "x == np.floor(x)" not in cols
    assert "math.isnan(x)" not in cfg and "x.is_integer()" not in cfg
    assert "np.where(den != 0.0" not in batch and "SUMMARY_BLOCKS" not in batch
    for name in ("damping_coefficient", "device_laws", "mass_ratio_ok", "in_range", "lag_resolved",
                 "follower_resolved", "rk4_step_ok", "first_command", "within_bounds"):
        assert f"rules.{name}(" in cols, name
    for name in ("damping_coefficient", "device_laws", "mass_ratio_ok", "in_range", "lag_resolved",
                 "follower_resolved", "rk4_step_ok", "within_bounds"):
        assert f"rules.{name}(" in cfg, name
    for name in ("first_command", "tuner_period", "actuator_limit", "performance_index"):
        assert f"rules.{name}(" in sim, name
    assert "rules.performance_index(" in batch and "summary_columns(" in batch
    res = (ROOT / "resources.py").read_text()
    assert "rules.resource_ratios(" in res and "rules.resource_ratios(" in cols
    assert "(1.0 - rho)) ** 2" not in res + cols


def test_one_did_you_mean():
    """schema.did_you_mean is the one hint: config's keys, sections and overrides, the batch's
    axes and the sweep file's keys all give it."""
    from sartmd_sym import batch, sweep
    from sartmd_sym.schema import did_you_mean

    assert did_you_mean("mas", ("mass", "stiffness")) == " (did you mean 'mass'?)"
    assert did_you_mean("primry", ("primary",), quote="[") == " (did you mean [primary]?)"
    assert did_you_mean("zzz", ("mass",)) == "" and did_you_mean("zzz", ("mass",), otherwise=" (x)") == " (x)"
    assert C.did_you_mean is did_you_mean and sweep.did_you_mean is did_you_mean
    with pytest.raises(C.ConfigError, match=r"did you mean 'mass'\?"):
        C.config_from_dict({**C.paper_case_dict(), "primary": {"mas": 1.0}})
    with pytest.raises(C.ConfigError, match=r"did you mean 'absorber.gear_ratio'\?"):
        C.with_overrides(C.config_from_dict(C.paper_case_dict()), {"absorber.gear_rati": 3.0})
    with pytest.raises(C.ConfigError, match=r"did you mean 'absorber.gear_ratio'\?"):
        batch.designs_from_axes({"absorber.gear_rati": [2.0, 3.0]})
    assert sweep._hint("chunk_row", ("chunk_rows", "axes")) == " (did you mean 'chunk_rows'?)"
    assert sweep._hint("zzz", ("chunk_rows", "axes")) == " (expected one of chunk_rows, axes)"
