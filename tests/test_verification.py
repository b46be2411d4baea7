"""The paper's hand equations against the derivation: the statuses the derivation gives."""

import json

import pytest

from sartmd_sym.symbolic.verification import IDS, run_checks

EXPECTED = {
    "eq6": "match", "eq7": "match", "eq11": "match", "eq12": "match", "eq13": "match",
    "eq14": "match", "eq15": "match",
    "eq17-A": "mismatch", "eq17-B": "mismatch", "eq17-C": "mismatch", "eq17-D": "match",
    "eq18": "match", "eq19": "match", "eq31": "match", "eq32": "match",
    "2dof-paper-vs-inertial": "mismatch", "2dof-paper-vs-rack_on_primary": "mismatch",
    "2dof-hybrid-reading": "match", "rack-equivalent-tmd": "match", "inertial-equivalent-tmd": "match",
}


@pytest.fixture(scope="module")
def report(derived):
    return run_checks(derived)


def test_every_id_has_the_derived_status(report):
    assert [c.id for c in report.checks] == list(IDS)
    assert {c.id: c.status for c in report.checks} == EXPECTED
    assert report.ok


def test_matches_are_exact_and_mismatches_are_large(report):
    for c in report.checks:
        if c.status == "match":
            assert c.symbolic_residual in ("0", "1 vs printed r_g = 1")
            assert c.max_numeric_residual < 1e-10
            assert c.max_numeric_residual < 1e-12
        else:
            assert c.max_numeric_residual > 0.1
            assert c.note


def test_equations_of_motion_carry_a_power_balance(report):
    by_id = {c.id: c for c in report.checks}
    for cid in ("eq6", "eq11", "eq12"):
        assert by_id[cid].power_residual < 1e-12
    for cid in ("2dof-paper-vs-inertial", "2dof-paper-vs-rack_on_primary"):
        assert by_id[cid].power_residual > 0.1


def test_inertial_coupling_agrees_with_the_paper_at_constant_radius(report):
    by_id = {c.id: c for c in report.checks}
    assert "Agrees when the radius is held" in by_id["2dof-paper-vs-inertial"].note
    assert "Differs even with the radius held" in by_id["2dof-paper-vs-rack_on_primary"].note


def test_gearbox_table_uses_the_inverse_convention(report):
    by_id = {c.id: c for c in report.checks}
    assert "n_s/(n_r + n_s)" in by_id["eq17-A"].symbolic_residual
    for cfg in "ABC":
        assert "holds for every tooth count sampled" in by_id[f"eq17-{cfg}"].note


def test_findings_state_the_table2_numbers(report):
    text = " ".join(f.text for f in report.findings)
    assert "M̄ = 3.0338 (✓ 3.03) – 7.9618 (✗ 7.95) kg" in text
    assert "1570.8" in text
    assert "n_{r} = 3 n_{s}" in text


def test_cli_verify_json(tmp_path):
    from sartmd_sym.cli import main

    out = tmp_path / "v.json"
    assert main(["verify", "--json", str(out), "--md-dir", str(tmp_path)]) == 0
    data = json.loads(out.read_text())
    assert [d["id"] for d in data] == list(IDS)
    for d in data:
        assert set(d) >= {"id", "title", "status", "symbolic_residual", "max_numeric_residual",
                          "note"}
        assert d["status"] == EXPECTED[d["id"]]
        assert isinstance(d["max_numeric_residual"], float) and d["note"]
    assert (tmp_path / "verification.md").read_text().startswith("<!-- Generated")


# --- the reading, the equivalences, Table 2's mass, physical scale ----------------------

import math  # noqa: E402
import re  # noqa: E402

import numpy as np  # noqa: E402
import sympy as sp  # noqa: E402
from sympy.physics.mechanics import dynamicsymbols  # noqa: E402

from sartmd_sym.derivations import paper  # noqa: E402
from sartmd_sym.derivations.symbols import (  # noqa: E402
    C, K, M, M1, M2, M_case, M_p, R2, c, k, m, u, x,
)
from sartmd_sym.symbolic import verification as v  # noqa: E402

