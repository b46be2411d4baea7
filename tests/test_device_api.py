"""Devices from their declarations: the derived tuning law, the registry, a runtime without names."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import brentq

from sartmd_sym import generated
from sartmd_sym.generated import registry
from sartmd_sym.schema import REQUIRED, DeviceSpec, Field, Kind, SignalKind

ROOT = Path(__file__).resolve().parents[1]


def _sartmd_params(rng):
    return {"M1": rng.uniform(0.1, 2), "M2": rng.uniform(0.1, 2), "M_case": rng.uniform(0, 1),
            "r_g": rng.choice([-1, 1]) * rng.uniform(1, 5), "K": rng.uniform(1e3, 1e6),
            "R1": 0.1, "C": 1.0}


def test_sartmd_law_is_eq13_for_general_masses(rng):
    law = registry.LAWS["sartmd"]
    for _ in range(50):
        p, beta = _sartmd_params(rng), rng.uniform(0.05, 2.0)
        mbar = p["M_case"] + 1.5 * p["M1"] + p["M2"] + p["M2"] * p["r_g"] ** 2 * beta**2
        assert law["mass"](beta, p) == pytest.approx(mbar, rel=1e-14)
        assert law["natural_frequency"](beta, p) == pytest.approx(math.sqrt(p["K"] / mbar), rel=1e-14)


def test_sartmd_inverse_is_the_root_of_the_law_for_either_sign_of_r_g(rng):
    law = registry.LAWS["sartmd"]
    for _ in range(50):
        p = _sartmd_params(rng)
        w_lo, w_hi = law["natural_frequency"](2.0, p), law["natural_frequency"](0.05, p)
        omega = rng.uniform(w_lo, w_hi)
        ref = brentq(lambda b: law["natural_frequency"](b, p) - omega, 0.05, 2.0, xtol=1e-15, rtol=1e-15)
        assert law["tunable_for_frequency"](omega, p) == pytest.approx(ref, rel=1e-12)


def test_compiled_tuning_law_clips_to_the_range_and_matches_brentq():
    from sartmd_sym.config import config_from_dict, paper_case_dict
    from sartmd_sym.runtime import integrator as core
    from sartmd_sym.runtime.simulate import prepare

    plan = prepare(config_from_dict(paper_case_dict()))
    mid, p, cp = int(plan.cp["model"]), plan.p, plan.cp[()]
    lo, hi = float(cp["s_lo"]), float(cp["s_hi"])
    f_lo, f_hi = (float(cp[k]) / (2 * math.pi) for k in ("w_at_hi", "w_at_lo"))
    assert core.tune_at(mid, 0.5 * f_lo, p, cp) == hi and core.tune_at(mid, 2 * f_hi, p, cp) == lo
    assert core.tune_at(mid, 0.0, p, cp) == hi and core.tune_at(mid, math.nan, p, cp) == hi
    mod = getattr(generated, plan.model)
    for f in np.linspace(f_lo * 1.001, f_hi * 0.999, 17):
        ref = brentq(lambda b: mod.natural_frequency(b, p) - 2 * math.pi * f, lo, hi, xtol=1e-15)
        assert core.tune_at(mid, f, p, cp) == pytest.approx(ref, rel=1e-12)


def test_passive_device_has_no_tunable_and_no_inverse():
    assert registry.DEVICES["tmd"].tunable is None
    assert registry.LAWS["tmd"]["tunable_for_frequency"] is None
    p = {"m": 5.0, "k": 123370.0, "c": 1.0}
    assert registry.LAWS["tmd"]["natural_frequency"](0.0, p) == pytest.approx(math.sqrt(123370.0 / 5.0))
    assert math.isnan(generated.tmd_2dof.tunable_for_frequency(1.0, np.zeros(6), 0.0, 1.0))


def test_registry_roles_match_the_generated_modules():
    for name in generated.MODELS:
        mod, info = getattr(generated, name), registry.MODELS[name]
        assert info["states"] == mod.STATES and info["inputs"] == mod.INPUTS and info["params"] == mod.PARAMS
        for key in ("COORDS", "HOST", "STROKE", "FORCE_INPUT", "TUNABLE", "TUNABLE_INPUT",
                    "TUNABLE_RATE_INPUT", "TUNABLE_ACCEL_INPUT", "TUNABLE_SCALE", "TUNABLE_ACCEL_IN_EOM"):
            assert info[key] == getattr(mod, key), (name, key)
    assert registry.BARE_HOST == "primary_sdof"
    for kind, spec in registry.DEVICES.items():
        assert isinstance(spec, DeviceSpec) and spec.kind == kind
        for coupling in spec.couplings:
            assert registry.MODELS[coupling.model]["DEVICE"] == kind


def test_no_model_name_or_id_in_the_runtime():
    names = set(generated.MODELS) | set(registry.DEVICES)
    for path in (ROOT / "sartmd_sym" / "runtime").glob("*.py"):
        text = path.read_text(encoding="utf-8")
        for name in names:
            assert not re.search(rf"[\"']{re.escape(name)}[\"']", text), (path.name, name)
        assert not re.search(r"MODEL_IDS\[[\"']", text), path.name  # no id looked up by a literal name


def test_kinds_are_enums_named_after_their_toml_strings():
    assert SignalKind.from_toml("excitation") is SignalKind.EXCITATION and SignalKind.EXCITATION.toml == "excitation"
    assert SignalKind.names() == ("primary_displacement", "excitation", "absorber_stroke")
    assert issubclass(SignalKind, Kind)


def test_field_declaration_checks_itself():
    with pytest.raises(ValueError, match="type"):
        Field("a", "b", "complex", "-", "doc")
    with pytest.raises(ValueError, match="lo > hi"):
        Field("a", "b", "float", "-", "doc", lo=2.0, hi=1.0)
    f = Field("a", "b", "float", "kg", "doc", lo=0.0, lo_open=True, default=REQUIRED)
    assert f.required and f.bounds_text() == "> 0" and f.dotted == "a.b"
