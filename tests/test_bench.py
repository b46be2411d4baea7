"""``make bench``'s peer: heyoka's system is our linear model; the table prints without heyoka."""

from __future__ import annotations

import sys

import numpy as np
import pytest

from sartmd_sym.config import with_overrides
from sartmd_sym.experiments import bench


def short_case():
    """Fixed β, a run-up over 0.2 s then 0.2 s at 25 Hz: both phases of the force in 0.4 s."""
    return with_overrides(bench.fixed_base(1e-4), {"excitation.ramp_rate": 125.0,
                                                   "excitation.t_acc": 0.2,
                                                   "simulation.t_end": 0.4})


def test_heyoka_rhs_is_A_x_plus_B_P():
    hy = pytest.importorskip("heyoka")
    cfg = bench.fixed_base()
    designs = bench.fixed_designs(6)
    As, Bs = bench.design_matrices(cfg, designs)
    eqs, pars = bench.linear_heyoka_system(As, Bs, hy.time)  # P(t) = t: B's column shows
    assert pars.shape[1] == 6 and 0 < len(pars) <= As.shape[1] ** 2 + As.shape[1]
    cf = hy.cfunc([rhs for _, rhs in eqs], vars=[v for v, _ in eqs])
    rng = np.random.default_rng(0)
    for d in range(6):
        z, t = rng.standard_normal(4) * [1e-3, 1e-3, 1e-1, 1e-1], rng.uniform(0.0, 4.0)
        want = As[d] @ z + Bs[d] * t
        got = cf(z, pars=np.ascontiguousarray(pars[:, d]), time=t)
        np.testing.assert_allclose(got, want, rtol=1e-13, atol=1e-13 * np.abs(want).max())


def test_heyoka_forces_are_the_startup_force():
    hy = pytest.importorskip("heyoka")
    ex = bench.fixed_base().excitation
    ramp, run = bench._phase_forces(ex)
    x = hy.make_vars("x")
    for expr, ts in ((ramp, np.linspace(0.0, ex.t_acc, 7)), (run, np.linspace(ex.t_acc, 4.0, 7))):
        cf = hy.cfunc([expr + 0.0 * x], vars=[x])
        got = [cf(np.zeros(1), time=float(t))[0] for t in ts]
        np.testing.assert_allclose(got, bench.startup_force(ex, ts), rtol=1e-12, atol=1e-9)


def test_heyoka_batch_matches_dop853_and_ours():
    pytest.importorskip("heyoka")
    from sartmd_sym.batch import simulate_batch

    cfg = short_case()
    designs = bench.fixed_designs(5)  # 5: the last SIMD batch is padded
    As, Bs = bench.design_matrices(cfg, designs)
    ex, t_end = cfg.excitation, cfg.simulation.t_end
    hb = bench.HeyokaBatch(As, Bs, ex, t_end, 1e-12)
    got = hb.run()
    assert len(got) == 5 and hb.run(grid=False) == [] and hb.run(stats=False) == []
    refs = [bench.linear_reference(As[i], Bs[i], ex, t_end) for i in range(5)]
    assert max(bench._rel_err_stats(g, r) for g, r in zip(got, refs)) < 1e-6
    ours = bench._batch_stats(simulate_batch(designs, cfg, progress=False))
    assert max(bench._rel_err_stats(o, r) for o, r in zip(ours, refs)) < 1e-3


def _fake_inputs(heyoka: dict | None) -> dict:
    fl = {"ode": 4e6, "stft": 1e6, "total": 5e6}
    fixed = {"rows": 256, "flops": {"total": 2e6}, "t_single": 1e-3, "t_batch": 0.2, "dt": 5e-4,
             "kernel_share": 0.5,
             "dt_rows": [(1e-3, 2e-3), (5e-4, 6e-4)], "heyoka": heyoka}
    simd = {"zmm": {"gflops": 90.0, "zmm": True}, "default": {"gflops": 50.0}}
    vec = {"lanes": 32, "simd": 8, "counts": {"mul/ymm": 30, "add/ymm": 12, "div/ymm": 4}}
    return dict(base_err=1e-4, t_base=10.0, chosen=5e-4, t_single=2e-3, t_batch=4.0,
                t_batch_scalar=6.0, vec=vec, fl=fl,
                peaks=(2**20, 2**21), rss=300.0, t_threads={1: 2.0, 2: 1.2}, t_sweep=8.0,
                fixed=fixed, simd=simd, scalar=8.0, t_derive=3.0, t_first=1.0, share=0.6,
                cold={"simulate": 80.0, "model": 5.0, "warm": 2.0, "sweep": 200.0})


