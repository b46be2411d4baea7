"""Table 3's TMD primary row: which plausible variant of the paper's TMD case gives its numbers.

Our TMD case gives the primary x_max ≈ 0.101 cm against Table 3's 0.084 cm (+20 %), while the
TMD's absorber row matches. This module integrates the derived ``tmd_2dof`` equations (Lagrange's
equations of its energies, lambdified) under the machine start-up force of eqs 27-28 with
``scipy.integrate.solve_ivp`` (DOP853), independently of the toolkit's runtime, for every
combination of the case's uncertain choices:

- the primary's damping: ζ = 5 % (C = 2ζ√(K M) = 1570.8 N·s/m) or Table 2's C = 500 N·s/m;
- the excitation's tangential term −m_t r_t ω̇ cos φ: off or on;
- the excitation's phase: φ = ∫ω dt (eq 28 as reconstructed) or φ = ω(t) t (a common way of
  programming a sweep, which doubles the instantaneous frequency during the ramp);
- the TMD: as printed (5 kg, 123.37 kN/m, ζ = 0.5 %), Den Hartog's damping, Den Hartog's tuning
  and damping, ζ = 5 %, or a 1.54 kg TMD tuned to 25 Hz.

:func:`tmd_variants` returns the table; :func:`finding` states it as a verification finding.
It takes about 10-20 s (the integrations), so it is not called by ``run_checks``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
import sympy as sp
from scipy.integrate import solve_ivp

from sartmd_sym.derivations import paper
from sartmd_sym.derivations.symbols import P as P_sym

#: Output grid (s) and the integrator's tolerances.
DT = 2e-4
RTOL, ATOL = 1e-10, 1e-13
COLUMNS = ("x_max_cm", "x_rms_cm", "v_max_cm_s", "v_rms_cm_s", "a_max_cm_s2", "a_rms_cm_s2")
#: A variant "gives" a printed value within this relative difference (%).
CLOSE_PCT = 5.0


@dataclass(frozen=True)
class Variant:
    """One combination of the TMD case's choices (SI units)."""

    label: str
    primary_c: float
    tangential: bool
    phase: str  # "integral" (φ = ∫ω dt) or "omega_t" (φ = ω(t) t)
    m: float
    k: float
    c: float


@lru_cache(maxsize=None)
def _linear_system(name: str):
    """(params, M, C, K, f) of a derived model as functions of its parameters: M q̈ + C q̇ + K q = f P."""
    from sartmd_sym.derivations import energies
    from sartmd_sym.symbolic.lagrange import derive
    from sartmd_sym.symbolic.verification import plain

    d = derive(getattr(energies, name)())
    q = list(d.q)
    qd = [qi.diff() for qi in q]
    F = d.forcing
    mats = [d.mass_matrix, -F.jacobian(qd), -F.jacobian(q), F.diff(P_sym)]
    params = list(d.model.params)
    plain_params = [plain(p_) for p_ in params]
    fns = [sp.lambdify(plain_params, plain(A), "numpy") for A in mats]
    return tuple(p_.name for p_ in params), fns


def _matrices(name: str, values: dict):
    names, fns = _linear_system(name)
    args = [values[n] for n in names]
    return [np.atleast_2d(np.array(f(*args), dtype=float)) for f in fns]


def force(t, tangential=False, phase="integral", ex=None):
    """Machine start-up force P(t) = m_t r_t (ω² sin φ − T ω̇ cos φ) (N), eqs 27-28."""
    ex = ex or paper.EXCITATION_PRINTED
    t = np.asarray(t, dtype=float)
    a = 2 * math.pi * ex["alpha_t"]
    w_max = 2 * math.pi * ex["f_max"]
    ramp = t < ex["t_acc"]
    w = np.where(ramp, a * t, w_max)
    wd = np.where(ramp, a, 0.0)
    if phase == "integral":
        phi_acc = 0.5 * a * ex["t_acc"] ** 2
        phi = np.where(ramp, 0.5 * a * t**2, phi_acc + w_max * (t - ex["t_acc"]))
    elif phase == "omega_t":
        phi = w * t
    else:
        raise ValueError(f"phase must be 'integral' or 'omega_t', got {phase!r}")
    return ex["m_t"] * ex["r_t"] * (w**2 * np.sin(phi) - (1.0 if tangential else 0.0) * wd * np.cos(phi))


