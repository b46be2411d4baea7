"""``make bench``: speed, measured beside the baseline a user would write and a peer, in one run.

Baseline: SymPy → ``lambdify`` of the derived mass matrix and forcing → ``scipy.integrate.
solve_ivp`` over each control interval, with the STFT tuner as a Python loop (zero-order hold
between samples) — the same tuning law, the same actuator, the same equations.

Ours: the generated Numba right-hand side inside the compiled RK4 loop, one simulation and a
batch of designs. The time step is the largest of a few candidates for which every peak and RMS
stays within 0.1 % of a DOP853 reference (rtol 1e-10, evaluated on a 0.1 ms grid); the errors
are printed. Ratios are what to read: the machine is shared and noisy.

Peer (the fixed-β case, a linear 2-DOF system): heyoka's SIMD batch Taylor integrator
(``taylor_adaptive_batch``, the ``bench`` extra), its equations written from the generated model's
state-space A and B (`runtime.linear.state_space`) and the start-up force in ``heyoka.time``,
one integrator per phase of the run-up; peaks and RMS from ``propagate_grid`` on the 0.1 ms grid,
its tolerance the largest within 0.1 % of its own 1e-12 run. Ours on the same designs through
`batch.simulate_batch` with the fixed tuner, at the dt that meets 0.1 % against DOP853. The
SIMD FMA peak is measured by a Numba microkernel (in a subprocess that lets LLVM use 512-bit
vectors; its asm is checked for ``vfmadd`` on zmm). Without heyoka the bench says so and runs.
The issue's targets are printed with met / NOT met and, when not, by how much and why.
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
PEAKS = "interpolated"  # simulation.peaks of every run of ours: the step's extremum, not the sample's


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
    # the paper case is force-excited: the ground input (x_g'' in the forcing) is zero
    ground = {sym: 0 for name, sym in syms.items() if name.startswith("x_g")}
    Mp, Fp = Mp.subs(ground), Fp.subs(ground)
    free = {s.name for s in Mp.free_symbols | Fp.free_symbols} - set(names)
    if free:  # an input the baseline does not drive would leave lambdify symbolic
        raise ValueError(f"baseline model: symbols {sorted(free)} are not arguments")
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
    stft_flops = 0
    if tun.kind == "stft":
        nfft = tun.nfft or tun.window
        k_lo, k_hi = stft.band_bins(tun.sample_rate, nfft, *tun.band)
        samples = int(round(cfg.simulation.t_end * tun.sample_rate))
        updates = (samples - tun.window) // tun.hop + 1
        angles = stft.sliding_setup(tun.window, nfft, k_lo, k_hi)[0].shape[1]
        # sliding DFT: 8 flops per angle per sample; per estimate 14 per bin (3-tap Hamming, |X|²)
        stft_flops = samples * (8 * angles + 2) + updates * 14 * (k_hi - k_lo + 1)
    return {"ode": n_steps * per_step, "stft": stft_flops,
            "total": n_steps * per_step + stft_flops, "rhs_flops": rhs}


# --- the fixed-β case and its peer: heyoka's SIMD batch Taylor integrator ------------------------

FIXED_ROWS = 256
GRID_DT = 1e-4  # s: the grid heyoka reports on and the DOP853 reference is sampled on
HEYOKA_TOLS = (1e-3, 1e-4, 1e-6, 1e-8, 1e-10)  # candidates, largest first; checked against heyoka at 1e-12
HEYOKA_MISSING = "heyoka not installed: pip install '.[bench]'"
# batch column -> (state-space response, SI -> the column's unit)
_COLUMN_OF = {f"{side}.{q}_{s}_{unit}": (f"{resp}_{s}", 100.0)
              for side, names in (("primary", ("x", "x_dot", "x_ddot")), ("absorber", ("u", "u_dot", "u_ddot")))
              for (q, unit), resp in zip((("x", "cm"), ("v", "cm_s"), ("a", "cm_s2")), names)
              for s in ("max", "rms")}


def paper_base(dt: float | None = None):
    """The paper case, peaks interpolated within each step (``simulation.peaks``), so a larger
    dt keeps them within 0.1 %."""
    d = paper_case_dict()
    d["simulation"]["peaks"] = PEAKS
    if dt is not None:
        d["simulation"]["dt"] = dt
    return config_from_dict(d)


def fixed_base(dt: float | None = None):
    """`paper_base` with the fixed tuner (β = 0.5) instead of the STFT tuner."""
    d = paper_case_dict()
    d["simulation"]["peaks"] = PEAKS
    d["tuner"] = {"kind": "fixed", "beta": 0.5}
    if dt is not None:
        d["simulation"]["dt"] = dt
    return config_from_dict(d)


def fixed_designs(n: int):
    """``n`` designs varying β in [0.3, 0.7] and the absorber's damping ratio in [0.002, 0.02];
    the first four are the corners (the accuracy checks use them)."""
    import pandas as pd

    rng = np.random.default_rng(11)
    beta = np.concatenate([[0.3, 0.3, 0.7, 0.7], rng.uniform(0.3, 0.7, max(n - 4, 0))])[:n]
    zeta = np.concatenate([[0.002, 0.02, 0.002, 0.02], rng.uniform(0.002, 0.02, max(n - 4, 0))])[:n]
    return pd.DataFrame({"tuner.beta": beta, "absorber.damping_ratio": zeta})


def design_matrices(cfg, designs):
    """A (n, 2m, 2m) and B (n, 2m) of every design, from the generated model (`linear`)."""
    from sartmd_sym.runtime.linear import state_space

    As, Bs = [], []
    for beta, zeta in zip(designs["tuner.beta"], designs["absorber.damping_ratio"]):
        ss = state_space(with_overrides(cfg, {"absorber.damping_ratio": float(zeta)}), float(beta))
        As.append(ss.A)
        Bs.append(ss.B[:, 0])
    return np.array(As), np.array(Bs)


def startup_force(ex, t):
    """The machine start-up force P(t) (N) on an array of times (`runtime.excitation`, STARTUP)."""
    t = np.asarray(t, dtype=float)
    a, t_acc, w_max = ex.ramp_rate, ex.t_acc, 2 * math.pi * ex.f_max
    ramp = t < t_acc
    omega = np.where(ramp, 2 * math.pi * a * t, w_max)
    phi = np.where(ramp, math.pi * a * t * t, math.pi * a * t_acc**2 + w_max * (t - t_acc))
    domega = np.where(ramp, 2 * math.pi * a, 0.0) if ex.tangential else 0.0
    return np.where(t >= 0, ex.unbalance_mass * ex.eccentricity * (omega**2 * np.sin(phi) - domega * np.cos(phi)), 0.0)


def _stats(z: np.ndarray, acc: np.ndarray) -> dict:
    """Peaks and RMS of x, ẋ, ẍ, u, u̇, ü from states z[k, 4] and accelerations acc[k, 2]."""
    series = {"x": z[:, 0], "x_dot": z[:, 2], "x_ddot": acc[:, 0],
              "u": z[:, 1], "u_dot": z[:, 3], "u_ddot": acc[:, 1]}
    out = {f"{n}_max": float(np.abs(s).max()) for n, s in series.items()}
    out.update({f"{n}_rms": float(np.sqrt(np.mean(s * s))) for n, s in series.items()})
    return out


def linear_reference(A, B, ex, t_end: float, grid_dt: float = GRID_DT, rtol: float = 1e-10) -> dict:
    """DOP853 on ż = A z + B P(t), each phase of the start-up separately, sampled every
    ``grid_dt``: the reference our time step and heyoka are checked against."""
    from scipy.integrate import solve_ivp

    t = np.arange(int(round(t_end / grid_dt)) + 1) * grid_dt
    z0, zs = np.zeros(len(A)), []
    for lo, hi in ((0.0, min(ex.t_acc, t_end)), (min(ex.t_acc, t_end), t_end)):
        sel = (t > lo) & (t <= hi) if zs else (t >= lo) & (t <= hi)
        if hi <= lo or not sel.any():
            continue
        sol = solve_ivp(lambda tt, z: A @ z + B * startup_force(ex, tt), (lo, hi), z0,
                        method="DOP853", rtol=rtol, atol=rtol * 1e-6, t_eval=t[sel])
        zs.append(sol.y.T)
        z0 = sol.y[:, -1]
    z = np.concatenate(zs)
    acc = (z @ A.T + np.outer(startup_force(ex, t), B))[:, 2:]
    return _stats(z, acc)


def linear_heyoka_system(As, Bs, force):
    """heyoka's ż = A z + B P for a batch of designs, written from A and B.

    An entry equal in every design is a number in the expression (zeros dropped); one that
    differs is a runtime parameter ``par[k]`` whose per-design values are returned.

    Parameters
    ----------
    As, Bs : ndarray, (n, 2m, 2m) and (n, 2m)
    force : heyoka expression
        P(t), e.g. in ``heyoka.time``.

    Returns
    -------
    (list of (variable, expression), ndarray (n_par, n))
    """
    import heyoka as hy

    As, Bs = np.asarray(As, float), np.asarray(Bs, float)
    n2 = As.shape[1]
    z = hy.make_vars(*[f"z{i}" for i in range(n2)])
    z = [z] if n2 == 1 else list(z)
    values = []

    def coef(v):
        if np.all(v == v[0]):
            return None if v[0] == 0.0 else hy.expression(float(v[0]))
        values.append(v)
        return hy.par[len(values) - 1]

    eqs = []
    for i in range(n2):
        terms = []
        for j, zj in enumerate(z):
            c = coef(As[:, i, j])
            if c is not None:
                terms.append(c * zj)
        c = coef(Bs[:, i])
        if c is not None:
            terms.append(c * force)
        eqs.append((z[i], hy.sum(terms) if terms else hy.expression(0.0)))
    return eqs, np.array(values).reshape(len(values), len(As))


def _phase_forces(ex):
    """heyoka expressions of P(t) before and after t_acc (the piecewise start-up force)."""
    import heyoka as hy

    t, a, t_acc = hy.time, ex.ramp_rate, ex.t_acc
    w_max = 2 * math.pi * ex.f_max
    mr = ex.unbalance_mass * ex.eccentricity
    omega, phi = 2 * math.pi * a * t, math.pi * a * t * t
    ramp = mr * (omega * omega * hy.sin(phi) - (2 * math.pi * a if ex.tangential else 0.0) * hy.cos(phi))
    run = mr * w_max**2 * hy.sin(math.pi * a * t_acc**2 + w_max * (t - t_acc))
    return ramp, run


class HeyokaBatch:
    """heyoka's batch integrator over the two phases of the start-up, compiled once per tol;
    `run` returns every design's 12 peaks/RMS from the ``grid_dt`` grid."""

    def __init__(self, As, Bs, ex, t_end: float, tol: float, grid_dt: float = GRID_DT):
        import heyoka as hy

        self.As, self.Bs, self.ex = np.asarray(As), np.asarray(Bs), ex
        self.bs = hy.recommended_simd_size()
        n2 = self.As.shape[1]
        t0 = time.perf_counter()
        self.phases = []
        t = np.arange(int(round(t_end / grid_dt)) + 1) * grid_dt
        t_acc = min(ex.t_acc, t_end)
        for force, sel, start in zip(_phase_forces(ex), (t <= t_acc, t > t_acc), (0.0, t_acc)):
            if not sel.any():
                continue
            eqs, pars = linear_heyoka_system(self.As, self.Bs, force)
            ta = hy.taylor_adaptive_batch(eqs, np.zeros((n2, self.bs)),
                                          pars=np.zeros((len(pars), self.bs)), tol=tol)
            # the grid starts at the phase's start time (heyoka's rule); a point not on the
            # output grid (t_acc is not, when it is not a multiple of grid_dt) is dropped
            pts = t[sel]
            skip = int(pts[0] != start)
            pts = np.concatenate([[start], pts]) if skip else pts
            self.phases.append((ta, pars, np.repeat(pts[:, None], self.bs, axis=1), start, skip))
        self.t = t
        self.P = startup_force(ex, t)
        self.compile_s = time.perf_counter() - t0

    def run(self, grid: bool = True, stats: bool = True) -> list[dict]:
        """Every design's stats. To show where heyoka's time goes: ``stats=False`` stops after
        ``propagate_grid``; ``grid=False`` integrates only (``propagate_until`` the end of each
        phase, no output grid, no stats). Both return []."""
        n = len(self.As)
        out = []
        for s in range(0, n, self.bs):
            lanes = np.minimum(np.arange(s, s + self.bs), n - 1)  # the last batch: repeat a design
            state = np.zeros_like(self.phases[0][0].state)
            zs = []
            for ta, pars, g, start, skip in self.phases:
                ta.set_time(start)
                ta.state[:] = state
                ta.pars[:] = pars[:, lanes]
                if grid:
                    zs.append(ta.propagate_grid(g)[1][skip:])
                else:
                    ta.propagate_until(float(g[-1, 0]))
                state = ta.state.copy()
            if not (grid and stats):
                continue
            z = np.concatenate(zs)  # (k, 2m, lanes)
            # accelerations A z + B P of every lane at once (vectorized over the grid and lanes)
            acc = (np.einsum("lij,kjl->kil", self.As[lanes][:, 2:], z)
                   + self.P[:, None, None] * self.Bs[lanes][:, 2:].T[None])
            series = {"x": z[:, 0], "x_dot": z[:, 2], "x_ddot": acc[:, 0],
                      "u": z[:, 1], "u_dot": z[:, 3], "u_ddot": acc[:, 1]}
            peak = {k: np.abs(v).max(axis=0) for k, v in series.items()}
            rms = {k: np.sqrt(np.mean(v * v, axis=0)) for k, v in series.items()}
            for j in range(min(self.bs, n - s)):
                row = {f"{k}_max": float(v[j]) for k, v in peak.items()}
                row.update({f"{k}_rms": float(v[j]) for k, v in rms.items()})
                out.append(row)
        return out


