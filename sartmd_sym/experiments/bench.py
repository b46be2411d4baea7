"""``make bench``: speed, measured beside the baseline a user would write, in the same run.

Baseline: SymPy → ``lambdify`` of the derived mass matrix and forcing → ``scipy.integrate.
solve_ivp`` over each control interval, with the STFT tuner as a Python loop (zero-order hold
between samples) — the same tuning law, the same actuator, the same equations.

Ours: the generated Numba right-hand side inside the compiled RK4 loop, one simulation and a
batch of designs. The time step is the largest of a few candidates for which every peak and RMS
stays within 0.1 % of a DOP853 reference (rtol 1e-10, evaluated on a 0.1 ms grid); the errors
are printed. Ratios are what to read: the machine is shared and noisy.
"""

from __future__ import annotations

import ast
import inspect
import math
import os
import resource
import subprocess
import sys
import tempfile
import time
import tracemalloc

import numpy as np

from sartmd_sym.config import config_from_dict, paper_case_dict, with_overrides
from sartmd_sym.generated.registry import LAWS
from sartmd_sym.runtime import stft
from sartmd_sym.runtime.simulate import prepare, run_plan

RESPONSES = ("x", "x_dot", "x_ddot", "u", "u_dot", "u_ddot")

REL_TOL = 1e-3  # every peak/RMS within 0.1 % of the reference
CANDIDATE_DT = (1e-3, 5e-4, 2.5e-4, 2e-4)
BATCH_ROWS = 2000


# --- the baseline a user would write -------------------------------------------------------------

def _baseline_model():
    """lambdify of the derived inertial-coupling equations: M(y, u, p), F(y, u, p)."""
    import sympy as sp

    from sartmd_sym.derivations.energies import sartmd_2dof_inertial
    from sartmd_sym.symbolic.lagrange import derive
    from sartmd_sym.symbolic.verification import plain

    d = derive(sartmd_2dof_inertial())
    Mp, Fp = plain(d.mass_matrix), plain(d.forcing)
    names = ["x", "u", "x_dot", "u_dot", "P", "R2", "R2_dot"] + [s.name for s in d.model.params]
    syms = {s.name: s for s in Mp.free_symbols | Fp.free_symbols}
    args = [syms.get(n, sp.Symbol(n)) for n in names]
    return sp.lambdify(args, Mp, "numpy"), sp.lambdify(args, Fp, "numpy")


def baseline_run(cfg, rtol: float, grid_dt: float, fM=None, fF=None) -> dict:
    """Simulate ``cfg`` the straightforward way; stats sampled every ``grid_dt`` (s)."""
    from scipy.integrate import solve_ivp

    if fM is None:
        fM, fF = _baseline_model()
    plan = prepare(cfg)
    ab, tun, act, ex = cfg.absorber, cfg.tuner, cfg.actuator, cfg.excitation
    p = list(plan.p)
    m, r = ex.unbalance_mass, ex.eccentricity
    a_t, f_max, t_acc = ex.ramp_rate, ex.f_max, ex.t_acc

    def force(t):
        if t < t_acc:
            omega, phi = 2 * math.pi * a_t * t, math.pi * a_t * t * t
        else:
            omega = 2 * math.pi * f_max
            phi = math.pi * a_t * t_acc**2 + omega * (t - t_acc)
        return m * r * omega**2 * math.sin(phi)

    law, params = LAWS["sartmd"], dict(ab.params)
    w_lo = law["natural_frequency"](ab.beta_max, params)
    w_hi = law["natural_frequency"](ab.beta_min, params)

    def beta_for(f):  # the derived law, clipped to the achievable band
        omega = min(max(2 * math.pi * f, w_lo), w_hi)
        return min(max(law["tunable_for_frequency"](omega, params), ab.beta_min), ab.beta_max)

    def rhs(t, y, bcmd):
        bdot = min(max((bcmd - y[4]) / act.time_constant, -act.beta_rate_max), act.beta_rate_max)
        vals = [y[0], y[1], y[2], y[3], force(t), y[4] * ab.r1, bdot * ab.r1] + p
        acc = np.linalg.solve(np.array(fM(*vals), dtype=float),
                              np.array(fF(*vals), dtype=float).ravel())
        return [y[2], y[3], acc[0], acc[1], bdot]

    fs, window, hop = tun.sample_rate, tun.window, tun.hop
    nfft = tun.nfft or window
    win = np.hamming(window + 1)[:-1]  # periodic Hamming, as the tuner uses
    k_lo, k_hi = stft.band_bins(fs, nfft, *tun.band)
    n_ctrl = int(round(cfg.simulation.t_end * fs))
    per = int(round(1.0 / (fs * grid_dt)))
    y = np.array([0.0, 0.0, 0.0, 0.0, ab.beta_max])
    bcmd = ab.beta_max
    samples = []
    rows = []
    for k in range(n_ctrl):
        t0 = k / fs
        samples.append(force(t0))  # the tuner analyses the excitation
        n = len(samples)
        if n >= window and (n - window) % hop == 0:
            frame = np.asarray(samples[-window:])
            spec = np.abs(np.fft.rfft((frame - frame.mean()) * win, nfft)[k_lo:k_hi + 1]) ** 2
            i = int(np.argmax(spec))
            off = 0.0
            if tun.interpolate is not False and 0 < i < len(spec) - 1:
                a, b, c = np.log(spec[i - 1:i + 2])
                if a - 2 * b + c < 0:
                    off = min(0.5, max(-0.5, 0.5 * (a - c) / (a - 2 * b + c)))
            bcmd = beta_for((k_lo + i + off) * fs / nfft)
        t1 = (k + 1) / fs
        t_eval = np.append(t0 + np.arange(per) / (fs * per), t1)
        sol = solve_ivp(rhs, (t0, t1), y, method="DOP853", rtol=rtol, atol=rtol * 1e-4,
                        args=(bcmd,), t_eval=t_eval)
        last = per + 1 if k == n_ctrl - 1 else per  # the end point belongs to the next interval
        for j in range(last):
            yy = sol.y[:, j]
            d = rhs(sol.t[j], yy, bcmd)
            rows.append((yy[0], yy[2], d[2], yy[1], yy[3], d[3]))
        y = sol.y[:, -1]
    data = np.abs(np.array(rows))
    out = {f"{n}_max": float(data[:, j].max()) for j, n in enumerate(RESPONSES)}
    out.update({f"{n}_rms": float(np.sqrt(np.mean(data[:, j] ** 2))) for j, n in enumerate(RESPONSES)})
    return out


