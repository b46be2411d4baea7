"""The README's "Extending with a new device" walk, executed in a temporary copy of the repository.

The device module and the configuration are read from the README's marked blocks, so the walk a
user follows is the one tested. In the copy: write the module to ``derivations/devices/``, run
``sartmd derive``, then simulate with every tuner, through the batch and the sweep, and analyse
it linearly, each against a closed form:

- a fixed stiffness k* gives exactly the classical TMD with k = k* (the same equations);
- the ideal tuner under a harmonic force at f settles on the derived law's k_v = m (2π f)²;
- the STFT tuner settles within its bin resolution of the same value;
- the device's linear modes at frozen k_v equal the TMD's.
"""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

# a fresh copy of the repository: its own Numba cache, every kernel it runs compiled cold
pytestmark = pytest.mark.slow


def _block(text: str, name: str, lang: str) -> str:
    m = re.search(rf"<!-- BEGIN {name} -->\s*```{lang}\n(.*?)```\s*<!-- END {name} -->", text, re.S)
    assert m, f"README has no {name!r} block"
    return m.group(1)


def repository_copy(repo: Path, files: dict[str, str], timeout: float = 900):
    """Copy the repository's packages into ``repo``, write ``files`` (path relative to it ->
    text) and return ``run(*args, check=True)``: ``python *args`` in the copy, importing it."""
    for name in ("derivations", "generated", "sartmd_sym"):
        shutil.copytree(ROOT / name, repo / name,
                        ignore=shutil.ignore_patterns("__pycache__", "*.nbi", "*.nbc"))
    # the copy imports as the package: sartmd_sym.generated / .derivations are the top-level dirs
    (repo / "sartmd_sym" / "generated").symlink_to(repo / "generated", target_is_directory=True)
    (repo / "sartmd_sym" / "derivations").symlink_to(repo / "derivations", target_is_directory=True)
    for path, text in files.items():
        (repo / path).write_text(text, encoding="utf-8")
    env = dict(os.environ, PYTHONPATH=str(repo), NUMBA_CACHE_DIR=str(repo / ".numba"))

    def run(*args, check=True):
        out = subprocess.run([sys.executable, *args], cwd=repo, env=env, capture_output=True,
                             text=True, timeout=timeout)
        if check and out.returncode != 0:
            raise AssertionError(f"{args} exited {out.returncode}:\n{out.stdout}\n{out.stderr}")
        return out

    return run


def sweep_column(repo: Path, run, base: str, axis: str, values: list, column: str) -> list:
    """``sartmd sweep`` of ``base`` over ``axis`` = ``values`` in the copy ``repo`` (``run`` of
    `repository_copy`): the results table's ``column``."""
    axes = f'"{axis}" = {json.dumps(values)}'
    (repo / "sweep.toml").write_text(f'base = "{base}"\n[axes]\n{axes}\n', encoding="utf-8")
    run("-m", "sartmd_sym.cli", "sweep", "sweep.toml", "--out", "sweep_out")
    out = run("-c", "import glob, json; from sartmd_sym.sweep import read_table; "
                    "t = read_table(glob.glob('sweep_out/results.*')[0]); "
                    f"print(json.dumps(t[{column!r}].tolist()))")
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    repo = tmp_path_factory.mktemp("walk")
    run = repository_copy(repo, {"derivations/devices/walk_vstmd.py": _block(readme, "walk device", "python"),
                                 "walk.toml": _block(readme, "walk config", "toml")})
    derive = run("-m", "sartmd_sym.cli", "derive", "--out", str(repo / "generated"))
    return repo, run, derive, readme


def test_derive_writes_the_new_device(walk):
    repo, run, derive, _ = walk
    assert (repo / "generated" / "walk_vstmd_2dof.py").exists()
    registry = (repo / "generated" / "registry.py").read_text()
    assert "'walk_vstmd': DeviceSpec(" in registry
    out = run("-c", "import sartmd_sym, sartmd_sym.generated as g; print(g.__file__); "
                    "print('walk_vstmd_2dof' in g.MODELS)")
    assert out.stdout.split()[-1] == "True" and str(repo) in out.stdout