def simulate(name: str, values: dict, tangential=False, phase="integral"):
    """Integrate a derived linear model from rest under the start-up force; return t, q, q̇, q̈."""
    ex = paper.EXCITATION_PRINTED
    Mm, Cm, Km, f = _matrices(name, values)
    n = Mm.shape[0]
    Minv = np.linalg.inv(Mm)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ Km, -Minv @ Cm]])
    B = np.concatenate([np.zeros(n), (Minv @ f).ravel()])
    rhs = lambda t, z: A @ z + B * float(force(t, tangential, phase))  # noqa: E731
    t_grid = np.round(np.arange(0.0, ex["t_end"] + DT / 2, DT) / DT) * DT
    z = np.zeros(2 * n)
    pieces = []
    # the ramp ends at t_acc: integrate each side separately (ω̇ jumps there)
    for lo, hi in ((0.0, ex["t_acc"]), (ex["t_acc"], ex["t_end"])):
        sel = (t_grid >= lo) & (t_grid <= hi) if not pieces else (t_grid > lo) & (t_grid <= hi)
        sol = solve_ivp(rhs, (lo, hi), z, method="DOP853", t_eval=t_grid[sel], rtol=RTOL, atol=ATOL)
        pieces.append(sol.y)
        z = sol.y[:, -1]
    Z = np.concatenate(pieces, axis=1)
    P = force(t_grid, tangential, phase)
    acc = A[n:] @ Z + np.outer(B[n:], P)
    return t_grid, Z[:n], Z[n:], acc


def _stats(d, v, a) -> dict:
    rms = lambda s: float(np.sqrt(np.mean(s**2)))  # noqa: E731
    vals = (np.max(np.abs(d)), rms(d), np.max(np.abs(v)), rms(v), np.max(np.abs(a)), rms(a))
    return {c: 100.0 * float(x) for c, x in zip(COLUMNS, vals)}  # m → cm


def primary_values(primary_c: float) -> dict:
    t2 = paper.TABLE2_PRINTED
    return {"M_p": t2["primary_M"], "K_p": t2["primary_K"], "C_p": primary_c}


def variants() -> list[Variant]:
    """Every combination of the case's uncertain choices (see the module docstring)."""
    t2 = paper.TABLE2_PRINTED
    m0, k0, z0 = t2["tmd_M"], t2["tmd_K"], t2["tmd_zeta"]
    mu = m0 / t2["primary_M"]
    w_p = math.sqrt(t2["primary_K"] / t2["primary_M"])
    z_dh = math.sqrt(3 * mu / (8 * (1 + mu) ** 3))  # Den Hartog's optimal damping ratio
    k_dh = m0 * (w_p / (1 + mu)) ** 2  # Den Hartog's optimal tuning f = 1/(1 + μ)
    m_small = t2["sartmd_M"]
    k_small = m_small * (2 * math.pi * 25.0) ** 2
    tmds = (
        ("TMD as printed (5 kg, ζ 0.5 %)", m0, k0, 2 * z0 * math.sqrt(k0 * m0)),
        (f"Den Hartog damping (ζ {100 * z_dh:.1f} %)", m0, k0, 2 * z_dh * math.sqrt(k0 * m0)),
        ("Den Hartog tuning + damping", m0, k_dh, 2 * z_dh * math.sqrt(k_dh * m0)),
        ("TMD ζ = 5 %", m0, k0, 2 * 0.05 * math.sqrt(k0 * m0)),
        (f"{m_small} kg TMD at 25 Hz (ζ 0.5 %)", m_small, k_small, 2 * z0 * math.sqrt(k_small * m_small)),
    )
    c_zeta = 2 * t2["primary_zeta"] * math.sqrt(t2["primary_K"] * t2["primary_M"])
    out = []
    for c_label, c_p in (("ζ_p 5 %", c_zeta), (f"C_p {t2['primary_C']:g}", t2["primary_C"])):
        for tangential in (False, True):
            for phase in ("integral", "omega_t"):
                for tmd_label, m_, k_, c_ in tmds:
                    label = (f"{tmd_label}, {c_label}, tangential {'on' if tangential else 'off'}, "
                             f"φ = {'∫ω dt' if phase == 'integral' else 'ω t'}")
                    out.append(Variant(label, c_p, tangential, phase, m_, k_, c_))
    return out