# --- flop count ----------------------------------------------------------------------------------

def _count_flops(func) -> int:
    """Arithmetic operations in a function's source (x**2 counts as one multiply)."""
    tree = ast.parse(inspect.getsource(func.py_func))
    n = 0
    for node in ast.walk(tree):
        if isinstance(node, (ast.BinOp, ast.UnaryOp)) and not isinstance(getattr(node, "op", None), ast.Not):
            n += 1
        elif isinstance(node, ast.Call) and getattr(node.func, "attr", "") in ("sqrt", "sin", "cos"):
            n += 10  # a transcendental, counted as ~10 flops
    return n


def flops_per_simulation(cfg) -> dict:
    from sartmd_sym.generated import sartmd_2dof_inertial as g

    rhs = _count_flops(g.rhs_out)
    n_steps = int(round(cfg.simulation.t_end / cfg.simulation.dt))
    m = 5
    per_step = 4 * (rhs + 8) + 2 * 30 + m * 12 + 6 * 3  # 4 stages, 2 forces, RK combine, stats
    tun = cfg.tuner
    nfft = tun.nfft or tun.window
    k_lo, k_hi = stft.band_bins(tun.sample_rate, nfft, *tun.band)
    samples = int(round(cfg.simulation.t_end * tun.sample_rate))
    updates = (samples - tun.window) // tun.hop + 1
    angles = stft.sliding_setup(tun.window, nfft, k_lo, k_hi)[0].shape[1]
    # sliding DFT: 8 flops per angle per sample; per estimate 14 per bin (3-tap Hamming, |X|²)
    stft_flops = samples * (8 * angles + 2) + updates * 14 * (k_hi - k_lo + 1)
    return {"ode": n_steps * per_step, "stft": stft_flops,
            "total": n_steps * per_step + stft_flops, "rhs_flops": rhs}


# --- measurements --------------------------------------------------------------------------------

def attainable_gflops() -> float:
    """A scalar floating-point rate this machine sustains in Numba (4 independent FMA chains):
    the yardstick for 'how close to the flop count the code runs'."""
    import numba

    @numba.njit
    def kernel(n):
        a = b = c = d = 1.0
        for _ in range(n):
            a = a * 0.999999 + 1e-7
            b = b * 0.999998 + 2e-7
            c = c * 0.999997 + 3e-7
            d = d * 0.999996 + 4e-7
        return a + b + c + d

    kernel(10)
    n = 50_000_000
    t = _time(lambda: kernel(n), 3)
    return 8 * n / t / 1e9


def _rel_errors(stats: dict, ref: dict) -> float:
    return max(abs(stats[k] / ref[k] - 1.0) for k in ref if ref[k] > 0)


def _time(fn, repeat: int) -> float:
    best = math.inf
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _derive_time() -> float:
    with tempfile.TemporaryDirectory() as tmp:
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "sartmd_sym.cli", "derive", "--out", tmp],
                       check=True, capture_output=True)
        return time.perf_counter() - t0


def _import_and_first_sim() -> float:
    code = ("import time; t0 = time.perf_counter()\n"
            "from sartmd_sym.config import config_from_dict, paper_case_dict\n"
            "from sartmd_sym.runtime.simulate import simulate\n"
            "simulate(config_from_dict(paper_case_dict()), record=False)\n"
            "print(time.perf_counter() - t0)")
    subprocess.run([sys.executable, "-c", code], check=True, capture_output=True)  # warm the cache
    out = subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True)
    return float(out.stdout.strip().splitlines()[-1])