def _rel_err_stats(got: dict, ref: dict) -> float:
    return max(abs(got[k] / ref[k] - 1.0) for k in ref if ref[k] > 0)


def _batch_stats(df) -> list[dict]:
    """simulate_batch's columns back to the state-space names in SI."""
    return [{resp: float(row[col]) / scale for col, (resp, scale) in _COLUMN_OF.items()}
            for _, row in df.iterrows()]


def kernel_share(fn) -> float:
    """Fraction of ``fn``'s wall time spent in `batch`'s compiled kernel calls (the rest is the
    Python around it: the templates and column-wise plans, packing, the result table)."""
    from sartmd_sym import batch

    inner = batch._run_packed
    spent = [0.0]

    def timed(pk):
        t0 = time.perf_counter()
        try:
            return inner(pk)
        finally:
            spent[0] += time.perf_counter() - t0

    batch._run_packed = timed
    try:
        t0 = time.perf_counter()
        fn()
        total = time.perf_counter() - t0
    finally:
        batch._run_packed = inner
    return spent[0] / total


def simd_fma_peak(repeat: int = 3) -> dict:
    """This CPU's SIMD FMA rate on one thread, measured now (`experiments.simd_peak`, in a
    subprocess): once with Numba told not to prefer 256-bit vectors, so LLVM uses AVX-512 on
    CPUs that have it ("zmm"), and once as is ("default"). Each: best GFLOP/s and whether the
    asm holds ``vfmadd`` on zmm / ymm registers."""
    import json

    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features().flatten()
    res = {}
    for label, env in (("zmm", {"NUMBA_CPU_FEATURES": features + ",-prefer-256-bit"}), ("default", {})):
        r = subprocess.run([sys.executable, "-m", "sartmd_sym.experiments.simd_peak", str(repeat)],
                           capture_output=True, text=True,
                           env={**os.environ, **env, "NUMBA_NUM_THREADS": "1"})
        res[label] = (json.loads(r.stdout.strip().splitlines()[-1]) if r.returncode == 0 else
                      {"gflops": float("nan"), "zmm": False, "ymm": False})
    return res