def test_table_without_heyoka_says_how_to_install(capsys):
    bench._table(**_fake_inputs(None))
    out = capsys.readouterr().out
    assert "heyoka not installed: pip install '.[bench]'" in out
    assert "Targets:" in out and out.count("NOT met") == 5
    assert "| first `sartmd simulate` of the paper case, empty Numba cache | 80.0 s (target 10 s: NOT met) |" in out
    assert "| then a model's first run (its own entry points only; the kernels are compiled) | 5.0 s " \
           "(target 15 s: met) |" in out
    assert "| first `sartmd sweep` of 2000 designs, empty Numba cache | 200.0 s (target 20 s: NOT met) |" in out
    assert "vfmadd on zmm registers: yes" in out
    assert "lane kernel (32 designs per group, 8 float64 SIMD lanes) / scalar kernel (one design per thread) | " \
           "500 / 333 sims/s = 1.50x |" in out
    assert "vectorized: 30 mul/ymm, 12 add/ymm, 4 div/ymm (ymm = 4 lanes per instruction); packed FMA: 0" in out


def test_table_with_heyoka_prints_the_ratio(capsys):
    h = {"vs_dop853": 1e-10, "tol_rows": [(1e-6, 1e-7)], "tol": 1e-6, "compile_s": 0.1,
         "simd": 4, "t_batch": 5.0, "t_grid": 2.0,
         "t_integrate": 1.0}
    bench._table(**_fake_inputs(h))
    out = capsys.readouterr().out
    assert ("| ours vs heyoka per simulation (heyoka's time / ours), fixed β: batch / single | "
            "25.0x / 19.5x |") in out
    assert ">= 10x heyoka per simulation, fixed β: 25.0x — met (as measured" in out
    assert "On the integration alone heyoka is 0.2x faster than ours" in out


def test_fixed_beta_case_runs_without_heyoka(monkeypatch):
    monkeypatch.setitem(sys.modules, "heyoka", None)
    monkeypatch.setattr(bench, "FIXED_ROWS", 4)
    monkeypatch.setattr(bench, "CANDIDATE_DT", (1e-3, 5e-4))
    res = bench.fixed_beta_case()
    assert res["heyoka"] is None and res["dt"] in (1e-3, 5e-4) and res["t_batch"] > 0
    assert 0 < res["kernel_share"] < 1


def test_simd_microkernel_uses_zmm_where_the_cpu_has_avx512():
    peak = bench.simd_fma_peak(repeat=1)
    assert peak["zmm"]["gflops"] > 0 and peak["default"]["gflops"] > 0
    flags = open("/proc/cpuinfo").read() if sys.platform.startswith("linux") else ""
    if " avx512f" in flags:
        assert peak["zmm"]["zmm"]


def test_baseline_is_the_paper_case_the_straightforward_way():
    """The SciPy baseline (lambdify of the derived M, F and solve_ivp per control interval, the
    STFT tuner re-implemented with NumPy) reproduces our paper-case statistics: it is the same
    problem, so the speed ratio in the table compares like with like."""
    from sartmd_sym.runtime.simulate import prepare, run_plan

    cfg = with_overrides(bench.paper_base(2e-4), {"simulation.t_end": 1.0})
    ref = bench.baseline_run(cfg, rtol=1e-9, grid_dt=2e-4)
    ours = run_plan(prepare(cfg), record=False).stats
    assert bench._rel_errors(ours, ref) < 1e-4  # measured 2.0e-5: RK4 at 0.2 ms against DOP853