def main() -> int:
    base = config_from_dict(paper_case_dict())
    print("sartmd_sym benchmark — the paper case (4 s, STFT tuner in the loop, inertial coupling)")
    print(f"machine: {os.cpu_count()} cores; numba threads: {_numba_threads()}")

    fM, fF = _baseline_model()
    t0 = time.perf_counter()
    ref = baseline_run(base, rtol=1e-10, grid_dt=1e-4, fM=fM, fF=fF)
    t_ref = time.perf_counter() - t0
    print(f"reference: DOP853 rtol 1e-10 per control interval, 0.1 ms grid ({t_ref:.1f} s)")

    rows = []
    chosen = None
    for dt in CANDIDATE_DT:
        cfg = with_overrides(base, {"simulation.dt": dt})
        plan = prepare(cfg)
        stats = run_plan(plan, record=False).stats
        err = _rel_errors(stats, ref)
        rows.append((dt, err))
        if err <= REL_TOL and chosen is None:
            chosen = dt
    print("\ntime step vs the reference (largest relative error over the 12 peaks and RMS):")
    for dt, err in rows:
        mark = "  <- used" if dt == chosen else ""
        print(f"  dt = {dt:.2e} s: {100 * err:.4f} %{mark}")
    if chosen is None:
        chosen = CANDIDATE_DT[-1]
        print("  (no candidate met 0.1 %; using the smallest)")
    cfg = with_overrides(base, {"simulation.dt": chosen})
    plan = prepare(cfg)

    t_single = _time(lambda: run_plan(plan, record=False), 20)

    t0 = time.perf_counter()
    b_stats = baseline_run(cfg, rtol=1e-6, grid_dt=chosen, fM=fM, fF=fF)
    t_base = time.perf_counter() - t0
    base_err = _rel_errors(b_stats, ref)

    from sartmd_sym.batch import simulate_batch
    import pandas as pd

    rng = np.random.default_rng(7)
    designs = pd.DataFrame({
        "absorber.gear_ratio": rng.choice([3.0, 4.0, 5.0], BATCH_ROWS),
        "absorber.mass": rng.uniform(1.4, 1.7, BATCH_ROWS),
        "tuner.off_tune": rng.uniform(0.0, 0.2, BATCH_ROWS),
        "tuner.seed": np.arange(BATCH_ROWS),
    })
    simulate_batch(designs.iloc[:8], cfg)  # compile
    t_batch = _time(lambda: simulate_batch(designs, cfg, progress=False), 2)
    tracemalloc.start()  # memory in a separate run: tracing slows every Python allocation
    simulate_batch(designs, cfg, progress=False)
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024

    fl = flops_per_simulation(cfg)
    sims_batch = BATCH_ROWS / t_batch
    print("\n| measurement | value |")
    print("|---|---|")
    print(f"| baseline (lambdify + solve_ivp per 1 ms interval, rtol 1e-6), one simulation | "
          f"{t_base:.2f} s (error {100 * base_err:.3f} %) |")
    print(f"| ours, one simulation (dt = {chosen:g} s) | {1e3 * t_single:.2f} ms |")
    print(f"| ours, batch of {BATCH_ROWS} designs (+ uncontrolled references) | {t_batch:.2f} s = "
          f"{sims_batch:.0f} sims/s |")
    print(f"| speed-up per simulation, single run vs baseline | {t_base / t_single:.0f}x |")
    print(f"| speed-up per simulation, batch vs baseline | {t_base * sims_batch:.0f}x |")
    print(f"| peak traced memory during the batch / max RSS of this process | {peak / 2**20:.1f} MiB / {rss:.0f} MiB |")
    print(f"| `make derive` (subprocess, from energies to generated/) | {_derive_time():.2f} s |")
    print(f"| import + first simulation, warm Numba cache (subprocess) | {_import_and_first_sim():.2f} s |")
    print(f"| flops per simulation (ODE {fl['ode'] / 1e6:.2f} M + STFT {fl['stft'] / 1e6:.2f} M) | "
          f"{fl['total'] / 1e6:.2f} M |")
    peak = attainable_gflops()
    single_rate = fl["total"] / t_single / 1e9
    batch_rate = fl["total"] * sims_batch / 1e9
    print(f"| achieved, single run / batch (all threads) | {single_rate:.2f} / {batch_rate:.2f} GFLOP/s |")
    print(f"| attainable scalar rate, one thread (4 FMA chains, measured now) | {peak:.2f} GFLOP/s |")
    print(f"| single run as a fraction of that | {100 * single_rate / peak:.0f} % |")
    ratio = t_base * sims_batch
    print(f"\nTargets: >= 300 sims/s in batch: {sims_batch:.0f} ({'met' if sims_batch >= 300 else 'NOT met'}); "
          f">= 300x the baseline per simulation: {ratio:.0f}x ({'met' if ratio >= 300 else 'NOT met'}).")
    return 0


def _numba_threads() -> int:
    import numba

    return numba.get_num_threads()


if __name__ == "__main__":
    sys.exit(main())