def fixed_beta_case() -> dict:
    """The fixed-β bench: dt chosen against DOP853, ours single and batch, heyoka batch."""
    from sartmd_sym.batch import simulate_batch

    base = fixed_base()
    designs = fixed_designs(FIXED_ROWS)
    As, Bs = design_matrices(base, designs)
    ex, t_end = base.excitation, base.simulation.t_end
    corners = designs.iloc[:4]
    t0 = time.perf_counter()
    refs = [linear_reference(As[i], Bs[i], ex, t_end) for i in range(4)]
    res = {"t_ref": time.perf_counter() - t0, "dt_rows": [], "rows": FIXED_ROWS}
    chosen = None
    for dt in CANDIDATE_DT:
        got = _batch_stats(simulate_batch(corners, fixed_base(dt), progress=False))
        err = max(_rel_err_stats(g, r) for g, r in zip(got, refs))
        res["dt_rows"].append((dt, err))
        if err <= REL_TOL and chosen is None:
            chosen = dt
    res["dt"] = chosen = chosen or CANDIDATE_DT[-1]
    cfg = fixed_base(chosen)
    plan = prepare(with_overrides(cfg, {"tuner.beta": float(designs["tuner.beta"][0])}))
    run_plan(plan, record=False)
    res["t_single"] = _time(lambda: run_plan(plan, record=False), 20)
    simulate_batch(designs.iloc[:8], cfg, progress=False)
    res["t_batch"] = _time(lambda: simulate_batch(designs, cfg, progress=False), 2)
    res["kernel_share"] = kernel_share(lambda: simulate_batch(designs, cfg, progress=False))
    res["flops"] = flops_per_simulation(cfg)
    try:
        import heyoka  # noqa: F401
    except ImportError:
        res["heyoka"] = None
        return res
    h = {}
    ref12 = HeyokaBatch(As[:4], Bs[:4], ex, t_end, 1e-12)
    own = ref12.run()
    h["vs_dop853"] = max(_rel_err_stats(g, r) for g, r in zip(own, refs))
    h["tol_rows"] = []
    tol = None
    for cand in HEYOKA_TOLS:
        got = HeyokaBatch(As[:4], Bs[:4], ex, t_end, cand).run()
        err = max(_rel_err_stats(g, r) for g, r in zip(got, own))
        h["tol_rows"].append((cand, err))
        if err <= REL_TOL and tol is None:
            tol = cand
    h["tol"] = tol = tol or 1e-12
    hb = HeyokaBatch(As, Bs, ex, t_end, tol)
    h["compile_s"], h["simd"] = hb.compile_s, hb.bs
    h["t_batch"] = _time(hb.run, 2)
    h["t_grid"] = _time(lambda: hb.run(stats=False), 2)
    h["t_integrate"] = _time(lambda: hb.run(grid=False), 2)
    res["heyoka"] = h
    return res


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
    base = paper_base()
    print("sartmd_sym benchmark — the paper case (4 s, STFT tuner in the loop, inertial coupling)")
    print(f"machine: {os.cpu_count()} cores; numba threads: {_numba_threads()}")
    try:
        import heyoka

        print(f"peer: heyoka {heyoka.__version__}")
    except ImportError:
        print(HEYOKA_MISSING)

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
    print(f"\ntime step vs the reference (largest relative error over the 12 peaks and RMS; "
          f"simulation.peaks = {PEAKS!r}):")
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
    t_batch = _time(lambda: simulate_batch(designs, cfg, progress=False), 2)  # the lane kernel
    simulate_batch(designs.iloc[:8], cfg, kernel="scalar")
    t_batch_scalar = _time(lambda: simulate_batch(designs, cfg, progress=False, kernel="scalar"), 2)
    vec = lane_vectorization(cfg)
    peak_small = _traced_peak(lambda: simulate_batch(designs.iloc[:MEMORY_SMALL_ROWS], cfg, progress=False))
    peak_big = _traced_peak(lambda: simulate_batch(designs, cfg, progress=False))
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    t_threads = _thread_scaling(lambda: simulate_batch(designs.iloc[:THREAD_ROWS], cfg, progress=False))
    share = kernel_share(lambda: simulate_batch(designs.iloc[:THREAD_ROWS], cfg, progress=False))
    t_sweep = _sweep_command(chosen)
    fixed = fixed_beta_case()
    simd = simd_fma_peak()
    scalar = attainable_gflops()
    _table(base_err=base_err, t_base=t_base, chosen=chosen, t_single=t_single, t_batch=t_batch,
           t_batch_scalar=t_batch_scalar, vec=vec,
           fl=flops_per_simulation(cfg), peaks=(peak_small, peak_big), rss=rss,
           t_threads=t_threads, t_sweep=t_sweep, fixed=fixed, simd=simd, scalar=scalar,
           t_derive=_derive_time(), t_first=_import_and_first_sim(), share=share,
           cold=_cold_runs(chosen))
    return 0


