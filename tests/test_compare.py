"""`sartmd compare` at equal mass and equal inertance, both references, passive twins,
ensembles — checked against an independent DOP853 of typed matrices and closed forms."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from sartmd_sym.cli import main
from sartmd_sym.config import (ConfigError, config_from_dict, config_to_dict, load_config, paper_case_dict,
                               with_overrides)
from sartmd_sym.features import compare as cmp
from sartmd_sym.features import ensemble
from sartmd_sym.resources import equivalent_tmd_mass, resources

PAPER = "sartmd_sym/experiments/paper_case.toml"


@pytest.fixture(scope="module")
def paper_rows(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp") / "rows.json"
    assert main(["compare", PAPER, "--json", str(out)]) == 0
    return {r["label"]: r for r in json.loads(out.read_text())}


def test_every_row_spends_the_same_mass_and_inertance(paper_rows):
    built = [r for r in paper_rows.values() if r["status"] != "not built"]
    assert {r["label"] for r in built} >= {"tmd", "tmdi/ground", "tmdi/host", "vs_tmd", "sartmd/ground", "sartmd/host"}
    assert all(r["mass"] == 1.54 for r in paper_rows.values())
    b = 1.54 * (0.5 * 0.5 + 0.5 * 16 * 0.25)  # M1/2 + M2 r_g² β² at β_nominal = 0.5: 2.25 M
    for r in built:
        inerter_like = r["device"] in ("tmdi", "sartmd")
        assert r["inertance"] == pytest.approx(b if inerter_like else 0.0, rel=1e-12)
        assert r["mass_ratio"] == pytest.approx(0.0154, rel=1e-12)
        assert r["inertance_ratio"] == pytest.approx(r["inertance"] / 100.0, rel=1e-12)
    # the equivalent TMD's mass: m + b to the ground, m²/(m + b) to the host
    for dev in ("tmdi", "sartmd"):
        assert paper_rows[f"{dev}/ground"]["effective_mass_ratio"] == pytest.approx((1.54 + b) / 100, rel=1e-9)
        assert paper_rows[f"{dev}/host"]["effective_mass_ratio"] == pytest.approx(1.54**2 / (1.54 + b) / 100, rel=1e-9)
    assert paper_rows["sartmd/host"]["reference"] == "host" and paper_rows["tmd"]["reference"] is None


def test_semi_active_rows_carry_their_passive_twin(paper_rows):
    for label in ("vs_tmd", "sartmd/ground", "sartmd/host"):
        r = paper_rows[label]
        t = r["passive_twin"]
        assert r["semi_active_gain"] == pytest.approx(1 - r["pi"]["d_max"] / t["pi"]["d_max"], rel=1e-12)
        lo, hi = {"vs_tmd": ("stiffness_min", "stiffness_max")}.get(label.split("/")[0], ("beta_min", "beta_max"))
        assert r["absorber"][lo] <= t["frozen"] <= r["absorber"][hi]
        # the twin is the same device: same stiffness and range, only frozen and damped
        same = {k: v for k, v in r["absorber"].items() if k not in ("damping",)}
        assert {k: t["absorber"][k] for k in same} == same
    # the vs_tmd frozen at its best stiffness is the TMD at its optimum (same mass, same objective)
    assert paper_rows["vs_tmd"]["passive_twin"]["pi"]["d_max"] == pytest.approx(paper_rows["tmd"]["pi"]["d_max"], rel=2e-3)
    # semi-activity buys a few per cent here, not the 21 % unequal resources suggested
    assert 0 < paper_rows["sartmd/ground"]["semi_active_gain"] < 0.15


def test_semi_active_damping_is_its_own_optimum_at_the_tuning_point(paper_rows):
    """c = 2 ζ* m_d(s_t) ω_d(s_t), ζ* the passive optimum of the device frozen at the tuning point,
    s_t the value tuned to the forcing frequency (25 Hz): for the vs_tmd k_t = m ω², c = 2 ζ* m ω."""
    r = paper_rows["vs_tmd"]
    w = 2 * math.pi * 25.0
    assert r["tuning_point"]["value"] == pytest.approx(1.54 * w**2, rel=1e-9)
    assert r["absorber"]["damping"] == pytest.approx(2 * r["damping_ratio"] * 1.54 * w, rel=1e-9)
    # ζ* is the Den Hartog-like optimum for μ = 0.0154, not the middle of the range
    assert 0.07 < r["damping_ratio"] < 0.09


def _startup_force(t):
    """The paper's machine start-up (Table 2), typed independently: m r ω² sin φ."""
    m, r, rate, f_max, t_acc = 0.1, 0.2, 12.5, 25.0, 2.0
    if t < t_acc:
        f, phi = rate * t, math.pi * rate * t * t
    else:
        f, phi = f_max, math.pi * rate * t_acc**2 + 2 * math.pi * f_max * (t - t_acc)
    return m * r * (2 * math.pi * f) ** 2 * math.sin(phi)


