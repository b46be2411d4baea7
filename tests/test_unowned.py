"""``runtime.unowned``: null-meminfo views stay inside the kernels' prologues, every output a kernel
hands back owns (or is kept alive by) its memory, and the tool is the identity without the JIT."""

from __future__ import annotations

import ast
import gc
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

import sartmd_sym
from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime.simulate import prepare, run_plan

PACKAGE = Path(sartmd_sym.__file__).parent
#: the kernels allowed to make unowned views: (module, function) — their prologues only
KERNELS = {("runtime/integrator.py", "_loop"), ("runtime/lanes.py", "_group")}


def _calls(tree: ast.AST, name: str):
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            if (isinstance(f, ast.Name) and f.id == name) or (isinstance(f, ast.Attribute) and f.attr == name):
                yield node


def test_only_the_kernel_prologues_make_unowned_views():
    """Every call of ``view_unowned`` is in a kernel of ``KERNELS``, before the kernel's loop over
    the time steps, and the kernel ends by keeping the owners alive (``keep_alive``)."""
    found = set()
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE).as_posix()
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for fn in ast.walk(tree):
            if not isinstance(fn, ast.FunctionDef):
                continue
            views = list(_calls(fn, "view_unowned"))
            if not views or rel == "runtime/unowned.py":
                continue
            assert (rel, fn.name) in KERNELS, f"{rel}:{fn.name} makes unowned views"
            found.add((rel, fn.name))
            time_loop = [n.lineno for n in ast.walk(fn) if isinstance(n, ast.For)
                         and isinstance(n.target, ast.Name) and n.target.id == "step"]
            assert len(time_loop) == 1, fn.name
            for call in views:  # the prologue: before the loop over the time steps
                assert call.lineno < time_loop[0], f"{rel}:{fn.name}:{call.lineno} is not in the prologue"
            alive = list(_calls(fn, "keep_alive"))
            assert alive and max(c.lineno for c in alive) > max(
                n.lineno for n in ast.walk(fn) if isinstance(n, (ast.For, ast.While))), fn.name
        # nobody reaches the intrinsic by its private name
        if rel != "runtime/unowned.py":
            assert not list(_calls(tree, "_view_unowned")), rel
            assert "_unowned(" not in path.read_text(encoding="utf-8").replace("view_unowned(", ""), rel
    assert found == KERNELS


def test_view_unowned_is_the_identity_without_the_jit():
    code = ("import numpy as np\nfrom sartmd_sym.runtime.unowned import view_unowned, keep_alive\n"
            "a = np.arange(3.0)\nassert view_unowned(a) is a\nassert keep_alive(a, a) == 2\nprint('ok')")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True)
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr


def _owner(a: np.ndarray):
    """The object at the end of ``a``'s base chain (an owning ndarray, or Numba's MemInfo)."""
    while isinstance(a, np.ndarray) and a.base is not None:
        a = a.base
    return a


@pytest.fixture(scope="module")
def plan():
    cfg = with_overrides(config_from_dict(paper_case_dict()),
                         {"simulation.t_end": 0.2, "simulation.dt": 5e-4})
    return prepare(cfg)


def test_the_single_run_s_outputs_own_their_memory(plan):
    res = run_plan(plan, record=True)
    hist = {k: np.array(v, copy=True) for k, v in res.history.items()}
    for v in res.history.values():  # columns of an array the caller allocated
        assert isinstance(_owner(v), np.ndarray) and _owner(v).flags.owndata
    stats = dict(res.stats)
    # the kernel's own return value: the final extended state, an owning array (never a view)
    x0, p, cp = plan.x0, plan.p, plan.cp[()]
    h = np.zeros((0, len(core.channel_names(plan.model, plan.coords))))
    st = np.zeros(len(core.stat_names(plan.model, plan.coords, plan.floors)))
    info = np.zeros(core.N_INFO)
    z = core.simulate_core(int(plan.cp["model"]), x0, p, cp, plan.e, plan.rec, plan.win,
                           plan.noise, h, st, info)
    assert isinstance(z, np.ndarray) and z.shape == (x0.shape[0] + 1,)
    # a null-meminfo view comes back with no base and no data of its own: a dangling pointer
    assert z.flags.owndata or z.base is not None
    want = z.copy()
    gc.collect()
    junk = [np.full(z.shape[0], 7.0) for _ in range(200)]  # reuse any freed buffer
    assert np.array_equal(z, want) and np.isfinite(z).all()
    assert junk[0][0] == 7.0
    gc.collect()
    res2 = run_plan(plan, record=True)
    assert dict(res2.stats) == stats
    for k, v in res.history.items():  # the first run's histories survived the collections
        np.testing.assert_array_equal(v, hist[k])
        np.testing.assert_array_equal(res2.history[k], hist[k])


def test_the_lane_kernel_s_outputs_own_their_memory():
    import pandas as pd

    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.runtime import lanes

    cfg = with_overrides(config_from_dict(paper_case_dict()),
                         {"simulation.t_end": 0.2, "simulation.dt": 5e-4})
    got = {}
    real = lanes.run

    def spy(*a):
        out = real(*a)
        got["out"] = out
        return out

    d = pd.DataFrame({"absorber.mass": np.linspace(1.3, 1.8, 5)})
    lanes.run = spy
    try:
        first = simulate_batch(d, cfg, kernel="lanes")
    finally:
        lanes.run = real
    stats, info = got["out"]
    for a in (stats, info):
        assert a.flags.owndata and a.flags.c_contiguous  # copies out of the kernel's arrays
    want = stats.copy(), info.copy()
    gc.collect()
    junk = [np.full(stats.size, 3.0) for _ in range(100)]
    assert np.array_equal(stats, want[0]) and np.array_equal(info, want[1], equal_nan=True) and junk
    assert (info[:, 0] == core.SOURCE_STAMP).all()
    again = simulate_batch(d, cfg, kernel="lanes")
    import pandas.testing as pdt

    pdt.assert_frame_equal(first, again, check_exact=True)
