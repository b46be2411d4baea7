"""The TMDI and variable-stiffness TMD (energies only), optimal tuning, comparison.

Closed forms checked (never hard-coded results):

- a grounded inerter under a force on the host is a TMD of mass m + b;
- an inerter between mass and host is a TMD of mass m²/(m + b), stiffness and damping scaled by
  (m/(m + b))², plus a rigid mass m b/(m + b) on the host;
- Den Hartog's fixed points of an undamped primary: at f = 1/(1+μ), |K_p H_x| at
  g² = (1 ∓ √(μ/(2+μ)))/(1+μ) is √(1 + 2/μ) whatever the absorber damping;
- the H∞ optimum: f = 1/(1+μ) (Den Hartog) and the exact ζ of Nishihara & Asami (2002),
  ζ = ¼ √((8 + 9μ − 4√(4+3μ))/(1+μ)) (Den Hartog's ζ = √(3μ/(8(1+μ)³)) is its approximation);
- the H2 optimum under force on an undamped primary, f = √(1+μ/2)/(1+μ),
  ζ = √(μ(1+3μ/4)/(4(1+μ)(1+μ/2)));
- under the ground's acceleration (``--excitation base``, x relative to the ground), Warburton's
  (1982) optima for an undamped primary: H2 f = √(1−μ/2)/(1+μ), ζ = √(μ(1−μ/4)/(4(1+μ)(1−μ/2)))
  (exact); H∞ from the fixed points f = √(1−μ/2)/(1+μ), ζ ≈ √(3μ/(8(1+μ)(1−μ/2))), peak no lower
  than (1+μ)√(2/μ); the base receptance against independently typed matrices;
- the power balance with k_v(t) moving.
"""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from sartmd_sym import generated
from sartmd_sym.cli import main
from sartmd_sym.config import ConfigError, config_from_dict, paper_case_dict
from sartmd_sym.features import optimize as opt
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime import linear
from sartmd_sym.runtime.simulate import input_vector, prepare, run_plan, simulate
from helpers import assert_config_error

BASE = {"primary": {"mass": 100.0, "stiffness": 4.0e6, "damping_ratio": 0.02},
        "excitation": {"kind": "harmonic", "amplitude": 10.0, "frequency": 30.0},
        "simulation": {"t_end": 1.0, "dt": 1e-4}}
M, B, K, C = 4.0, 2.0, 1.4e5, 30.0
FREQS = np.linspace(0.5, 80.0, 700)


def cfg_of(absorber, primary=None, **sections):
    d = {**BASE, "absorber": absorber, **sections}
    if primary is not None:
        d["primary"] = primary
    return config_from_dict(d)


def tmd(m, k, c, primary=None):
    return cfg_of({"kind": "tmd", "mass": m, "stiffness": k, "damping": c}, primary)


def tmdi(reference, **kw):
    ab = {"kind": "tmdi", "mass": M, "stiffness": K, "damping": C, "inertance": B, "reference": reference}
    return cfg_of({**ab, **kw})


def h_x(cfg, freqs=FREQS, s=None):
    return linear.frf(linear.state_space(cfg, s), freqs)["x"]


# --------------------------------------------------------------------------- TMDI closed forms

def test_grounded_inerter_is_a_tmd_of_mass_m_plus_b():
    got, want = h_x(tmdi("ground")), h_x(tmd(M + B, K, C))
    assert np.max(np.abs(got / want - 1.0)) < 1e-10


def test_inerter_to_the_host_is_a_reduced_tmd_plus_a_rigid_mass():
    r = M / (M + B)
    c_p = cfg_of({"kind": "none"}).primary.c
    primary = {"mass": BASE["primary"]["mass"] + M * B / (M + B), "stiffness": BASE["primary"]["stiffness"],
               "damping": c_p}
    got, want = h_x(tmdi("host")), h_x(tmd(M * r, K * r**2, C * r**2, primary))
    assert np.max(np.abs(got / want - 1.0)) < 1e-10