def _pct(ours: float, printed: float) -> float:
    return 100.0 * (ours / printed - 1.0)


def tmd_variants(selection: list[Variant] | None = None) -> list[dict]:
    """The table: for every variant (default: all of ``variants()``), the primary's and the
    stroke's Table 3 columns and their % difference from the printed TMD rows (the absorber's
    x_max against the corrected 0.64 cm)."""
    t3 = paper.TABLE3_PRINTED["tmd"]
    printed_abs = [0.64] + list(t3["absorber"][1:])  # the dropped digit of 0.064 restored
    rows = []
    for var in (variants() if selection is None else selection):
        vals = primary_values(var.primary_c) | {"m": var.m, "k": var.k, "c": var.c}
        t, q, qd, qdd = simulate("tmd_2dof", vals, var.tangential, var.phase)
        prim = _stats(q[0], qd[0], qdd[0])
        stroke = _stats(q[1], qd[1], qdd[1])
        after = t >= paper.EXCITATION_PRINTED["t_acc"]  # the constant-frequency part only
        prim_after = _stats(q[0][after], qd[0][after], qdd[0][after])
        rows.append({
            "variant": var.label, "primary_c": var.primary_c, "tangential": var.tangential,
            "phase": var.phase, "m": var.m, "k": var.k, "c": var.c,
            "primary": prim, "absorber": stroke, "t_x_max": float(t[np.argmax(np.abs(q[0]))]),
            "primary_after_ramp": prim_after,
            "primary_after_ramp_pct": {c: _pct(prim_after[c], p) for c, p in zip(COLUMNS, t3["primary"])},
            "primary_pct": {c: _pct(prim[c], p) for c, p in zip(COLUMNS, t3["primary"])},
            "absorber_pct": {c: _pct(stroke[c], p) for c, p in zip(COLUMNS, printed_abs)},
        })
    return rows


def uncontrolled(primary_c: float, tangential=False, phase="integral") -> dict:
    """The bare primary's Table 3 columns under the same force (the integrator's own check)."""
    _, q, qd, qdd = simulate("primary_sdof", primary_values(primary_c), tangential, phase)
    return _stats(q[0], qd[0], qdd[0])


