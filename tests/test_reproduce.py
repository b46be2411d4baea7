"""The paper's case study: the thresholds the reproduction must meet, and what it concludes."""

import json
from pathlib import Path

import pytest

from sartmd_sym.experiments.paper_case import COLUMNS, TABLE3, reproduce


@pytest.fixture(scope="module")
def rep():
    return reproduce(record=False)


def _dev(summary, printed):
    return [abs(summary[c] / p - 1) for c, p in zip(COLUMNS, printed)]


def test_uncontrolled_within_2_percent_of_table3(rep):
    s = rep.results["uncontrolled"].summary()["primary"]
    assert max(_dev(s, TABLE3["uncontrolled"]["primary"])) < 0.02


def test_tmd_absorber_rms_velocity_acceleration_within_3_percent(rep):
    s = rep.results["tmd"].summary()["absorber"]
    devs = _dev(s, TABLE3["tmd"]["absorber"])
    assert max(devs[1:]) < 0.03  # x_rms, v and a columns; x_max is the printed defect
    assert s["x_max_cm"] == pytest.approx(0.64, rel=0.03)  # the dropped digit: 0.064 -> 0.64
    assert s["x_max_cm"] > s["x_rms_cm"] > 0.1 * s["x_max_cm"]


def test_sartmd_inertial_excitation_reproduces_table3(rep):
    name = "sartmd/inertial/excitation"
    s = rep.results[name].summary()
    assert max(_dev(s["primary"], TABLE3["sartmd"]["primary"])) < 0.25
    assert max(_dev(s["absorber"], TABLE3["sartmd"]["absorber"])) < 0.10
    assert rep.verdict()["reproducing"] == [name]


def test_rack_on_primary_does_not_deliver_the_paper_benefit(rep):
    for signal in ("excitation", "primary_displacement", "ideal"):
        d = rep.distance(f"sartmd/rack_on_primary/{signal}")
        assert d["primary"] > 100.0  # % away from Table 3
    assert rep.pis["sartmd/rack_on_primary/excitation"]["d_max"] > rep.pis["tmd"]["d_max"]


def test_primary_displacement_signal_tracks_worse_than_excitation(rep):
    assert (rep.pis["sartmd/inertial/primary_displacement"]["d_rms"]
            > 2 * rep.pis["sartmd/inertial/excitation"]["d_rms"])


def test_json_layout_and_corrections(rep, tmp_path):
    data = json.loads(json.dumps(rep.as_json()))
    assert set(data) >= {"cases", "paper", "corrections"}
    assert set(data["cases"]) == set(rep.results)
    for name, case in data["cases"].items():
        assert set(case["primary"]) == set(COLUMNS) and set(case["absorber"]) == set(COLUMNS)
        if name != "uncontrolled":
            assert set(case["pi"]) == {"d_max", "v_max", "a_max", "d_rms", "v_rms", "a_rms"}
    text = " ".join(data["corrections"])
    assert "1570.8" in text and "R1 = 0.1 m" in text and "dropped digit" in text


FIXTURE = Path(__file__).parent / "fixtures" / "reproduce.json"
#: Cases whose SARTMD is retuned in the loop: the tuning law is the generated closed-form inverse
#: of the derived ω_d(β) (sqrt((4K − 6M1ω² − 4M2ω² − 4M_caseω²))/(2ω√M2|r_g|)); the fixture's was
#: sqrt((K/ω² − a)/b) with a, b read off M̄(β) = a + bβ²: the same function, other roundings.
RETUNED_RTOL = 1e-12


def _numbers(tree, prefix=""):
    if isinstance(tree, dict):
        for k, v in tree.items():
            yield from _numbers(v, f"{prefix}/{k}")
    elif isinstance(tree, list):
        for i, v in enumerate(tree):
            yield from _numbers(v, f"{prefix}[{i}]")
    elif isinstance(tree, float):
        yield prefix, tree


def test_reproduce_json_equals_the_fixture_from_before_the_model_agnostic_runtime(rep):
    """Today's `sartmd reproduce --json` against the one saved before the runtime was rewritten:
    bit-identical where no tuning law runs (uncontrolled, TMD), else within 1e-12 relative."""
    old = dict(_numbers(json.loads(FIXTURE.read_text())))
    new = dict(_numbers(json.loads(json.dumps(rep.as_json()))))
    assert set(old) <= set(new)
    assert all("/actuator/" in key for key in set(new) - set(old))  # the budget is beyond the fixture
    for key, value in old.items():
        if key.startswith(("/cases/uncontrolled", "/cases/tmd", "/paper")):
            assert new[key] == value, key
        else:
            assert new[key] == pytest.approx(value, rel=RETUNED_RTOL, abs=1e-300), key