def test_tmdi_damping_ratio_uses_its_own_inertia_and_the_tuning_law():
    cfg = tmdi("host", damping=None, damping_ratio=0.1)
    assert cfg.absorber.c == pytest.approx(2 * 0.1 * math.sqrt(K * (M + B)), rel=1e-14)
    assert cfg.absorber.natural_frequency(0.0) == pytest.approx(math.sqrt(K / (M + B)), rel=1e-14)
    assert cfg.absorber.coupling == "host" and cfg.absorber.model == "tmdi_2dof_host"


def test_tmdi_runs_through_simulate_and_matches_the_equivalent_tmd():
    a = simulate(tmdi("ground"), record=False)
    b = simulate(tmd(M + B, K, C), record=False)
    assert max(abs(a.stats[k] / b.stats[k] - 1.0) for k in b.stats) < 1e-9


# --------------------------------------------------------------------------- variable-stiffness TMD

VS = {"kind": "vs_tmd", "mass": M, "stiffness_min": 1.0e5, "stiffness_max": 2.0e5, "damping_ratio": 0.1}
ACT = {"time_constant": 0.01}


def test_vs_tmd_damping_ratio_at_mid_range_stiffness():
    cfg = cfg_of(VS, tuner={"kind": "ideal"}, actuator=ACT)
    assert cfg.absorber.c == pytest.approx(2 * 0.1 * math.sqrt(1.5e5 * M), rel=1e-14)


def test_vs_tmd_ideal_tuner_follows_the_derived_law_and_fixed_is_the_tmd():
    f = BASE["excitation"]["frequency"]
    ideal = simulate(cfg_of(VS, tuner={"kind": "ideal"}, actuator=ACT), record=True)
    assert ideal.final_state[-1] == pytest.approx(M * (2 * math.pi * f) ** 2, rel=1e-6)
    assert ideal.history["k_v"][-1] == pytest.approx(ideal.final_state[-1], rel=1e-9)
    k_star = 1.3e5
    vs = cfg_of(VS, tuner={"kind": "fixed", "value": k_star}, actuator=ACT)
    fixed = simulate(vs, record=False)
    ref = simulate(tmd(M, k_star, vs.absorber.c), record=False)
    assert max(abs(fixed.stats[k] / ref.stats[k] - 1.0) for k in ref.stats) < 1e-12
    assert [m.frequency_hz for m in linear.modes(linear.state_space(vs, k_star))] == pytest.approx(
        [m.frequency_hz for m in linear.modes(linear.state_space(tmd(M, k_star, vs.absorber.c)))], rel=1e-10)


def test_vs_tmd_stft_tuner_settles_near_the_law():
    stft = {"kind": "stft", "signal": "primary_displacement", "sample_rate": 1000.0, "window": 256, "hop": 32}
    res = simulate(cfg_of(VS, tuner=stft, actuator=ACT, simulation={"t_end": 2.0, "dt": 1e-4}), record=False)
    assert res.final_state[-1] == pytest.approx(M * (2 * math.pi * 30.0) ** 2, rel=0.02)