def finding(rows: list[dict] | None = None):
    """The variants' result as a verification :class:`~sartmd_sym.symbolic.verification.Finding`."""
    from sartmd_sym.symbolic.verification import Finding

    rows = rows if rows is not None else tmd_variants()
    t3 = paper.TABLE3_PRINTED
    base = rows[0]
    unc = uncontrolled(base["primary_c"])
    unc_pct = _pct(unc["x_max_cm"], t3["uncontrolled"]["primary"][0])
    worst = lambda r, block: max(abs(v) for v in r[f"{block}_pct"].values())  # noqa: E731
    close = [r for r in rows if abs(r["primary_pct"]["x_max_cm"]) <= CLOSE_PCT]
    both = [r for r in close if worst(r, "absorber") <= CLOSE_PCT * 2]
    best = min(rows, key=lambda r: abs(r["primary_pct"]["x_max_cm"]))
    best_all = min(rows, key=lambda r: max(worst(r, "primary"), worst(r, "absorber")))

    def describe(r):
        p_, a_ = r["primary"], r["absorber"]
        return (f"[{r['variant']}]: primary x_max {p_['x_max_cm']:.4f} cm ({r['primary_pct']['x_max_cm']:+.1f} %), "
                f"x_rms {p_['x_rms_cm']:.4f} ({r['primary_pct']['x_rms_cm']:+.1f} %), "
                f"v_max {p_['v_max_cm_s']:.2f} ({r['primary_pct']['v_max_cm_s']:+.1f} %), "
                f"a_max {p_['a_max_cm_s2']:.0f} ({r['primary_pct']['a_max_cm_s2']:+.1f} %); "
                f"stroke x_rms {a_['x_rms_cm']:.4f} cm ({r['absorber_pct']['x_rms_cm']:+.1f} %), "
                f"worst absorber column {worst(r, 'absorber'):.1f} %")

    xs = [r["primary"]["x_max_cm"] for r in rows]
    after_ok = [c for c in COLUMNS if abs(base["primary_after_ramp_pct"][c]) <= 1.0]
    key = lambda r: (r["primary_c"], r["phase"], r["m"], r["k"], r["c"])  # noqa: E731
    by_key = {(key(r), r["tangential"]): r["primary"]["x_max_cm"] for r in rows}
    tangential_effect = max((abs(by_key[(kk, True)] / by_key[(kk, False)] - 1) * 100
                             for kk, tg in by_key if tg is False and (kk, True) in by_key), default=0.0)
    text = (
        f"DOP853 of the derived tmd_2dof equations (rtol {RTOL:g}, output every {DT:g} s, "
        f"{paper.EXCITATION_PRINTED['t_end']:g} s), {len(rows)} variants "
        "(primary damping ζ = 5 % or C = 500 N·s/m × tangential term off/on × phase ∫ω dt or ω t × "
        "TMD as printed, Den Hartog damping, Den Hartog tuning + damping, ζ_TMD = 5 %, 1.54 kg). "
        f"Check of the integrator: the uncontrolled primary gives x_max = {unc['x_max_cm']:.4f} cm "
        f"({unc_pct:+.1f} % from the printed {t3['uncontrolled']['primary'][0]}), x_rms = "
        f"{unc['x_rms_cm']:.4f} cm ({_pct(unc['x_rms_cm'], t3['uncontrolled']['primary'][1]):+.1f} % from "
        f"{t3['uncontrolled']['primary'][1]}). "
        f"Baseline — {describe(base)}. Over all variants the primary's x_max spans "
        f"{min(xs):.4f}–{max(xs):.4f} cm (printed {t3['tmd']['primary'][0]}). "
        f"Closest x_max — {describe(best)}. Closest overall (worst column of both rows) — "
        f"{describe(best_all)}. "
        + (f"{len(close)} variant(s) give x_max within {CLOSE_PCT:g} %"
           + (f", of which {len(both)} keep every absorber column within {2 * CLOSE_PCT:g} %"
              if close else "") + "." if close else
           f"No variant gives the printed x_max within {CLOSE_PCT:g} %.")
        + (" They are: " + "; ".join(f"[{r['variant']}]" for r in close) + "." if close else "")
        + f" The tangential term changes the primary's x_max by at most {tangential_effect:.2f} %. "
        + ("No variant gives the printed primary x_max while keeping the absorber row (which the "
           "case as printed matches): the +20 % is not explained by any of these choices."
           if not both else "Variants that give both: "
           + "; ".join(f"[{r['variant']}]" for r in both) + ".")
        + f" The baseline's x_max falls at t = {base['t_x_max']:.3f} s, during the ramp (t_acc = "
        f"{paper.EXCITATION_PRINTED['t_acc']:g} s); over t ≥ t_acc alone its primary gives "
        + ", ".join(f"{c.split('_')[0]}_{c.split('_')[1]} {base['primary_after_ramp'][c]:.4g} "
                    f"({base['primary_after_ramp_pct'][c]:+.1f} %)" for c in COLUMNS)
        + f": within 1 % of the printed {', '.join(after_ok) or 'none'}, but not "
        f"{', '.join(c for c in COLUMNS if c not in after_ok)} (the absorber's and the uncontrolled "
        "RMS match over the whole record), so no single window explains the row either.")
    return Finding("Table 3's TMD primary row (x_max 0.084 cm) against variants of the TMD case", text)


if __name__ == "__main__":  # pragma: no cover
    import time

    t0 = time.time()
    rows = tmd_variants()
    for r in rows:
        print(f"{r['variant']:<80} x_max {r['primary']['x_max_cm']:.4f} ({r['primary_pct']['x_max_cm']:+6.1f} %)  "
              f"x_rms {r['primary']['x_rms_cm']:.4f} ({r['primary_pct']['x_rms_cm']:+6.1f} %)  "
              f"stroke rms {r['absorber']['x_rms_cm']:.4f} ({r['absorber_pct']['x_rms_cm']:+6.1f} %)")
    print(finding(rows).text)
    print(f"{time.time() - t0:.1f} s")