CHECKS = textwrap.dedent(r'''
    import json, math, sys
    import numpy as np
    import pandas as pd
    from sartmd_sym.config import load_config, with_overrides
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled
    from sartmd_sym.runtime import linear
    from sartmd_sym.batch import simulate_batch

    cfg = load_config("walk.toml")
    out = {"band": list(cfg.tuner.band), "achievable": list(cfg.absorber.achievable_band_hz)}
    m, f = cfg.absorber.mass, cfg.excitation.frequency
    k_star = 1.5e5
    fixed = simulate(with_overrides(cfg, {"tuner": {"kind": "fixed", "k_v": k_star}}), record=False)
    tmd = simulate(with_overrides(cfg, {"absorber": {"kind": "tmd", "mass": m, "stiffness": k_star,
                                                     "damping": cfg.absorber.damping},
                                        "tuner": None, "actuator": None}), record=False)
    out["fixed_vs_tmd"] = max(abs(fixed.stats[k] / tmd.stats[k] - 1.0) for k in tmd.stats)
    ideal = simulate(with_overrides(cfg, {"tuner": {"kind": "ideal"}}), record=False)
    stft = simulate(cfg, record=True)
    out["law"] = m * (2 * math.pi * f) ** 2
    out["ideal_final"] = float(ideal.final_state[-1])
    out["stft_final"] = float(stft.final_state[-1])
    out["stft_channel"] = float(stft.history["k_v"][-1])
    ss = linear.state_space(cfg, 1.2e5)
    ss_tmd = linear.state_space(with_overrides(cfg, {"absorber": {"kind": "tmd", "mass": m,
                                "stiffness": 1.2e5, "damping": cfg.absorber.damping},
                                "tuner": None, "actuator": None}))
    out["modes"] = [md.frequency_hz for md in linear.modes(ss)]
    out["modes_tmd"] = [md.frequency_hz for md in linear.modes(ss_tmd)]
    table = simulate_batch(pd.DataFrame({"absorber.mass": [4.0, 5.0]}), cfg)
    out["batch_d_max"] = table["pi.d_max"].tolist()
    out["single_d_max"] = performance_indices(stft, simulate(uncontrolled(cfg), record=False))["d_max"]
    json.dump(out, sys.stdout)
''')


@pytest.fixture(scope="module")
def results(walk):
    repo, run, _, _ = walk
    out = run("-c", CHECKS)
    return json.loads(out.stdout.strip().splitlines()[-1])


def test_fixed_stiffness_is_the_classical_tmd(results):
    assert results["fixed_vs_tmd"] < 1e-12


def test_ideal_tuner_follows_the_derived_law(results):
    assert results["ideal_final"] == pytest.approx(results["law"], rel=1e-6)


def test_stft_tuner_settles_within_its_resolution(results):
    # bin spacing 1000/256 Hz with parabolic interpolation: well under 1 % in frequency at 30 Hz
    assert results["stft_final"] == pytest.approx(results["law"], rel=0.02)
    assert results["stft_channel"] == pytest.approx(results["stft_final"], rel=1e-3)


def test_linear_modes_equal_the_tmds(results):
    assert results["modes"] == pytest.approx(results["modes_tmd"], rel=1e-10)


def test_band_defaults_to_the_achievable_band_with_margin(results, walk):
    lo, hi = results["achievable"]
    assert lo == pytest.approx(math.sqrt(8.0e4 / 5.0) / (2 * math.pi), rel=1e-12)
    assert hi == pytest.approx(math.sqrt(2.0e5 / 5.0) / (2 * math.pi), rel=1e-12)
    band = results["band"]
    assert band[0] < lo and band[1] > hi
    # the README states the achievable band the code computes
    assert f"{lo:.1f}–{hi:.1f} Hz" in walk[3]


def test_batch_and_sweep_run_the_device(results, walk):
    # the batch row of the configured mass is the single run, bit for bit
    assert results["batch_d_max"][1] == results["single_d_max"]
    assert all(math.isfinite(v) and v > 0 for v in results["batch_d_max"])
    repo, run, _, _ = walk
    (repo / "sweep.toml").write_text(textwrap.dedent('''
        base = "walk.toml"
        [axes]
        "absorber.mass" = [4.0, 5.0, 6.0]
    '''), encoding="utf-8")
    out = run("-m", "sartmd_sym.cli", "sweep", "sweep.toml", "--out", "sweep_out", check=False)
    assert out.returncode == 0, out.stderr