t = dynamicsymbols._t


@pytest.fixture(scope="module")
def couplings(derived):
    return {name: v.Equations.from_derived(derived[f"sartmd_2dof_{name}"], paper.SPECIAL_CASE)
            for name in ("rack_on_primary", "inertial")}


def test_reading_minus_rack_is_the_rotating_inertia_on_the_accelerations(couplings):
    mbar = paper.EQ13_MBAR
    expected = (mbar - M) * sp.Matrix([x.diff(t, 2) + u.diff(t, 2), x.diff(t, 2)])
    D = v.decomposition(couplings["rack_on_primary"])
    assert (v.to_beta_form(D) - expected).applyfunc(sp.simplify).is_zero_matrix
    # acceleration terms only: nothing left at q̈ = 0
    assert D.subs({x.diff(t, 2): 0, u.diff(t, 2): 0}).is_zero_matrix


def test_reading_minus_inertial_is_the_mbar_rate_only(couplings):
    mbar_dot = sp.diff(paper.EQ13_MBAR, t)
    expected = -mbar_dot * sp.Matrix([x.diff(t) + u.diff(t), x.diff(t)])
    D = v.decomposition(couplings["inertial"])
    assert (v.to_beta_form(D) - expected).applyfunc(sp.simplify).is_zero_matrix
    assert D.subs(R2.diff(t), 0).is_zero_matrix


def test_the_reading_is_the_hybrid(report, couplings):
    c_ = {c.id: c for c in report.checks}["2dof-hybrid-reading"]
    assert c_.status == "match" and c_.power_residual is None
    hybrid = couplings["inertial"].M * sp.Matrix([x.diff(t, 2), u.diff(t, 2)]) - couplings["rack_on_primary"].F
    assert (v.reading_forces() - hybrid).applyfunc(sp.expand).is_zero_matrix


def test_rack_on_host_is_a_smaller_tmd_on_a_heavier_host(derived):
    rack = v.Equations.from_derived(derived["sartmd_2dof_rack_on_primary"])
    lam, subs = v.equivalent_tmd(rack)
    mt, mbar = M1 + M2 + M_case, rack.M[1, 1]
    assert sp.simplify(lam - mt / mbar) == 0
    assert sp.simplify(subs[m] - mt**2 / mbar) == 0
    assert sp.simplify(subs[k] - K * (mt / mbar) ** 2) == 0
    assert sp.simplify(subs[c] - C * (mt / mbar) ** 2) == 0
    assert sp.simplify(subs[M_p] - (M_p + mt * (mbar - mt) / mbar)) == 0
    # congruence: Tᵀ M T is the TMD's mass matrix with those parameters
    T = sp.diag(1, lam)
    tmd = v.Equations.from_derived(derived["tmd_2dof"])
    assert (T.T * rack.M * T - tmd.M.xreplace(subs)).applyfunc(sp.cancel).is_zero_matrix


def _frf(eqs, values, omega, subs=None):
    Mm, Cm, Km, f = v.frozen_matrices(eqs)
    if subs:
        Mm, Cm, Km, f = (A.xreplace(subs) for A in (Mm, Cm, Km, f))
    num = lambda A: np.array(v.plain(A).subs(values), dtype=complex)  # noqa: E731
    Z = num(Km) - omega**2 * num(Mm) + 1j * omega * num(Cm)
    return np.linalg.solve(Z, num(f).ravel())