def test_power_balance_closes_with_k_moving():
    """E(t) − E(0) − ∫(P_ext + P_diss + P_act) dt along an ideal-tuner run whose k_v sweeps the
    range on the paper's start-up: residual within the trapezoid bound, P_act needed."""
    d = paper_case_dict()
    d["absorber"] = {**VS, "mass": 1.54, "stiffness_min": 1.54 * (2 * math.pi * 8) ** 2,
                     "stiffness_max": 1.54 * (2 * math.pi * 40) ** 2}
    d["tuner"], d["actuator"] = {"kind": "ideal"}, {"time_constant": 0.02}
    dt = 2e-4
    d["simulation"] = {"t_end": 2.5, "dt": dt}
    cfg = config_from_dict(d)
    plan = prepare(cfg)
    h = run_plan(plan).history
    mod = getattr(generated, plan.model)
    p, cp = plan.p, plan.cp
    X = np.column_stack([h["x"], h["u"], h["x_dot"], h["u_dot"]])
    t, kv, force, omega_p = h["t"], h["k_v"], h["P"], h["omega_target"]
    model_id = int(cp["model"])
    cmd = np.array([float(cp["s0"]) if w != w else core.tune_at(model_id, w / (2 * math.pi), p, cp[()])
                    for w in omega_p])
    tau = cfg.actuator.time_constant
    right = (cmd - kv) / tau
    left = (cmd[:-1] - kv[1:]) / tau
    n = len(t)
    E, Pc, Pr, Pl = np.empty(n), np.empty(n), np.empty(n), np.full(n, np.nan)
    for k in range(n):
        u = input_vector(mod, P=force[k], k_v=kv[k], k_v_dot=right[k])
        E[k] = mod.kinetic_energy(t[k], X[k], u, p) + mod.potential_energy(t[k], X[k], u, p)
        Pc[k] = mod.power_external(t[k], X[k], u, p) + mod.power_dissipation(t[k], X[k], u, p)
        Pr[k] = mod.power_actuator(t[k], X[k], u, p)
        if k:
            u[2] = left[k - 1]
            Pl[k] = mod.power_actuator(t[k], X[k], u, p)
    work = np.concatenate([[0.0], np.cumsum(0.5 * dt * (Pc[:-1] + Pr[:-1] + Pc[1:] + Pl[1:]))])
    no_act = np.concatenate([[0.0], np.cumsum(0.5 * dt * (Pc[:-1] + Pc[1:]))])
    P = Pc + Pr
    bound = dt / 12.0 * np.sum(np.abs(P[2:] - 2 * P[1:-1] + P[:-2]))
    resid = np.max(np.abs(E - E[0] - work))
    assert np.ptp(kv) > 5 * d["absorber"]["stiffness_min"]  # k_v really moves (8 Hz to ~25 Hz)
    assert resid <= bound and resid <= 1e-4 * np.max(E)
    # leaving P_act = ½ k̇_v u² out breaks the balance well beyond the quadrature error
    assert np.max(np.abs(E - E[0] - no_act)) > max(10 * resid, 2 * bound), (resid, bound)


# --------------------------------------------------------------------------- Den Hartog, optima

MU = 0.05
UNDAMPED = {"mass": 100.0, "stiffness": 4.0e6, "damping_ratio": 0.0}


def _tmd_mu(mu=MU, zeta=0.1, f=1.0):
    m = mu * UNDAMPED["mass"]
    w1 = math.sqrt(UNDAMPED["stiffness"] / UNDAMPED["mass"])
    return cfg_of({"kind": "tmd", "mass": m, "stiffness": m * (f * w1) ** 2, "damping_ratio": zeta}, UNDAMPED)


def test_den_hartog_fixed_points_of_an_undamped_primary():
    f = 1.0 / (1.0 + MU)
    w1 = math.sqrt(UNDAMPED["stiffness"] / UNDAMPED["mass"])
    root = math.sqrt(MU / (2.0 + MU))
    g = np.sqrt(np.array([(1 - root), (1 + root)]) / (1 + MU))
    freqs = g * w1 / (2 * math.pi)
    heights = [np.abs(h_x(_tmd_mu(zeta=z, f=f), freqs)) * UNDAMPED["stiffness"] for z in (0.02, 0.1, 0.4)]
    for hgt in heights:
        assert hgt == pytest.approx([math.sqrt(1 + 2 / MU)] * 2, rel=1e-9)


def test_hinf_optimum_den_hartog_and_the_fixed_point_bound():
    best = opt.optimize(_tmd_mu(), "hinf")
    assert best.mass_ratio == pytest.approx(MU, rel=1e-14)
    assert f"{best.frequency_ratio:.3g}" == f"{1 / (1 + MU):.3g}"
    exact = 0.25 * math.sqrt((8 + 9 * MU - 4 * math.sqrt(4 + 3 * MU)) / (1 + MU))
    assert f"{best.damping_ratio:.3g}" == f"{exact:.3g}"
    assert best.value >= math.sqrt(1 + 2 / MU)
    # Den Hartog's (f, zeta) is near-optimal and no better than the optimum found
    dh = opt.objective_value(_tmd_mu(), 1 / (1 + MU), math.sqrt(3 * MU / (8 * (1 + MU) ** 3)), "hinf")
    assert best.value <= dh <= 1.01 * best.value