MEMORY_SMALL_ROWS = 512  # one chunk (batch.CHUNK_ROWS): flat means no growth beyond it
THREAD_ROWS = 500
SWEEP_ROWS = 2000  # 10 gear ratios x 20 masses x 10 seeds


def _traced_peak(fn) -> int:
    """Peak bytes traced by tracemalloc while ``fn`` runs (a separate run: tracing slows every
    Python allocation)."""
    tracemalloc.start()
    fn()
    _, peak = tracemalloc.get_traced_memory()
    tracemalloc.stop()
    return peak


def _thread_scaling(fn) -> dict:
    """Best time of ``fn`` with 1 and 2 Numba threads (the setting is restored)."""
    import numba

    before = numba.get_num_threads()
    out = {}
    for n in (1, 2):
        if n > numba.config.NUMBA_NUM_THREADS:
            continue
        numba.set_num_threads(n)
        out[n] = _time(fn, 2)
    numba.set_num_threads(before)
    return out


def _sweep_command(dt: float, env: dict | None = None) -> float:
    """Wall time of ``sartmd sweep`` over SWEEP_ROWS paper-case designs, process start included
    (``env``: the subprocess's environment)."""
    from pathlib import Path

    base = Path(__file__).with_name("paper_case.toml")
    with tempfile.TemporaryDirectory() as tmp:
        sweep = Path(tmp) / "sweep.toml"
        sweep.write_text(f"base = {str(base)!r}\n[axes]\n\"simulation.dt\" = [{dt!r}]\n"
                         f"\"simulation.peaks\" = [{PEAKS!r}]\n"
                         "\"absorber.gear_ratio\" = {start = 3.0, stop = 5.0, num = 10}\n"
                         "\"absorber.mass\" = {start = 1.4, stop = 1.7, num = 20}\n"
                         f"\"tuner.seed\" = {list(range(SWEEP_ROWS // 200))}\n")
        t0 = time.perf_counter()
        subprocess.run([sys.executable, "-m", "sartmd_sym.cli", "sweep", str(sweep), "--out",
                        str(Path(tmp) / "out")], check=True, capture_output=True, env=env)
        return time.perf_counter() - t0


