"""The command line: outputs, JSON layouts, and one-line errors with exit code 2."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from sartmd_sym.cli import main

PAPER_TOML = Path(__file__).resolve().parents[1] / "sartmd_sym" / "experiments" / "paper_case.toml"


def test_example_toml_is_the_paper_case():
    from sartmd_sym.config import config_from_dict, load_config, paper_case_dict

    assert load_config(PAPER_TOML) == config_from_dict(paper_case_dict())


def test_simulate_json_csv(tmp_path, capsys):
    out, csv = tmp_path / "o.json", tmp_path / "h.csv"
    assert main(["simulate", str(PAPER_TOML), "--json", str(out), "--csv", str(csv)]) == 0
    data = json.loads(out.read_text())
    keys = {"x_max_cm", "x_rms_cm", "v_max_cm_s", "v_rms_cm_s", "a_max_cm_s2", "a_rms_cm_s2"}
    assert set(data["primary"]) == keys and set(data["absorber"]) == keys
    assert set(data["pi"]) == {"d_max", "v_max", "a_max", "d_rms", "v_rms", "a_rms"}
    assert 0 < data["pi"]["d_max"] < 1
    header = csv.read_text().splitlines()[0]
    assert header.startswith("t [s],x [m]") and "beta [-]" in header
    assert len(csv.read_text().splitlines()) == 20002


@pytest.mark.parametrize("edit, field", [
    (("mass = 100.0", "mass = -1.0"), "primary.mass"),
    (("beta_min = 0.3", "beta_min = 0.8"), "absorber.beta_min"),
    (("stiffness = 2467420.0", "stifness = 2467420.0"), "primary"),
    (("dt = 2e-4", "dt = 2e-4\nt_endd = 3"), "simulation"),
])
def test_bad_config_is_one_line_exit_2(tmp_path, edit, field):
    text = PAPER_TOML.read_text().replace(*edit, 1)
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "sartmd_sym.cli", "simulate", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error: ") and field in lines[0]
    assert "Traceback" not in proc.stderr


def test_dt_beyond_stability_limit_is_refused(tmp_path):
    text = PAPER_TOML.read_text().replace("stiffness = 2467420.0", "stiffness = 1e11", 1)
    bad = tmp_path / "stiff.toml"
    bad.write_text(text)
    proc = subprocess.run([sys.executable, "-m", "sartmd_sym.cli", "simulate", str(bad)],
                          capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "simulation.dt" in proc.stderr and "2.785" in proc.stderr


def test_simulate_plot_and_reproduce_figures(tmp_path):
    png = tmp_path / "run.png"
    assert main(["simulate", str(PAPER_TOML), "--plot", str(png)]) == 0
    assert png.read_bytes()[:4] == b"\x89PNG" and png.stat().st_size > 20_000
    out = tmp_path / "rep.json"
    assert main(["reproduce", "--json", str(out), "--figures", str(tmp_path / "fig")]) == 0
    names = {p.name for p in (tmp_path / "fig").glob("*.png")}
    assert {"fig09_excitation.png", "fig11_tuning_frequency.png", "fig12_displacement.png",
            "fig13_velocity.png", "fig14_acceleration.png", "fig15_squared_response.png",
            "fig16_beta_mass_damping.png"} <= names
    assert json.loads(out.read_text())["verdict"]["reproducing"] == ["sartmd/inertial/excitation"]