def test_equivalences_hold_numerically_at_seeded_points(derived):
    rack = v.Equations.from_derived(derived["sartmd_2dof_rack_on_primary"])
    inertial = v.Equations.from_derived(derived["sartmd_2dof_inertial"])
    tmd = v.Equations.from_derived(derived["tmd_2dof"])
    rng = np.random.default_rng(7)
    for _ in range(5):
        vals = {sp.Symbol(n, positive=True): float(val) for n, val in {
            "M1": rng.uniform(0.5, 1), "M2": rng.uniform(0.5, 1), "M_case": rng.uniform(0, 0.5),
            "R1": 0.1, "R2": 0.1 * rng.uniform(0.3, 0.7), "r_g": rng.uniform(2, 5),
            "K": 123.37e3, "C": rng.uniform(2, 10), "M_p": 100.0, "K_p": 2467.42e3,
            "C_p": rng.uniform(500, 1600)}.items()}
        omega = 2 * math.pi * rng.uniform(5, 50)
        for eqs in (rack, inertial):
            lam, subs = v.equivalent_tmd(eqs)
            a, b = _frf(eqs, vals, omega), _frf(tmd, vals, omega, subs)
            lam_n = float(v.plain(lam).subs(vals))
            assert abs(a[0] - b[0]) <= 1e-10 * abs(a[0])
            assert abs(a[1] - lam_n * b[1]) <= 1e-10 * abs(a[1])


def test_equivalence_rows_and_den_hartog_numbers(report):
    by_id = {c.id: c for c in report.checks}
    assert by_id["rack-equivalent-tmd"].status == "match"
    assert by_id["inertial-equivalent-tmd"].status == "match"
    assert "inerter" in by_id["rack-equivalent-tmd"].note
    assert "grounded inerter" in by_id["inertial-equivalent-tmd"].note
    f = next(f for f in report.findings if "smaller TMD" in f.title)
    mu = 1.54 / 100
    assert f"peak {math.sqrt(1 + 2 / mu):.2f}" in f.text
    assert f"peak {math.sqrt(1 + 2 / 0.05):.2f}" in f.text
    # β = 0.5: μ_eq = (M²/M̄)/(M_p + M(M̄ − M)/M̄)
    mbar = 1.54 * (1.25 + 16 * 0.25 / 2)
    mu_eq = (1.54**2 / mbar) / (100 + 1.54 * (mbar - 1.54) / mbar)
    assert f"μ_eq = {mu_eq:.5f}, peak {math.sqrt(1 + 2 / mu_eq):.2f}" in f.text


def test_table2_mass_is_five_over_three_and_a_quarter(report):
    f = next(f for f in report.findings if "5/3.25" in f.title)
    assert r"\frac{20}{13}" in f.text
    assert "1 of 4 printed values" in f.text and "4 of 4 printed values" in f.text


def test_the_reading_breaks_both_power_balances(report):
    f = next(f for f in report.findings if "hybrid" in f.title)
    assert "zero at frozen β" in f.text and "nonzero even at frozen β" in f.text


def test_samples_are_at_physical_scale():
    syms = [sp.Symbol(n, positive=True) for n in ("beta", "R1", "R2", "M_p", "K", "r_g")]
    syms += [sp.Symbol(n, real=True) for n in ("beta_dot", "R2_dot", "x", "u_dot", "x_dot")]
    vals = {s.name: a for s, a in v._sample(syms, np.random.default_rng(v.SEED), v.N_POINTS).items()}
    assert 0.3 <= vals["beta"].min() and vals["beta"].max() <= 0.7
    assert np.abs(vals["beta_dot"]).max() <= 5.0
    np.testing.assert_allclose(vals["R2"], vals["beta"] * vals["R1"])
    np.testing.assert_allclose(vals["R2_dot"], vals["beta_dot"] * vals["R1"])
    assert np.all((vals["R2"] / vals["R1"] >= 0.3) & (vals["R2"] / vals["R1"] <= 0.7))
    assert 60 < vals["M_p"].min() and vals["M_p"].max() < 160
    assert 2 <= vals["r_g"].min() and vals["r_g"].max() <= 5
    assert 1e-4 < np.std(vals["x"]) < 1e-2
    assert 0.1 < np.std(vals["x_dot"]) < 1 and 0.5 < np.std(vals["u_dot"]) < 2
    with pytest.raises(KeyError, match="no physical range"):
        v._sample([sp.Symbol("unknown")], np.random.default_rng(0), 3)


def test_report_prints_no_sympy_power_syntax(report):
    md = v.report_markdown(report)
    assert "**" not in md
    assert not re.search(r"\boo\b|sqrt\(|\w\*\w", md)  # SymPy's ∞, √ and products
    assert v.READING in md
