"""The declared statistics (`sartmd_sym.statistics`) and the code written from them
(`codegen.statistics`, ``generated/statistics.py``, re-exported by `runtime.statistics`).

A list of entries beyond the shipped two (a mean, a minimum with an init of +inf, a dimensionless
crest-like entry) is written by `statistics_source` into a module, imported and run over a signal: each accumulator is
checked against NumPy, the interpolated peaks against the formulas they call, and the lanes' path
(`sample_lanes`) against the one-run path (`sample`) lane by lane, bit for bit. Source checks: the
kernels hold no per-statistic code, they call the compiled functions.
"""

from __future__ import annotations

import ast
import importlib.util
import math
import sys
from pathlib import Path

import numpy as np
import pytest

from sartmd_sym import generated
from sartmd_sym.codegen.statistics import statistics_source
from sartmd_sym.config import ConfigError, load_config
from sartmd_sym.runtime import statistics
from sartmd_sym.runtime.simulate import simulate
from sartmd_sym.runtime.statistics import Statistic

RUNTIME = Path(statistics.__file__).parent


def _min(acc, value):
    return value if value < acc else acc


ENTRIES = statistics.STATISTICS + (
    Statistic("mean", update=lambda acc, value: acc + value, finish=lambda acc, n_samples: acc / n_samples),
    Statistic("min", update=_min, finish=statistics.as_is, init=math.inf),
    Statistic("count", update=lambda acc, value: acc + 1.0, finish=lambda acc, n_samples: acc / n_samples,
              unit="-"),
)


#: a list that lost entries since a file was written for ``ENTRIES``
SHORT = ENTRIES[:2]