def _peak_host(M, C, K, t):
    n = M.shape[0]
    Minv = np.linalg.inv(M)

    def f(tt, z):
        load = np.zeros(n)
        load[0] = _startup_force(tt)
        return np.concatenate([z[n:], Minv @ (load - C @ z[n:] - K @ z[:n])])

    sol = solve_ivp(f, (0.0, t[-1]), np.zeros(2 * n), method="DOP853", t_eval=t, rtol=1e-11, atol=1e-15,
                    max_step=2e-3)
    return np.max(np.abs(sol.y[0]))


def _typed(m, b, rho, k, c):
    """Host (100 kg, 2467.42 kN/m, ζ 5 %) and a mass m with inertance b whose far terminal moves
    ρ times the host, in (x, u): T = ½ M_p ẋ² + ½ m (ẋ + u̇)² + ½ b ((1 − ρ) ẋ + u̇)²."""
    Mp, Kp = 100.0, 2467.42e3
    Cp = 2 * 0.05 * math.sqrt(Kp * Mp)
    r = 1.0 - rho
    M = np.array([[Mp + m + b * r * r, m + b * r], [m + b * r, m + b]])
    return M, np.diag([Cp, c]), np.diag([Kp, k])


@pytest.mark.parametrize("label, which", [("tmdi/ground", "row"), ("tmdi/host", "row"), ("tmd", "row"),
                                          ("sartmd/ground", "twin"), ("sartmd/host", "twin")])
def test_rows_agree_with_dop853_of_typed_matrices(paper_rows, label, which):
    r = paper_rows[label]
    ab = r["absorber"] if which == "row" else r["passive_twin"]["absorber"]
    pi = r["pi"]["d_max"] if which == "row" else r["passive_twin"]["pi"]["d_max"]
    m = 1.54
    if r["device"] == "sartmd":
        beta = r["passive_twin"]["frozen"]
        b = ab["mass"] / 2 * (0.5 + ab["gear_ratio"] ** 2 * beta**2)  # M1/2 + M2 r_g² β²
    else:
        b = ab.get("inertance", 0.0)
    rho = {"ground": 0.0, "host": 1.0, None: 0.0}[r["reference"]]
    t = np.arange(0.0, 4.0 + 1e-12, 2e-4)
    bare = _peak_host(np.array([[100.0]]), np.array([[2 * 0.05 * math.sqrt(2467.42e3 * 100)]]),
                      np.array([[2467.42e3]]), t)
    ours = _peak_host(*_typed(m, b, rho, ab["stiffness"], ab["damping"]), t) / bare
    assert pi == pytest.approx(ours, rel=2e-4)


def test_the_equivalent_tmd_mass_is_the_typed_models_tuning():
    """(m + b(1 − ρ))²/(m + b): the absorber mode of the typed model on a rigid host reduced to a
    TMD — checked on the stroke's natural frequency seen from a blocked host and its coupling."""
    for m, b, rho in ((1.5, 3.5, 0.0), (1.5, 3.5, 1.0), (100.0, 225.0, 0.6)):
        M, _, _ = _typed(m, b, rho, 1.0, 0.0)
        Mdev = M - np.diag([100.0, 0.0])
        # the TMD form: [[M_a + m_e, m_e], [m_e, m_e]] after scaling the stroke by α = B/D
        B, D = Mdev[0, 1], Mdev[1, 1]
        assert equivalent_tmd_mass(m, b, rho) == pytest.approx(B * B / D, rel=1e-14)
    assert equivalent_tmd_mass(2.0, 3.0, 0.0) == 5.0
    assert equivalent_tmd_mass(2.0, 3.0, 1.0) == pytest.approx(0.8)


def test_resources_of_the_paper_case():
    cfg = load_config(PAPER)
    res = resources(cfg)
    assert (res.mass, res.reference) == (1.54, "ground")
    assert res.inertance == pytest.approx(2.25 * 1.54, rel=1e-12)
    assert res.effective_mass_ratio == pytest.approx(3.25 * 1.54 / 100, rel=1e-12)
    host = resources(with_overrides(cfg, {"absorber.reference": "host"}))
    assert host.effective_mass_ratio == pytest.approx(1.54 / 3.25 / 100, rel=1e-12)


