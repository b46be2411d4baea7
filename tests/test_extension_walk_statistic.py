"""The README's "Extending with a new statistic" walk, executed in a temporary copy of the repository.

The entry is read from the README's marked block. In the copy: add it to ``STATISTICS`` in
``sartmd_sym/runtime/statistics.py`` (the one edit), then run a step force F on an SDOF host
(mass m, stiffness k, damping ratio ζ, ω = √(k/m)) from rest, through `simulate`, ``sartmd
simulate --json``, `simulate_batch` and ``sartmd sweep``, against the closed forms of the mean of
the N + 1 samples over T = N dt (Euler–Maclaurin on x(t) = F/k (1 − e^(−ζωt)(cos ω_d t +
ζ/√(1 − ζ²) sin ω_d t)), whose ∫_0^∞ (x − F/k) dt = −(F/k) 2ζ/ω; the transient has decayed by T):

- x_mean = (F/k)(T − 2ζ/ω + dt/2)/(T + dt);
- x_dot_mean = (F/k − F dt²/(12 m))/(T + dt) (the end correction dt²/12 (ẍ(T) − ẍ(0)),
  ẍ(0) = F/m).

The batch's row of the configured damping is the single run bit for bit, the sweep's rows the
batch's, and the statistics the step already had (max, RMS) are unchanged by the new entry.
"""

from __future__ import annotations

import json
import math
import re
import textwrap

import numpy as np
import pytest
from test_extension_walk import ROOT, _block, repository_copy, sweep_column

F, M, K, ZETAS, T_END, DT = 50.0, 100.0, 2467420.0, (0.04, 0.05), 2.0, 5e-4

CONFIG = textwrap.dedent(f'''
    [primary]
    mass = {M}
    stiffness = {K}
    damping_ratio = {ZETAS[1]}

    [absorber]
    kind = "none"

    [excitation]
    kind = "record"
    file = "step.csv"
    sample_rate = 1000.0

    [simulation]
    t_end = {T_END}
    dt = {DT}
''')


def _closed_form(zeta: float) -> tuple[float, float]:
    w = math.sqrt(K / M)
    x = (F / K) * (T_END - 2.0 * zeta / w + DT / 2.0) / (T_END + DT)
    v = (F / K - F * DT * DT / (12.0 * M)) / (T_END + DT)
    return x, v


def add_entry(source: str, entry: str) -> str:
    """``source`` (statistics.py) with ``entry`` appended to the ``STATISTICS`` tuple."""
    m = re.search(r"^STATISTICS = \(\n(?:    .*\n)+?\)\n", source, re.M)
    assert m, "statistics.py has no STATISTICS tuple"
    return source[:m.end() - 2] + entry + source[m.end() - 2:]


@pytest.fixture(scope="module")
def walk(tmp_path_factory):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    entry = _block(readme, "walk statistic", "python")
    stats_py = add_entry((ROOT / "sartmd_sym/runtime/statistics.py").read_text(encoding="utf-8"), entry)
    repo = tmp_path_factory.mktemp("walk_statistic")
    run = repository_copy(repo, {"sartmd_sym/runtime/statistics.py": stats_py, "walk_mean.toml": CONFIG,
                                 "step.csv": "\n".join(["50.0"] * 4000) + "\n"}, timeout=1800)
    return repo, run


CHECKS = textwrap.dedent(r'''
    import json, sys
    import pandas as pd
    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.config import load_config
    from sartmd_sym.runtime import statistics
    from sartmd_sym.runtime.simulate import simulate

    cfg = load_config("walk_mean.toml")
    res = simulate(cfg, record=False)
    table = simulate_batch(pd.DataFrame({"primary.damping_ratio": [0.04, 0.05]}), cfg)
    json.dump({"suffixes": statistics.SUFFIXES, "stats": res.stats, "summary": res.summary(),
               "batch": {c: table[c].tolist() for c in table.columns if c.startswith("primary.")}},
              sys.stdout)
''')


@pytest.fixture(scope="module")
def results(walk):
    _, run = walk
    return json.loads(run("-c", CHECKS).stdout.strip().splitlines()[-1])


def test_the_entry_is_declared(results):
    assert results["suffixes"] == ["max", "rms", "mean"]
    assert {"x_mean", "x_dot_mean", "x_ddot_mean"} <= set(results["stats"])


def test_simulate_gives_the_closed_form_mean(results):
    x, v = _closed_form(ZETAS[1])
    assert results["stats"]["x_mean"] == pytest.approx(x, rel=1e-6)
    assert results["stats"]["x_dot_mean"] == pytest.approx(v, rel=1e-5)
    assert results["summary"]["primary"]["x_mean_cm"] == 100.0 * results["stats"]["x_mean"]
    assert results["summary"]["primary"]["v_mean_cm_s"] == 100.0 * results["stats"]["x_dot_mean"]


def test_the_batch_reads_the_new_entry(results):
    batch = results["batch"]
    for j, zeta in enumerate(ZETAS):
        assert batch["primary.x_mean_cm"][j] == pytest.approx(100.0 * _closed_form(zeta)[0], rel=1e-6)
    assert batch["primary.x_mean_cm"][1] == results["summary"]["primary"]["x_mean_cm"]  # bit for bit
    for key, value in results["summary"]["primary"].items():  # the old ones too
        assert batch[f"primary.{key}"][1] == value, key
    # the step's peak: the static deflection overshot, (F/k)(1 + e^(−ζπ/√(1−ζ²)))
    zeta = ZETAS[1]
    peak = 100.0 * F / K * (1.0 + math.exp(-zeta * math.pi / math.sqrt(1.0 - zeta * zeta)))
    assert results["summary"]["primary"]["x_max_cm"] == pytest.approx(peak, rel=1e-3)


def test_sweep_and_cli_read_the_new_entry(walk, results):
    repo, run = walk
    assert sweep_column(repo, run, "walk_mean.toml", "primary.damping_ratio", list(ZETAS),
                        "primary.x_mean_cm") == results["batch"]["primary.x_mean_cm"]
    cli = run("-m", "sartmd_sym.cli", "simulate", "walk_mean.toml", "--json", "one.json")
    assert cli.returncode == 0
    one = json.loads((repo / "one.json").read_text())
    assert one["primary"]["x_mean_cm"] == results["summary"]["primary"]["x_mean_cm"]
    assert np.isfinite(one["primary"]["a_mean_cm_s2"])