#: issue "Fast from the first command": targets with an empty Numba cache (s)
COLD_TARGETS = {"simulate": 10.0, "model": 15.0, "sweep": 20.0}


def _cold_runs(dt: float) -> dict:
    """Wall times (s) a new user meets, each a subprocess on an empty Numba cache of its own
    (``NUMBA_CACHE_DIR``): the first ``sartmd simulate`` of the paper case; then, on that cache,
    the first run of another model (the uncontrolled host: the kernels are compiled, the model's
    own entry points are not) and the same ``sartmd simulate`` warm; and, on a fresh cache, the
    first ``sartmd sweep`` of SWEEP_ROWS designs."""
    from pathlib import Path

    toml = str(Path(__file__).with_name("paper_case.toml"))
    other = ("from sartmd_sym.config import load_config\n"
             "from sartmd_sym.runtime.simulate import simulate, uncontrolled\n"
             f"simulate(uncontrolled(load_config({toml!r})), record=False)")
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR": cache}
        for key, cmd in (("simulate", [sys.executable, "-m", "sartmd_sym.cli", "simulate", toml]),
                         ("model", [sys.executable, "-c", other]),
                         ("warm", [sys.executable, "-m", "sartmd_sym.cli", "simulate", toml])):
            t0 = time.perf_counter()
            subprocess.run(cmd, check=True, capture_output=True, env=env)
            out[key] = time.perf_counter() - t0
    with tempfile.TemporaryDirectory() as cache:
        out["sweep"] = _sweep_command(dt, {**os.environ, "NUMBA_CACHE_DIR": cache})
    return out


def _met(ok: bool) -> str:
    return "met" if ok else "NOT met"