def test_an_inertance_changes_the_sartmd_gear_not_its_mass_or_tuning():
    cfg = load_config(PAPER)
    ab = cmp._sartmd_at(config_to_dict(cfg)["absorber"], cfg, 1.54, 2.0)
    new = with_overrides(cfg, {"absorber": {**ab, "reference": "ground"}})
    assert resources(new).inertance == pytest.approx(2.0, rel=1e-10)
    assert resources(new).mass == 1.54
    assert new.absorber.natural_frequency(0.5) == pytest.approx(cfg.absorber.natural_frequency(0.5), rel=1e-10)
    with pytest.raises(ConfigError, match="--inertance"):
        cmp._sartmd_at(config_to_dict(cfg)["absorber"], cfg, 1.54, 0.1)  # below the gear's own M1/2


@pytest.mark.parametrize("argv, field", [
    (["--inertance", "-1"], "--inertance"), (["--inertance", "nan"], "--inertance"),
    (["--mass", "0"], "--mass"), (["--realisations", "0"], "--realisations"),
    (["--inertance", "0.1"], "--inertance"),
])
def test_bad_options_exit_2_naming_them(capsys, argv, field):
    assert main(["compare", PAPER, *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


def _frame_doc(excitation, floor=3):
    return {"structure": {"kind": "shear_frame", "masses": [2000.0] * 3, "stiffnesses": [4.0e6] * 3,
                          "damping_ratios": [0.02, 0.02]},
            "absorber": {"kind": "tmdi", "mass": 60.0, "inertance": 60.0, "stiffness": 1e5, "damping_ratio": 0.1,
                         "reference": "host", "floor": floor},
            "excitation": excitation, "simulation": {"t_end": 3.0, "dt": 0.005}}


KT = {"kind": "kanai_tajimi", "omega_g": 15.6, "zeta_g": 0.6, "s0": 0.01, "seed": 5,
      "envelope": "jennings", "t1": 0.5, "t2": 2.0, "decay": 0.5}


def test_on_a_frame_ground_is_flagged_and_the_floor_below_is_compared():
    cfg = config_from_dict(_frame_doc(KT))
    rows = {r["label"]: r for r in cmp.compare(cfg, realisations=3)}
    assert rows["tmdi/ground"]["status"] == cmp.NEEDS_FIXED_REFERENCE and "floor 3" in rows["tmdi/ground"]["reason"]
    assert rows["tmdi/host"]["status"] == "ok" and rows["tmdi/floor:2"]["status"] == "ok"
    # ρ from the first mode: between the host's and the ground's equivalent masses
    eq = [rows[f"tmdi/{r}"]["effective_mass_ratio"] for r in ("host", "floor:2", "ground")]
    assert eq[0] < eq[1] < eq[2]
    # the ensemble: spreads over 3 seeds, each member its own uncontrolled run
    spread = rows["tmd"]["pi"]["d_max"]
    assert spread["n"] == 3 and rows["tmd"]["realisations"] == 3
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    tmd = rows["tmd"]["absorber"]
    one = []
    for seed in (5, 6, 7):
        member = with_overrides(cfg, {"absorber": tmd, "excitation.seed": seed})
        one.append(performance_indices(simulate(member, record=False),
                                       simulate(uncontrolled(member), record=False))["d_max"])
    assert spread == ensemble.spread(one)


def test_spread_and_members():
    s = ensemble.spread([0.9, 1.1, 1.0, 0.8])
    assert s["mean"] == pytest.approx(0.95) and s["n"] == 4 and s["above_1"] == 1
    assert s["std"] == pytest.approx(np.std([0.9, 1.1, 1.0, 0.8], ddof=1))
    assert (s["p16"], s["p84"]) == tuple(np.percentile([0.9, 1.1, 1.0, 0.8], [16, 84]))
    with pytest.raises(ValueError):
        ensemble.spread([1.0, math.nan])
    cfg = config_from_dict(_frame_doc(KT))
    assert [m.excitation.seed for m in ensemble.members(cfg, 4)] == [5, 6, 7, 8]
    det = config_from_dict(paper_case_dict())
    assert ensemble.members(det, 4) == [det]


def test_an_ensemble_of_records_runs_every_record(tmp_path):
    from sartmd_sym.experiments.buildings import write_synthetic_at2

    files = [str(write_synthetic_at2(tmp_path / f"r{i}.at2", 3.0, seed=s)) for i, s in enumerate((11, 12))]
    doc = _frame_doc({"kind": "base_record", "files": files})
    rows = {r["label"]: r for r in cmp.compare(config_from_dict(doc))}
    tmd = rows["tmd"]
    assert tmd["realisations"] == 2 and tmd["pi"]["d_max"]["n"] == 2
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    one = []
    for f in files:
        member = config_from_dict({**doc, "absorber": tmd["absorber"], "excitation": {"kind": "base_record", "file": f}})
        one.append(performance_indices(simulate(member, record=False),
                                       simulate(uncontrolled(member), record=False))["d_max"])
    assert tmd["pi"]["d_max"] == ensemble.spread(one)
