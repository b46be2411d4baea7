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
    assert "M̄ = 3.034–7.962 kg" in text
    assert "1570.8" in text
    assert "n_r = 3*n_s" in text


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