def test_h2_optimum_under_force_matches_the_closed_form():
    best = opt.optimize(_tmd_mu(), "h2")
    assert best.frequency_ratio == pytest.approx(math.sqrt(1 + MU / 2) / (1 + MU), rel=1e-5)
    assert best.damping_ratio == pytest.approx(math.sqrt(MU * (1 + 3 * MU / 4) / (4 * (1 + MU) * (1 + MU / 2))), rel=1e-5)


def test_grounded_tmdi_optimum_is_the_tmd_optimum_at_m_plus_b():
    m = 0.03 * UNDAMPED["mass"]
    cfg = cfg_of({"kind": "tmdi", "mass": m, "inertance": m, "stiffness": 1e5, "damping_ratio": 0.1,
                  "reference": "ground"}, UNDAMPED)
    best = opt.optimize(cfg, "h2")
    mu = 2 * 0.03
    assert best.inertia_ratio == pytest.approx(mu, rel=1e-14)  # m_d = m + b: the ratio f and zeta use
    # what it spends, kept apart: 3 % of mass and 3 % of inertance, a TMD of m + b to the ground
    assert (best.mass, best.inertance, best.reference) == (pytest.approx(m), pytest.approx(m), "ground")
    assert best.mass_ratio == pytest.approx(0.03, rel=1e-14)
    assert best.inertance_ratio == pytest.approx(0.03, rel=1e-14)
    assert best.effective_mass_ratio == pytest.approx(mu, rel=1e-14)
    assert best.frequency_ratio == pytest.approx(math.sqrt(1 + mu / 2) / (1 + mu), rel=1e-5)


def test_frozen_sartmd_and_vs_tmd_optimise():
    sart = config_from_dict(paper_case_dict())
    best = opt.optimize(sart, "h2")
    mbar = sart.absorber.effective_mass(linear.default_tunable(sart))
    assert best.inertia_ratio == pytest.approx(mbar / sart.primary.mass, rel=1e-14)
    assert best.mass_ratio == pytest.approx(sart.absorber.mass / sart.primary.mass, rel=1e-14)  # physical
    assert best.inertance == pytest.approx(mbar - sart.absorber.mass, rel=1e-14)
    assert best.reference == "ground" and best.effective_mass_ratio == pytest.approx(best.inertia_ratio, rel=1e-14)
    assert best.value > 0 and 0.5 < best.frequency_ratio < 1.5
    vs = cfg_of(VS, UNDAMPED, tuner={"kind": "fixed", "value": 1.5e5}, actuator=ACT)
    b2 = opt.optimize(vs, "h2")
    mu = M / UNDAMPED["mass"]
    assert b2.frequency_ratio == pytest.approx(math.sqrt(1 + mu / 2) / (1 + mu), rel=1e-5)
    assert b2.tunable_value == pytest.approx(M * (b2.frequency_ratio * 200.0) ** 2, rel=1e-9)


def test_base_receptance_of_a_tmd_matches_typed_matrices():
    """x per ẍ_g: (−ω² M + iω C + K) q = −M r ẍ_g in (x, u), box at x_g + x + u, so r = (1, 0)
    on the absolute-velocity mass matrix M = [[M_p + m, m], [m, m]]."""
    mp, kp, cp = 100.0, 4.0e6, 2.0 * 0.02 * math.sqrt(4.0e6 * 100.0)
    cfg = tmd(M, K, C)
    Mm = np.array([[mp + M, M], [M, M]])
    Cm = np.array([[cp, 0.0], [0.0, C]])
    Km = np.array([[kp, 0.0], [0.0, K]])
    load = -Mm @ np.array([1.0, 0.0])
    w = 2 * np.pi * FREQS
    want = np.array([np.linalg.solve(-wi**2 * Mm + 1j * wi * Cm + Km, load)[0] for wi in w])
    ss = linear.state_space(cfg, input="base")
    assert ss.input == "base"
    assert np.max(np.abs(linear.frf(ss, FREQS)["x"] - want)) <= 1e-10 * np.max(np.abs(want))
    with pytest.raises(ValueError, match="input"):
        linear.state_space(cfg, input="wind")