def _table(*, base_err, t_base, chosen, t_single, t_batch, t_batch_scalar, vec, fl, peaks, rss, t_threads, t_sweep,
           fixed, simd, scalar, t_derive, t_first, share, cold) -> None:
    sims_batch = BATCH_ROWS / t_batch
    zmm = simd["zmm"]
    peak1 = max(zmm["gflops"], simd["default"]["gflops"])  # one thread's SIMD FMA peak
    threads = _numba_threads()
    single_rate = fl["total"] / t_single / 1e9
    batch_rate = fl["total"] * sims_batch / 1e9
    f_rows, f_fl = fixed["rows"], fixed["flops"]["total"]
    f_single, f_batch = fixed["t_single"], fixed["t_batch"] / f_rows  # s per simulation
    h = fixed["heyoka"]
    asm = ("vfmadd on zmm registers: yes (AVX-512)" if zmm["zmm"] else
           "vfmadd on zmm registers: NO (this CPU/LLVM did not emit AVX-512)")
    print("\ntime step vs the DOP853 reference, fixed-β case (4 corner designs, largest error):")
    for dt, err in fixed["dt_rows"]:
        print(f"  dt = {dt:.2e} s: {100 * err:.4f} %{'  <- used' if dt == fixed['dt'] else ''}")
    if h is not None:
        print(f"heyoka tolerance vs its own 1e-12 run (heyoka 1e-12 vs DOP853: "
              f"{100 * h['vs_dop853']:.2e} %):")
        for tol, err in h["tol_rows"]:
            print(f"  tol = {tol:.0e}: {100 * err:.2e} %{'  <- used' if tol == h['tol'] else ''}")

    print("\n| measurement | value |")
    print("|---|---|")
    print(f"| SciPy baseline (lambdify + solve_ivp per 1 ms interval, rtol 1e-6), paper case, one "
          f"simulation | {t_base:.2f} s (error {100 * base_err:.3f} %) |")
    print(f"| ours, paper case, one simulation (dt = {chosen:g} s) | {1e3 * t_single:.2f} ms |")
    print(f"| ours, paper case, batch of {BATCH_ROWS} designs (+ uncontrolled references), "
          f"{threads} threads | {t_batch:.2f} s = {sims_batch:.0f} sims/s |")
    print(f"| the same batch: lane kernel ({vec['lanes']} designs per group, {vec.get('simd', 8)} float64 "
          f"SIMD lanes) / scalar "
          f"kernel (one design per thread) | {sims_batch:.0f} / {BATCH_ROWS / t_batch_scalar:.0f} sims/s "
          f"= {t_batch_scalar / t_batch:.2f}x |")
    print(f"| lane kernel's compiled group loop (inspect_asm of runtime.lanes._group and the model's rhs_lanes, actuator_force_lanes): packed float64 "
          f"instructions | {_vec_text(vec)} |")
    print(f"| ours vs SciPy per simulation, paper case: single / batch | {t_base / t_single:.0f}x / "
          f"{t_base * sims_batch:.0f}x |")
    print(f"| ours, fixed β, one simulation (dt = {fixed['dt']:g} s) | {1e3 * f_single:.2f} ms |")
    print(f"| ours, fixed β, batch of {f_rows} designs (β in [0.3, 0.7], ζ in [0.002, 0.02]) | "
          f"{fixed['t_batch']:.3f} s = {1e3 * f_batch:.3f} ms/sim |")
    if h is None:
        print(f"| heyoka, fixed β | {HEYOKA_MISSING} |")
    else:
        print(f"| heyoka taylor_adaptive_batch (SIMD batch {h['simd']}, tol {h['tol']:.0e}, "
              f"propagate_grid on 0.1 ms, peaks/RMS from the grid), {f_rows} designs, 1 thread | "
              f"{h['t_batch']:.3f} s = {1e3 * h['t_batch'] / f_rows:.3f} ms/sim (+ {h['compile_s']:.2f} s compile) |")
        print(f"| heyoka: propagate_grid without the stats / integration only (propagate_until, "
              f"no grid) | {1e3 * h['t_grid'] / f_rows:.3f} / {1e3 * h['t_integrate'] / f_rows:.3f} "
              f"ms/sim: the grid is {100 * (h['t_grid'] - h['t_integrate']) / h['t_batch']:.0f} %, "
              f"the stats (NumPy) {100 * (h['t_batch'] - h['t_grid']) / h['t_batch']:.0f} % of "
              f"heyoka's time |")
        print(f"| ours vs heyoka per simulation (heyoka's time / ours), fixed β: batch / single | "
              f"{h['t_batch'] / f_rows / f_batch:.1f}x / {h['t_batch'] / f_rows / f_single:.1f}x |")
    print(f"| flops per simulation: paper case (ODE {fl['ode'] / 1e6:.2f} M + STFT "
          f"{fl['stft'] / 1e6:.2f} M) / fixed β | {fl['total'] / 1e6:.2f} M / {f_fl / 1e6:.2f} M |")
    print(f"| SIMD FMA peak, one thread (Numba microkernel, 16 FMA chains per float64 element, "
          f"{asm}) | {zmm['gflops']:.1f} GFLOP/s zmm; {simd['default']['gflops']:.1f} GFLOP/s "
          f"default (ymm) |")
    print(f"| achieved, paper case: single / batch ({threads} threads) | {single_rate:.2f} / "
          f"{batch_rate:.2f} GFLOP/s = {100 * single_rate / peak1:.1f} % / "
          f"{100 * batch_rate / (threads * peak1):.1f} % of the SIMD FMA peak |")
    print(f"| achieved, fixed β: single / batch | {f_fl / f_single / 1e9:.2f} / "
          f"{f_fl / f_batch / 1e9:.2f} GFLOP/s = {100 * f_fl / f_single / 1e9 / peak1:.1f} % / "
          f"{100 * f_fl / f_batch / 1e9 / (threads * peak1):.1f} % of the SIMD FMA peak |")
    print(f"| scalar rate, one thread (4 FMA chains, measured now) | {scalar:.2f} GFLOP/s |")
    if len(t_threads) == 2:
        print(f"| paper case batch of {THREAD_ROWS}: 1 thread / 2 threads | {t_threads[1]:.2f} s / "
              f"{t_threads[2]:.2f} s = {t_threads[1] / t_threads[2]:.2f}x |")
    print(f"| time in the compiled kernel, simulate_batch: paper case {THREAD_ROWS} designs / fixed "
          f"β {f_rows} | {100 * share:.0f} % / {100 * fixed['kernel_share']:.0f} % (the rest: Python "
          f"— a template per group, the column-wise plans and off-tuning draws, packing, the result "
          f"table) |")
    print(f"| `sartmd sweep`, {SWEEP_ROWS} paper-case designs, whole command (subprocess) | "
          f"{t_sweep:.2f} s = {SWEEP_ROWS / t_sweep:.0f} sims/s |")
    print(f"| peak traced memory, batch of {MEMORY_SMALL_ROWS} / {BATCH_ROWS} designs; max RSS | "
          f"{peaks[0] / 2**20:.2f} / {peaks[1] / 2**20:.2f} MiB; {rss:.0f} MiB |")
    print(f"| `make derive` (subprocess, from energies to generated/) | {t_derive:.2f} s |")
    print(f"| import + first simulation, warm Numba cache (subprocess) | {t_first:.2f} s |")
    print(f"| first `sartmd simulate` of the paper case, empty Numba cache | {cold['simulate']:.1f} s "
          f"(target {COLD_TARGETS['simulate']:.0f} s: {_met(cold['simulate'] <= COLD_TARGETS['simulate'])}) |")
    print(f"| then a model's first run (its own entry points only; the kernels are compiled) | "
          f"{cold['model']:.1f} s (target {COLD_TARGETS['model']:.0f} s: "
          f"{_met(cold['model'] <= COLD_TARGETS['model'])}) |")
    print(f"| then the same `sartmd simulate`, warm | {cold['warm']:.2f} s |")
    print(f"| first `sartmd sweep` of {SWEEP_ROWS} designs, empty Numba cache | {cold['sweep']:.1f} s "
          f"(target {COLD_TARGETS['sweep']:.0f} s: {_met(cold['sweep'] <= COLD_TARGETS['sweep'])}) |")

    # --- the targets
    need = 5000 * fl["total"] / 1e9
    why_rate = (f"the lane kernel vectorizes the RK4 stages, the generated right-hand side and "
                f"actuator force, the actuator's limits and budget and the statistics "
                f"({t_batch_scalar / t_batch:.2f}x the scalar kernel; each lane's tuner updates "
                f"still run lane by lane, and the divisions and square roots of the model and the "
                f"peaks bound the vector units): {batch_rate:.2f} GFLOP/s = "
                f"{100 * batch_rate / (threads * peak1):.1f} % of the {threads}-thread SIMD FMA peak; "
                f"5000 sims/s needs {need:.1f} GFLOP/s = {100 * need / (threads * peak1):.0f} % of it "
                f"(ODE {100 * fl['ode'] / fl['total']:.0f} % of the flops, STFT "
                f"{100 * fl['stft'] / fl['total']:.0f} %), and {100 * (1 - share):.0f} % of the batch's "
                "time is Python outside the kernel")
    print("\nTargets:")
    print(f"- >= 5000 paper-case sims/s in a batch of >= 2000 designs: {sims_batch:.0f} sims/s — "
          f"{_met(sims_batch >= 5000)}" + ("" if sims_batch >= 5000 else
                                          f", {5000 / sims_batch:.1f}x short: {why_rate}"))
    ratio = t_base * sims_batch
    print(f"- >= 3000x the SciPy baseline per simulation: {ratio:.0f}x — {_met(ratio >= 3000)}"
          + ("" if ratio >= 3000 else f", {3000 / ratio:.1f}x short (same cause: the batch rate)"))
    if h is None:
        print(f"- >= 10x heyoka per simulation, fixed β: not measured ({HEYOKA_MISSING})")
    else:
        r = h["t_batch"] / f_rows / f_batch
        r_int = h["t_integrate"] / f_rows / f_batch
        print(f"- >= 10x heyoka per simulation, fixed β: {r:.1f}x — {_met(r >= 10)}"
              + ("" if r >= 10 else f", {10 / r:.1f}x short")
              + f" (as measured: heyoka's dense output on the 0.1 ms grid and the stats from it). "
              f"On the integration alone heyoka is {1 / r_int:.1f}x faster than ours "
              f"({1e3 * h['t_integrate'] / f_rows:.3f} vs {1e3 * f_batch:.3f} ms/sim): it takes "
              f"adaptive high-order steps (tol {h['tol']:.0e}) on {h['simd']} designs per SIMD "
              f"register, ours fixed-dt RK4 (dt = {fixed['dt']:g} s, {f_fl / 1e6:.2f} Mflop/sim) "
              f"in the lane kernel ({vec['lanes']} designs per group) at {f_fl / f_batch / 1e9:.2f} GFLOP/s; ours wins only by "
              "accumulating peaks and RMS inside its step loop")
    if len(t_threads) == 2:
        s2 = t_threads[1] / t_threads[2]
        print(f"- 2 threads >= 1.8x 1 thread: {s2:.2f}x — {_met(s2 >= 1.8)}"
              + ("" if s2 >= 1.8 else ": the Python part of simulate_batch "
                 f"({100 * (1 - share):.0f} % of its time with 2 threads: templates, column-wise "
                 "plans, off-tuning draws, pandas) runs on one thread; with the kernel's share s "
                 "measured at 2 threads, a kernel that scaled perfectly would bound the speed-up at "
                 f"1 + s = {1 + share:.2f}x (Amdahl)"))
    else:
        print("- 2 threads >= 1.8x 1 thread: not measured (one Numba thread here)")
    sw = SWEEP_ROWS / t_sweep
    print(f"- {SWEEP_ROWS}-design `sartmd sweep`, whole command with process start, >= 3000 sims/s: "
          f"{sw:.0f} sims/s — {_met(sw >= 3000)}" + ("" if sw >= 3000 else
          f", {3000 / sw:.1f}x short: the batch rate ({sims_batch:.0f} sims/s) plus process start, "
          f"imports and the Numba cache load ({t_sweep - SWEEP_ROWS / sims_batch:.1f} s of {t_sweep:.1f} s)"))
    flat = peaks[1] <= 1.5 * peaks[0] + 2**20
    print(f"- memory flat in the number of designs: {peaks[0] / 2**20:.2f} MiB at {MEMORY_SMALL_ROWS}, "
          f"{peaks[1] / 2**20:.2f} MiB at {BATCH_ROWS} — {_met(flat)}" + ("" if flat else
          f": {(peaks[1] - peaks[0]) / (BATCH_ROWS - MEMORY_SMALL_ROWS):.0f} B per design (the "
          "result table and per-row configurations grow with the rows)"))