def _load(directory: Path, origin: str):
    """The statistics code of ``ENTRIES`` written to ``directory`` and imported, its list read
    from ``origin`` (an attribute of this module)."""
    assert sys.modules[__name__].ENTRIES is ENTRIES
    path = directory / "extended_statistics.py"
    path.write_text(statistics_source(ENTRIES, f"{__name__}.{origin}", digest="0" * 64), encoding="utf-8")
    spec = importlib.util.spec_from_file_location("extended_statistics", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def compiled(tmp_path_factory):
    """The statistics code of ``ENTRIES`` (this module's), written and imported as a module."""
    module = _load(tmp_path_factory.mktemp("statistics"), "ENTRIES")
    assert module.SUFFIXES == ("max", "rms", "mean", "min", "count")
    return module


def test_a_file_written_for_more_entries_imports_and_is_refused(tmp_path, monkeypatch):
    """Entries removed since the file was written: it still imports (no IndexError before the
    check), and the check refuses it on its suffixes."""
    module = _load(tmp_path, "SHORT")
    assert module.SUFFIXES == ("max", "rms", "mean", "min", "count") and module._s4 is SHORT[0]
    monkeypatch.setattr(statistics, "_generated", module)
    monkeypatch.setattr(statistics, "source_digest", lambda: "0" * 64)  # only the suffixes differ
    with pytest.raises(statistics.StaleStatistics, match=r"generated for \('max', 'rms', 'mean'"):
        statistics.check_generated()


def test_the_committed_code_is_written_from_the_declared_list():
    """generated/statistics.py is `statistics_source` of ``STATISTICS`` (so `sartmd derive --check`
    covers it), and the runtime's functions are its."""
    text = (Path(generated.__file__).parent / "statistics.py").read_text(encoding="utf-8")
    assert text == statistics_source()
    statistics.check_generated()
    assert statistics.sample is generated.statistics.sample and statistics.SUFFIXES == ("max", "rms")


def test_an_edited_list_is_refused_until_derived(monkeypatch):
    """A list edited since the last derive (its digest differs) is refused: the statistics would be
    laid out under the wrong names. `simulate` says so on the field ``statistics``."""
    cfg = load_config(Path(__file__).parents[1] / "sartmd_sym/experiments/paper_case.toml")
    monkeypatch.setattr(statistics, "source_digest", lambda: "0" * 64)
    with pytest.raises(statistics.StaleStatistics, match="run `sartmd derive`"):
        statistics.check_generated()
    with pytest.raises(ConfigError, match=r"^statistics: the declared statistics changed"):
        simulate(cfg, record=False)


def _signal(n, floors, steps, lanes, seed=3):
    """States z (steps, 2n, L), accelerations and slopes (steps, n, L) of a smooth random signal."""
    rng = np.random.default_rng(seed)
    t = np.arange(steps)[:, None, None] * 0.01
    w = rng.uniform(3.0, 9.0, (1, n, lanes))
    ph = rng.uniform(0, 2 * np.pi, (1, n, lanes))
    q = np.sin(w * t + ph) + 0.3 * rng.standard_normal((1, n, lanes))
    qd = w * np.cos(w * t + ph)
    acc = -w * w * np.sin(w * t + ph) + 0.1
    slope = -w * w * np.sin(w * t + ph)
    return np.concatenate([q, qd], axis=1), acc, slope


def _run_one(compiled, z, acc, slope, n, floors, dt, peaks):
    """A run of the one-run path over the samples of lane 0."""
    stats = np.zeros(statistics.count(n, floors, ENTRIES))
    hold = np.zeros((statistics.HOLD_ROWS, n))
    compiled.start(stats, n, floors)
    for step in range(z.shape[0]):
        compiled.sample(stats, np.ascontiguousarray(z[step, :, 0]), np.ascontiguousarray(acc[step, :, 0]), 0,
                        np.ascontiguousarray(slope[step, :, 0]), 0, hold, n, floors, dt, step, peaks)
    compiled.finish(stats, n, floors, z.shape[0])
    return stats


def test_names_units_and_layout_follow_the_declared_list():
    names = statistics.names(("x",), floors=1, entries=ENTRIES)
    assert names[:3] == ("x_max", "x_dot_max", "x_ddot_max")
    assert names[6:9] == ("x_mean", "x_dot_mean", "x_ddot_mean")
    assert names[15:] == ("drift1_max", "drift1_rms", "drift1_mean", "drift1_min", "drift1_count")
    assert len(names) == statistics.count(1, 1, ENTRIES) == 5 * 4
    units = statistics.units(("m",), floors=1, entries=ENTRIES)
    assert units[:3] == ("m", "m/s", "m/s^2") and units[12:15] == ("-", "-", "-") and units[-1] == "-"
    assert statistics.names(("x", "u")) == statistics.names(("x", "u"), entries=statistics.STATISTICS)


def test_declarations_are_checked():
    upd = statistics.sum_of_squares
    with pytest.raises(ValueError, match="not an identifier"):
        Statistic("2max", upd, statistics.as_is)
    with pytest.raises(ValueError, match="unit rule"):
        Statistic("s", upd, statistics.as_is, unit="m")
    with pytest.raises(ValueError, match="update must be a function of two arguments"):
        Statistic("s", lambda acc: acc, statistics.as_is)
    with pytest.raises(ValueError, match="init must be a float"):
        Statistic("s", upd, statistics.as_is, init=0)
    with pytest.raises(ValueError, match="repeat"):
        statistics_source(statistics.STATISTICS + statistics.STATISTICS[:1])


@pytest.mark.parametrize("peaks", [False, True])
def test_every_entry_accumulates_its_closed_form(compiled, peaks):
    n, floors, steps, dt = 2, 2, 400, 0.01
    z, acc, slope = _signal(n, floors, steps, 1)
    stats = _run_one(compiled, z, acc, slope, n, floors, dt, peaks)
    names = statistics.names(("a", "b"), floors, ENTRIES)
    got = dict(zip(names, stats))
    for c, q in enumerate("ab"):
        for kind, series in (("", z[:, c, 0]), ("_dot", z[:, n + c, 0]), ("_ddot", acc[:, c, 0])):
            r = f"{q}{kind}"
            assert got[f"{r}_mean"] == pytest.approx(series.mean(), rel=1e-12, abs=1e-12)
            assert got[f"{r}_min"] == series.min()
            assert got[f"{r}_count"] == 1.0
            assert got[f"{r}_rms"] == pytest.approx(math.sqrt((series ** 2).mean()), rel=1e-12)
            if not peaks:
                assert got[f"{r}_max"] == np.abs(series).max()
            else:  # refined between the samples: at least the sampled peak
                assert np.abs(series).max() <= got[f"{r}_max"] <= np.abs(series).max() * 1.05
    drift = np.stack([z[:, 0, 0], z[:, 1, 0] - z[:, 0, 0]], axis=1)
    for i in range(floors):
        assert got[f"drift{i + 1}_max"] == np.abs(drift[:, i]).max()  # drifts are not refined
        assert got[f"drift{i + 1}_min"] == drift[:, i].min()
        assert got[f"drift{i + 1}_mean"] == pytest.approx(drift[:, i].mean(), rel=1e-12, abs=1e-12)


def test_the_refined_peak_is_the_interpolated_one(compiled):
    """q's max with peaks on is the largest Hermite peak over the steps (and q̈'s the largest
    parabola vertex), the functions the compiled sample calls."""
    n, floors, steps, dt = 1, 0, 60, 0.01
    z, acc, slope = _signal(n, floors, steps, 1, seed=8)
    stats = _run_one(compiled, z, acc, slope, n, floors, dt, True)
    q, qd, a = z[:, 0, 0], z[:, 1, 0], acc[:, 0, 0]
    want_q = max(np.abs(q).max(), max(statistics.hermite_peak(q[i - 1], qd[i - 1] * dt, q[i], qd[i] * dt)
                                      for i in range(1, steps)))
    want_a = max(np.abs(a).max(), max(statistics.parabola_peak(a[i - 2], a[i - 1], a[i]) for i in range(2, steps)))
    sl = slope[:, 0, 0]
    want_v = max(np.abs(qd).max(), max(statistics.hermite_peak(qd[i - 1], sl[i - 1] * dt, qd[i], sl[i] * dt)
                                       for i in range(1, steps)))
    assert (stats[0], stats[1], stats[2]) == (want_q, want_v, want_a)


@pytest.mark.parametrize("peaks", [False, True])
def test_the_lanes_path_is_the_one_run_path_bit_for_bit(compiled, peaks):
    n, floors, steps, dt, L = 2, 2, 300, 0.01, 16
    z, acc, slope = _signal(n, floors, steps, L, seed=11)
    stats = np.zeros((statistics.count(n, floors, ENTRIES), L))
    hold = np.zeros((statistics.HOLD_ROWS, n, L))
    for l in range(L):
        compiled.start(stats[:, l], n, floors)
    for step in range(steps):
        compiled.sample_lanes(stats, np.ascontiguousarray(z[step]), np.ascontiguousarray(acc[step]), 0,
                              np.ascontiguousarray(slope[step]), 0, hold, n, floors, dt, step, peaks)
    for l in range(L):
        compiled.finish(stats[:, l], n, floors, steps)
        one = _run_one(compiled, z[:, :, l:l + 1], acc[:, :, l:l + 1], slope[:, :, l:l + 1], n, floors, dt, peaks)
        np.testing.assert_array_equal(stats[:, l], one)


def test_overflow_reads_every_declared_entry(compiled):
    n, floors = 1, 1
    stats = np.zeros(statistics.count(n, floors, ENTRIES))
    compiled.start(stats, n, floors)
    assert np.isinf(stats[9:12]).all() and stats[-2] == math.inf  # the min's init
    stats[:] = 1.0
    assert not compiled.overflowed(stats, n, floors)
    for j in range(stats.size):
        bad = stats.copy()
        bad[j] = math.nan
        assert compiled.overflowed(bad, n, floors), j


def test_the_kernels_hold_no_statistic_of_their_own():
    """Both kernels reach the statistics through the compiled functions only: no update, peak or
    finish of a statistic is written in them."""
    for name in ("integrator.py", "lanes.py"):
        src = (RUNTIME / name).read_text(encoding="utf-8")
        for call in ("statistics.start(", "statistics.sample(", "statistics.finish(", "statistics.overflowed("):
            assert call in src, (name, call)
        calls = {f"{n.func.value.id}.{n.func.attr}" for n in ast.walk(ast.parse(src))
                 if isinstance(n, ast.Call) and isinstance(n.func, ast.Attribute)
                 and isinstance(n.func.value, ast.Name) and n.func.value.id == "statistics"}
        assert calls <= {"statistics.start", "statistics.sample", "statistics.sample_lanes",
                         "statistics.finish", "statistics.overflowed", "statistics.finite_state",
                         "statistics.finite_lanes", "statistics.names"}, (name, calls)
    assert "statistics.sample_lanes(" in (RUNTIME / "lanes.py").read_text(encoding="utf-8")