def test_base_optima_match_warburton():
    mu = MU
    f_w = math.sqrt(1 - mu / 2) / (1 + mu)
    h2 = opt.optimize(_tmd_mu(), "h2", "base")
    assert h2.excitation == "base"
    assert h2.frequency_ratio == pytest.approx(f_w, rel=1e-5)
    assert h2.damping_ratio == pytest.approx(math.sqrt(mu * (1 - mu / 4) / (4 * (1 + mu) * (1 - mu / 2))), rel=1e-5)
    hinf = opt.optimize(_tmd_mu(), "hinf", "base")
    assert f"{hinf.frequency_ratio:.3g}" == f"{f_w:.3g}"
    assert f"{hinf.damping_ratio:.3g}" == f"{math.sqrt(3 * mu / (8 * (1 + mu) * (1 - mu / 2))):.3g}"
    assert hinf.value >= (1 + mu) * math.sqrt(2 / mu)
    assert hinf.value <= 1.01 * (1 + mu) * math.sqrt(2 / mu)
    # the force optimum is another design: base and force optima differ by more than the tolerance
    assert abs(opt.optimize(_tmd_mu(), "h2").frequency_ratio - f_w) > 1e-2


@pytest.mark.parametrize("kind, objective, excitation", [
    ("harmonic", "hinf", "force"), ("machine_startup", "hinf", "force"), ("base_harmonic", "hinf", "base"),
    ("kanai_tajimi", "h2", "base"),
])
def test_compare_optimises_as_the_excitation_suggests(kind, objective, excitation):
    from sartmd_sym.features.compare import passive_objective
    from sartmd_sym.excitations import KINDS

    import dataclasses

    cfg = tmd(M, K, C)
    cfg = dataclasses.replace(cfg, excitation=dataclasses.replace(cfg.excitation, kind=kind))
    assert KINDS.from_toml(kind).is_base == (excitation == "base")
    assert passive_objective(cfg) == (objective, excitation)
    assert passive_objective(cfg, "h2") == ("h2", excitation)


# --------------------------------------------------------------------------- CLI

def _toml(tmp_path, absorber_lines):
    path = tmp_path / "c.toml"
    path.write_text("[primary]\nmass = 100.0\nstiffness = 4.0e6\ndamping_ratio = 0.0\n[absorber]\n"
                    + absorber_lines + "\n[excitation]\nkind = \"harmonic\"\namplitude = 10.0\nfrequency = 30.0\n"
                    "[simulation]\nt_end = 0.5\ndt = 1e-4\n", encoding="utf-8")
    return path


TMD_LINES = 'kind = "tmd"\nmass = 5.0\nstiffness = 1.4e5\ndamping_ratio = 0.1'


