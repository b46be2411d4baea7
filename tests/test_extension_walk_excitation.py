"""The README's "Extending with a new excitation" walk, executed in a temporary copy of the repository.

The kind module and the configuration are read from the README's marked blocks. In the copy: write
the module to ``sartmd_sym/excitations/``, see a run refused until ``sartmd derive``, derive, then
simulate it (the library and ``sartmd simulate``), through the batch and the sweep, each against
a closed form:

- the force history is the square wave amplitude · sign(sin(2π t / period)) at every step;
- the ideal tuner settles on the derived law k_v = m (2π / period)² of the vs_tmd (the kind's
  known frequency is its fundamental);
- the batch row of the configured period is the single run bit for bit, the sweep's rows the batch's.
"""

from __future__ import annotations

import json
import math
import textwrap

import pytest
from test_extension_walk import ROOT, _block, repository_copy, sweep_column


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    module = _block(readme, "walk excitation", "python")
    toml = _block(readme, "walk excitation config", "toml")
    repo = tmp_path_factory.mktemp("walk_excitation")
    run = repository_copy(repo, {"sartmd_sym/excitations/walk_square.py": module, "walk_square.toml": toml},
                          timeout=1800)
    before = run("-m", "sartmd_sym.cli", "simulate", "walk_square.toml", check=False)
    run("-m", "sartmd_sym.cli", "derive", "--out", str(repo / "generated"))
    return repo, run, before


def test_a_kind_not_derived_yet_is_refused_in_one_line(walk):
    _, _, before = walk
    assert before.returncode == 2
    assert before.stderr.startswith("error: excitation.kind:") and "sartmd derive" in before.stderr
    assert "Traceback" not in before.stderr


def test_derive_assigns_the_new_kind_a_code(walk):
    repo, run, _ = walk
    text = (repo / "generated" / "excitations.py").read_text()
    assert "'walk_square'" in text and "_walk_square_value" in text
    out = run("-c", "import sartmd_sym.generated.excitations as g, sartmd_sym.excitations as k; "
                    "print(g.CODES['walk_square'] == k.KINDS.names().index('walk_square'))")
    assert out.stdout.split()[-1] == "True"


CHECKS = textwrap.dedent(r'''
    import json, math, sys
    import numpy as np
    import pandas as pd
    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.config import load_config
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    cfg = load_config("walk_square.toml")
    ex = cfg.excitation
    res = simulate(cfg)
    t, P = res.history["t"], res.history["P"]
    frac = t / ex.period - np.floor(t / ex.period)
    away = (np.abs(frac - 0.5) > 1e-6) & (frac > 1e-6) & (frac < 1 - 1e-6)  # off the switching instants
    out = {"force_err": float(np.max(np.abs(P[away] - np.where(frac[away] < 0.5, ex.amplitude, -ex.amplitude)))),
           "n_away": int(away.sum()), "n": int(t.size),
           "k_final": float(res.final_state[-1]),
           "law": cfg.absorber.mass * (2 * math.pi / ex.period) ** 2}
    table = simulate_batch(pd.DataFrame({"excitation.period": [0.03, 0.035]}), cfg)
    out["batch_d_max"] = table["pi.d_max"].tolist()
    out["single_d_max"] = performance_indices(res, simulate(uncontrolled(cfg), record=False))["d_max"]
    json.dump(out, sys.stdout)
''')


@pytest.fixture(scope="module")
def results(walk):
    _, run, _ = walk
    return json.loads(run("-c", CHECKS).stdout.strip().splitlines()[-1])


def test_the_force_is_the_square_wave(results):
    assert results["n_away"] > 0.99 * results["n"]
    assert results["force_err"] == 0.0


def test_the_ideal_tuner_follows_the_fundamental(results):
    assert results["k_final"] == pytest.approx(results["law"], rel=1e-3)


def test_batch_sweep_and_cli_run_the_kind(walk, results):
    assert results["batch_d_max"][1] == results["single_d_max"]  # the configured period, bit for bit
    assert results["batch_d_max"][0] != results["batch_d_max"][1] and all(
        math.isfinite(v) and v > 0 for v in results["batch_d_max"])
    repo, run, _ = walk
    assert sweep_column(repo, run, "walk_square.toml", "excitation.period", [0.03, 0.035],
                        "pi.d_max") == results["batch_d_max"]
    cli = run("-m", "sartmd_sym.cli", "simulate", "walk_square.toml", "--json", "one.json")
    assert cli.returncode == 0 and json.loads((repo / "one.json").read_text())
