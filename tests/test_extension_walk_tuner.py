"""The README's "Extending with a new tuner" walk, executed in a temporary copy of the repository.

The kind module and the configuration are read from the README's marked blocks. In the copy: write
the module to ``sartmd_sym/tuners/``, see a run refused until ``sartmd derive``, derive, then
simulate it (the library and ``sartmd simulate``), through the batch and the sweep, each against
a closed form:

- every estimate is ratio · f of the harmonic force (the history's f_d, and the frequency the
  tuner aims at, omega_target = 2π ratio f), and the stiffness settles on the vs_tmd's law
  k_v = m (2π ratio f)²;
- one update per controller sample: tuner_updates = t_end · sample_rate + 1;
- the batch row of the configured ratio is the single run bit for bit, the sweep's rows the batch's.
"""

from __future__ import annotations

import json
import math
import textwrap

import pytest
from test_extension_walk import ROOT, _block, repository_copy


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    module = _block(readme, "walk tuner", "python")
    toml = _block(readme, "walk tuner config", "toml")
    repo = tmp_path_factory.mktemp("walk_tuner")
    run = repository_copy(repo, {"sartmd_sym/tuners/walk_scaled.py": module, "walk_scaled.toml": toml},
                          timeout=1800)
    before = run("-m", "sartmd_sym.cli", "simulate", "walk_scaled.toml", check=False)
    run("-m", "sartmd_sym.cli", "derive", "--out", str(repo / "generated"))
    return repo, run, before


def test_a_kind_not_derived_yet_is_refused_in_one_line(walk):
    _, _, before = walk
    assert before.returncode == 2
    assert before.stderr.startswith("error: tuner.kind:") and "sartmd derive" in before.stderr
    assert "Traceback" not in before.stderr and len(before.stderr.strip().splitlines()) == 1


def test_derive_assigns_the_new_kind_a_code(walk):
    repo, run, _ = walk
    text = (repo / "generated" / "tuners.py").read_text()
    assert "'walk_scaled'" in text and "_walk_scaled_update" in text
    out = run("-c", "import sartmd_sym.generated.tuners as g, sartmd_sym.tuners as k; "
                    "print(g.CODES['walk_scaled'] == k.KINDS.names().index('walk_scaled'))")
    assert out.stdout.split()[-1] == "True"


CHECKS = textwrap.dedent(r'''
    import json, math, sys
    import numpy as np
    import pandas as pd
    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.config import load_config
    from sartmd_sym.runtime.simulate import performance_indices, simulate, uncontrolled

    cfg = load_config("walk_scaled.toml")
    f, ratio = cfg.excitation.frequency, cfg.tuner.ratio
    res = simulate(cfg)
    out = {"f_d": sorted(set(res.history["f_d"].tolist())), "aim": float(res.history["omega_target"][-1]),
           "want_f": ratio * f, "updates": res.tuner_updates,
           "want_updates": int(round(cfg.simulation.t_end * cfg.tuner.sample_rate)) + 1,
           "k_final": float(res.final_state[-1]), "law": cfg.absorber.mass * (2 * math.pi * ratio * f) ** 2}
    table = simulate_batch(pd.DataFrame({"tuner.ratio": [1.0, ratio]}), cfg)
    out["batch_d_max"] = table["pi.d_max"].tolist()
    out["single_d_max"] = performance_indices(res, simulate(uncontrolled(cfg), record=False))["d_max"]
    json.dump(out, sys.stdout)
''')


@pytest.fixture(scope="module")
def results(walk):
    _, run, _ = walk
    return json.loads(run("-c", CHECKS).stdout.strip().splitlines()[-1])


def test_every_estimate_is_ratio_times_the_true_frequency(results):
    assert results["f_d"] == [results["want_f"]]  # one value, from the first sample on
    assert results["aim"] == pytest.approx(2 * math.pi * results["want_f"], rel=1e-15)
    assert results["updates"] == results["want_updates"]


def test_the_stiffness_settles_on_the_law_at_the_aimed_frequency(results):
    assert results["k_final"] == pytest.approx(results["law"], rel=1e-9)


def test_batch_sweep_and_cli_run_the_kind(walk, results):
    assert results["batch_d_max"][1] == results["single_d_max"]  # the configured ratio, bit for bit
    assert results["batch_d_max"][0] != results["batch_d_max"][1] and all(
        math.isfinite(v) and v > 0 for v in results["batch_d_max"])
    repo, run, _ = walk
    (repo / "sweep.toml").write_text(textwrap.dedent('''
        base = "walk_scaled.toml"
        [axes]
        "tuner.ratio" = [1.0, 1.05]
    '''), encoding="utf-8")
    run("-m", "sartmd_sym.cli", "sweep", "sweep.toml", "--out", "sweep_out")
    out = run("-c", "import glob, json; from sartmd_sym.sweep import read_table; "
                    "print(json.dumps(read_table(glob.glob('sweep_out/results.*')[0])['pi.d_max'].tolist()))")
    assert json.loads(out.stdout.strip().splitlines()[-1]) == results["batch_d_max"]
    cli = run("-m", "sartmd_sym.cli", "simulate", "walk_scaled.toml", "--json", "one.json")
    assert cli.returncode == 0 and json.loads((repo / "one.json").read_text())