def test_cli_optimize_writes_the_json(tmp_path, capsys):
    out = tmp_path / "o.json"
    assert main(["optimize", str(_toml(tmp_path, TMD_LINES)), "--objective", "h2", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    assert {"device", "objective", "excitation", "mass_ratio", "frequency_ratio", "damping_ratio", "value"} <= set(data)
    assert data["frequency_ratio"] == pytest.approx(math.sqrt(1 + MU / 2) / (1 + MU), rel=1e-5)


@pytest.mark.parametrize("reference, rho", [("ground", 0.0), ("host", 1.0)])
def test_cli_optimize_keeps_mass_and_inertance_apart(tmp_path, capsys, reference, rho):
    """The optimum of a TMDI reports its mass and inertance apart (kg, and over M_p), its
    reference, the equivalent TMD's mass ratio, and the inertia ratio m_d/M_p = (m + b)/M_p its
    frequency and damping ratios are defined with; all equal `resources` at the optimum."""
    from sartmd_sym.config import load_config
    from sartmd_sym.resources import resources

    m, b = 3.0, 2.0
    path = _toml(tmp_path, f'kind = "tmdi"\nmass = {m}\ninertance = {b}\nreference = "{reference}"\n'
                           'stiffness = 1.4e5\ndamping_ratio = 0.1')
    out = tmp_path / "o.json"
    assert main(["optimize", str(path), "--objective", "hinf", "--json", str(out)]) == 0
    data = json.loads(out.read_text())
    r = resources(load_config(path)).as_json()
    for key in ("mass", "inertance", "reference", "mass_ratio", "inertance_ratio", "effective_mass_ratio"):
        assert data[key] == r[key], key
    assert (data["mass"], data["inertance"], data["reference"]) == (m, b, reference)
    assert data["mass_ratio"] == pytest.approx(m / 100.0, rel=1e-14)
    assert data["inertance_ratio"] == pytest.approx(b / 100.0, rel=1e-14)
    assert data["effective_mass_ratio"] == pytest.approx((m + b * (1 - rho)) ** 2 / (m + b) / 100.0, rel=1e-14)
    assert data["inertia_ratio"] == pytest.approx((m + b) / 100.0, rel=1e-14)
    assert "mass_ratio = m/M_p" in data["conventions"] and "inertia_ratio = m_d/M_p" in data["conventions"]
    assert "effective_mass_ratio" in capsys.readouterr().out


def test_cli_optimize_tmdi_without_reference_is_exit_2(tmp_path, capsys):
    path = _toml(tmp_path, 'kind = "tmdi"\nmass = 3.0\ninertance = 2.0\nstiffness = 1.4e5\ndamping_ratio = 0.1')
    assert main(["optimize", str(path), "--objective", "hinf"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "absorber.reference" in err[0]


def test_cli_compare_reports_every_device(tmp_path, capsys):
    out = tmp_path / "c.json"
    assert main(["compare", str(_toml(tmp_path, TMD_LINES)), "--json", str(out)]) == 0
    rows = {r["label"]: r for r in json.loads(out.read_text())}
    assert {r["device"] for r in rows.values()} == set(generated.registry.DEVICES)
    assert rows["sartmd"]["status"] == "not built" and rows["sartmd"]["reason"]
    for kind in ("tmd", "tmdi/ground", "tmdi/host", "vs_tmd"):
        assert rows[kind]["status"] == "ok" and 0 < rows[kind]["pi"]["d_max"] < 1
    # a TMD configured: the inerter-like rivals get an inertance equal to its mass
    assert rows["tmdi/host"]["inertance"] == rows["tmdi/host"]["mass"] == 5.0


def test_cli_compare_under_kanai_tajimi_uses_the_base_h2_optima(tmp_path, capsys):
    path = tmp_path / "kt.toml"
    text = _toml(tmp_path, TMD_LINES).read_text().split("[excitation]")[0]
    path.write_text(text + '[excitation]\nkind = "kanai_tajimi"\nomega_g = 180.0\nzeta_g = 0.6\ns0 = 0.01\n'
                    'seed = 1\n[simulation]\nt_end = 0.5\ndt = 1e-4\n', encoding="utf-8")
    out = tmp_path / "kt.json"
    # without --realisations a random excitation runs DEFAULT_REALISATIONS (30) seeds from its own
    from sartmd_sym.config import load_config
    from sartmd_sym.features import ensemble

    assert ensemble.member_overrides(load_config(path)) == [{"excitation.seed": 1 + i} for i in range(30)]
    # the claim (H2 optima for the ground's acceleration, spreads over the seeds) holds at 4 seeds
    assert main(["compare", str(path), "--realisations", "4", "--json", str(out)]) == 0
    rows = {r["label"]: r for r in json.loads(out.read_text())}
    mu = MU
    for kind in ("tmd", "tmdi/ground"):
        r = rows[kind]
        assert r["status"] == "ok" and r["objective"] == "h2" and r["excitation"] == "base"
        assert r["realisations"] == 4 and r["pi"]["d_rms"]["n"] == 4
        assert 0 < r["pi"]["d_rms"]["mean"] < 1
    assert rows["tmd"]["frequency_ratio"] == pytest.approx(math.sqrt(1 - mu / 2) / (1 + mu), rel=1e-5)


@pytest.mark.parametrize("argv, field", [
    (["--objective", "hinf", "--excitation", "wind"], "--excitation"),
    (["--objective", "h3"], "--objective"),
])
def test_cli_optimize_bad_options_exit_2(tmp_path, capsys, argv, field):
    assert main(["optimize", str(_toml(tmp_path, TMD_LINES)), *argv]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and field in err


# --------------------------------------------------------------------------- bad input

TMDI_OK = {"kind": "tmdi", "mass": M, "stiffness": K, "damping": C, "inertance": B, "reference": "ground"}
BAD = [
    ({**TMDI_OK, "inertance": -1.0}, None, "absorber.inertance", "> 0"),
    ({k: v for k, v in TMDI_OK.items() if k != "inertance"}, None, "absorber.inertance", "missing"),
    ({**TMDI_OK, "reference": "floor:2"}, None, "absorber.reference", "shear_frame"),
    ({**TMDI_OK, "reference": "roof"}, None, "absorber.reference", "ground"),
    ({**TMDI_OK, "coupling": "ground"}, None, "absorber.coupling", "only for"),
    ({k: v for k, v in TMDI_OK.items() if k != "reference"}, None, "absorber.reference",
     "required for absorber.kind 'tmdi' (one of 'ground', 'host', 'floor:k')"),
    ({"kind": "tmd", "mass": M, "stiffness": K, "damping": C, "reference": "ground"}, None,
     "absorber.reference", "only for"),
    ({**VS, "stiffness_min": 3e5}, "ideal", "absorber.stiffness_min", "must be <"),
    ({**VS, "stiffness_max": -1.0}, "ideal", "absorber.stiffness_max", "> 0"),
    ({**VS, "damping_ratio": 1.5}, "ideal", "absorber.damping_ratio", "1"),
    ({k: v for k, v in VS.items() if k != "damping_ratio"}, "ideal", "absorber.damping_ratio", "missing"),
    (VS, "beta0", "actuator.beta0", "only for absorber.kind = 'sartmd'"),
    (VS, "beta_rate_max", "actuator.beta_rate_max", "only for absorber.kind = 'sartmd'"),
    (VS, "tuner.beta", "tuner.beta", "only for absorber.kind = 'sartmd'"),
    (VS, "k_v0-out", "actuator.k_v0", "must lie in"),
]


@pytest.mark.parametrize("absorber, extra, field, text", BAD)
def test_bad_input_names_the_field(absorber, extra, field, text):
    sections = {}
    if extra is not None:
        sections = {"tuner": {"kind": "ideal"}, "actuator": dict(ACT)}
        if extra == "beta0":
            sections["actuator"]["beta0"] = 1.5e5
        elif extra == "beta_rate_max":
            sections["actuator"]["beta_rate_max"] = 1.0
        elif extra == "tuner.beta":
            sections["tuner"] = {"kind": "fixed", "beta": 1.5e5}
        elif extra == "k_v0-out":
            sections["actuator"]["k_v0"] = 9e9
    assert_config_error(lambda: cfg_of(absorber, **sections), field, text)


def test_bad_input_from_the_cli_exits_2(tmp_path, capsys):
    path = _toml(tmp_path, 'kind = "tmdi"\nmass = 4.0\nstiffness = 1e5\ndamping = 3.0\ninertance = 2.0\n'
                           'reference = "floor:1"')
    assert main(["simulate", str(path)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "absorber.reference" in err


def test_k_v_aliases_are_the_vs_tmds_own():
    cfg = cfg_of(VS, tuner={"kind": "fixed", "k_v": 1.2e5}, actuator={**ACT, "k_v_rate_max": 1e6, "k_v0": 1.2e5})
    assert cfg.tuner.value == 1.2e5 and cfg.actuator.rate_max == 1e6 and cfg.actuator.initial == 1.2e5


# --------------------------------------------------------------------------- batch, sweep, tuning law

def test_batch_runs_the_tmdi_references_and_the_vs_tmd():
    import pandas as pd

    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.runtime.simulate import performance_indices, uncontrolled

    base = tmdi("ground")
    table = simulate_batch(pd.DataFrame({"absorber.reference": ["ground", "host"],
                                         "absorber.inertance": [B, 2 * B]}), base)
    single = simulate(base, record=False)
    assert table["pi.d_max"].iloc[0] == performance_indices(single, simulate(uncontrolled(base), record=False))["d_max"]
    assert table["pi.d_max"].iloc[0] != table["pi.d_max"].iloc[1]
    vs = cfg_of(VS, tuner={"kind": "ideal"}, actuator=ACT)
    t2 = simulate_batch(pd.DataFrame({"absorber.mass": [3.0, 4.0]}), vs)
    assert all(0 < v < 1 for v in t2["pi.d_max"])


def test_sweep_runs_the_tmdi(tmp_path):
    path = _toml(tmp_path, 'kind = "tmdi"\nmass = 4.0\nstiffness = 1.2e5\ndamping_ratio = 0.1\ninertance = 2.0\n'
                           'reference = "ground"')
    (tmp_path / "sweep.toml").write_text(f'base = "{path.name}"\n[axes]\n"absorber.reference" = ["ground", "host"]\n'
                                         '"absorber.inertance" = [1.0, 2.0]\n', encoding="utf-8")
    assert main(["sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out")]) == 0


def test_tuning_law_is_linearized_about_rest():
    """A pendulum-like alone model (U = −m g L cos θ, T = ½ m L² θ̇², L(t) specified; the radial
    ½ m L̇² is left out: with it the x equation needs L̈): the derived law
    is the small-angle one, ω = √(g/L), inverse L = g/ω², though the equations keep sin θ."""
    import sympy as sp
    from sympy.physics.mechanics import Point, ReferenceFrame, dynamicsymbols

    from sartmd_sym.derivations.symbols import P, c, m
    from sartmd_sym.schema import DeviceSpec, Field, Tunable
    from sartmd_sym.symbolic.lagrange import derive
    from sartmd_sym.symbolic.model import EnergyModel, Load
    from sartmd_sym.symbolic.tuning import OMEGA, S, derive_tuning

    th, ell = dynamicsymbols("theta ell")
    g = sp.Symbol("g", positive=True)
    frame = ReferenceFrame("N")
    bob = Point("B")
    e_t = sp.cos(th) * frame.x + sp.sin(th) * frame.y
    bob.set_vel(frame, ell * th.diff() * e_t)
    model = EnergyModel(name="pend", title="pendulum", source="test", q=(th,),
                        T_raw=sp.Rational(1, 2) * m * ell**2 * th.diff() ** 2,
                        constraints=(), U=-m * g * ell * sp.cos(th),
                        loads=(Load("P", "external", bob, P * frame.x),), frame=frame, inputs=(P, ell),
                        params=(m, c, g), stroke=th)
    spec = DeviceSpec(kind="pend", title="pendulum", fields=(Field("absorber", "mass", "float", "kg", "m", symbol="m"),),
                      couplings=(), alone_model="pend", stroke="theta",
                      tunable=Tunable("length", "m", input="ell", scale=None, range_keys=("lo", "hi")))
    derived = derive(model)
    assert derived.forcing.has(sp.sin(th))  # the full equations, no small-angle shortcut
    law = derive_tuning(spec, derived)
    gs = next(p for p in law.params if p.name == "g")
    assert sp.simplify(law.frequency - sp.sqrt(gs / S)) == 0
    assert sp.simplify(law.inverse - gs / OMEGA**2) == 0