def lane_vectorization(cfg) -> dict:
    """What LLVM made of the lane kernel for ``cfg``'s model, in this process's build (Numba's
    default CPU features, under which LLVM prefers 256-bit vectors on AVX-512 CPUs):
    `runtime.lanes.vector_report` counts by kind/register, the lane count, and the packed FMAs
    (none expected: without fast-math LLVM does not contract, which keeps every lane
    bit-identical to the scalar kernel)."""
    import pandas as pd

    from sartmd_sym import batch
    from sartmd_sym.runtime import lanes

    pk = batch._prepared_groups(pd.DataFrame({"absorber.mass": [cfg.absorber.mass]}), cfg, {})[0][2]
    L = lanes.GROUP
    cp = np.repeat(pk.CP[:1], L)
    args = (np.zeros((pk.X0.shape[1], L)), np.zeros((pk.P.shape[1], L)), cp, pk.E[0].copy(),
            np.zeros(0), np.repeat(pk.n_win[:1], L), np.repeat(pk.NOISE[:1], L, axis=0),
            np.repeat(pk.n_noise[:1], L), np.zeros((len(batch.core.stat_names(pk.model)), L)),
            np.zeros((batch.core.N_INFO, L)))
    counts = lanes.vector_report(int(pk.CP[0]["model"]), args)
    return {"lanes": L, "simd": lanes.LANES, "counts": counts}


def _vec_text(vec: dict) -> str:
    counts = vec["counts"]
    if not counts:
        return "none: the lane loops were NOT vectorized"
    by_reg: dict[str, int] = {}
    for key, k in counts.items():
        by_reg[key.split("/")[1]] = by_reg.get(key.split("/")[1], 0) + k
    wide = "zmm" if by_reg.get("zmm") else "ymm" if by_reg.get("ymm") else "xmm"
    fma = sum(k for key, k in counts.items() if key.startswith("fma/"))
    parts = ", ".join(f"{k} {key}" for key, k in sorted(counts.items(), key=lambda kv: -kv[1]))
    return (f"vectorized: {parts} ({wide} = {dict(zmm=8, ymm=4, xmm=2)[wide]} lanes per "
            f"instruction); packed FMA: {fma} (no contraction without fast-math: kept so every lane "
            "is bit-identical to the scalar kernel)")


def _numba_threads() -> int:
    import numba

    return numba.get_num_threads()


if __name__ == "__main__":
    sys.exit(main())
