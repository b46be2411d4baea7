"""Section 4's parametric study from the derived expressions, and a performance map by batch.

- :func:`mass_ratio_curves` (the paper's Fig 5): φ = M / M_TMD = M / M̄(β) at equal K and
  frequency, for several r_g — from the *derived* effective mass (Lagrange), not eq 18.
- :func:`frequency_curves` (Fig 6): ω_nd = ω_n / √(K/M) = √(M / M̄(β)).
- :func:`performance_map`: PI_d,max and the absorber stroke over r_g × β range × physical mass,
  for both couplings, through :func:`sartmd_sym.batch.simulate_batch`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np


def _derived_mbar_over_m():
    """M̄/M as a numpy function of (r_g, β), from the derived SARTMD equations (M1 = M2 = M/2)."""
    import sympy as sp

    from sartmd_sym.derivations import paper
    from sartmd_sym.derivations.energies import sartmd
    from sartmd_sym.derivations.symbols import M, r_g
    from sartmd_sym.symbolic.lagrange import derive
    from sartmd_sym.symbolic.verification import plain, to_beta_form

    d = derive(sartmd())
    mbar = to_beta_form(d.mass_matrix[0, 0].subs(paper.SPECIAL_CASE))
    expr = plain(sp.simplify(mbar / M))
    beta = next(s for s in expr.free_symbols if s.name == "beta")
    return sp.lambdify((r_g, beta), expr, "numpy")


def mass_ratio_curves(gear_ratios=(1, 2, 3, 4, 5, 6, 8, 10), betas=None):
    """DataFrame with columns r_g, beta, phi (-): the SARTMD-to-TMD mass ratio (Fig 5), for the
    ``gear_ratios`` r_g (-) and radius ratios ``betas`` (-; default 0.05-2.0)."""
    import pandas as pd

    betas = np.linspace(0.05, 2.0, 196) if betas is None else np.asarray(betas, dtype=float)
    f = _derived_mbar_over_m()
    rows = [pd.DataFrame({"r_g": float(g), "beta": betas, "phi": 1.0 / f(float(g), betas)})
            for g in gear_ratios]
    return pd.concat(rows, ignore_index=True)


def frequency_curves(gear_ratios=(1, 2, 3, 4, 5), betas=None):
    """DataFrame with columns r_g, beta, omega_nd (-): ω_n/√(K/M) (Fig 6), for the
    ``gear_ratios`` (-) and ``betas`` (-) as in :func:`mass_ratio_curves`."""
    df = mass_ratio_curves(gear_ratios, betas)
    df["omega_nd"] = np.sqrt(df.pop("phi"))
    return df


def _curve_plot(df, ycol, ylabel, title, path: Path) -> Path:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7, 4.5), dpi=150, layout="constrained")
    ax = fig.subplots()
    for g, part in df.groupby("r_g"):
        ax.plot(part["beta"], part[ycol], label=f"r_g = {g:g}")
    ax.set_xlabel("radius ratio β = R2/R1 (-)")
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    ax.axvspan(0.2, 0.8, color="0.9", zorder=0, label="recommended β range")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8, ncol=2)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path


def plot_mass_ratio(df, path: Path) -> Path:
    """Fig 5: plot the DataFrame ``df`` of :func:`mass_ratio_curves` into the PNG ``path``."""
    return _curve_plot(df, "phi", "mass ratio φ = M_SARTMD / M_TMD (-)",
                       "Fig 5: SARTMD mass needed for the TMD's frequency and stiffness", path)


def plot_frequency(df, path: Path) -> Path:
    """Fig 6: plot the DataFrame ``df`` of :func:`frequency_curves` into the PNG ``path``."""
    return _curve_plot(df, "omega_nd", "ω_nd = ω_n / √(K/M) (-)",
                       "Fig 6: dimensionless frequency against β", path)


def performance_map(base, gear_ratios=(2, 3, 4, 5), beta_ranges=((0.2, 0.6), (0.3, 0.7), (0.4, 0.8)),
                    masses=(1.0, 1.54, 2.5), couplings=("inertial", "rack_on_primary"), **batch_kw):
    """Batch-simulate every combination; return the batch DataFrame with design columns.

    Parameters
    ----------
    base : Config
        The case every design overrides (the paper's by default in the notebooks).
    gear_ratios : sequence of float
        r_g values (-).
    beta_ranges : sequence of (float, float)
        (β_min, β_max) pairs (-).
    masses : sequence of float
        Physical SARTMD mass M (kg).
    couplings : sequence of str
        ``"inertial"`` and/or ``"rack_on_primary"``.
    **batch_kw
        Passed to :func:`sartmd_sym.batch.simulate_batch`.
    """
    import pandas as pd

    from sartmd_sym.batch import simulate_batch

    rows = [{"absorber.coupling": c, "absorber.gear_ratio": float(g), "absorber.beta_min": lo,
             "absorber.beta_max": hi, "absorber.mass": float(m)}
            for c in couplings for g in gear_ratios for lo, hi in beta_ranges for m in masses]
    return simulate_batch(pd.DataFrame(rows), base, **batch_kw)


def plot_performance_map(df, path: Path) -> Path:
    """PI_d,max and absorber stroke against r_g, one panel per coupling and β range: the
    DataFrame ``df`` of :func:`performance_map` into the PNG ``path``."""
    from matplotlib.figure import Figure

    couplings = list(dict.fromkeys(df["absorber.coupling"]))
    ranges = list(dict.fromkeys(zip(df["absorber.beta_min"], df["absorber.beta_max"])))
    fig = Figure(figsize=(4 * len(ranges), 3.2 * 2 * len(couplings)), dpi=120, layout="constrained")
    axes = fig.subplots(2 * len(couplings), len(ranges), squeeze=False)
    for i, c in enumerate(couplings):
        for j, (lo, hi) in enumerate(ranges):
            part = df[(df["absorber.coupling"] == c) & (df["absorber.beta_min"] == lo)
                      & (df["absorber.beta_max"] == hi)]
            for m, sub in part.groupby("absorber.mass"):
                sub = sub.sort_values("absorber.gear_ratio")
                axes[2 * i, j].plot(sub["absorber.gear_ratio"], sub["pi.d_max"], "o-", label=f"M = {m:g} kg")
                axes[2 * i + 1, j].plot(sub["absorber.gear_ratio"], sub["absorber.x_max_cm"], "s--",
                                        label=f"M = {m:g} kg")
            axes[2 * i, j].set_title(f"{c}, β {lo:g}–{hi:g}", fontsize=9)
            axes[2 * i, j].set_ylabel("PI_d,max (-)")
            axes[2 * i + 1, j].set_ylabel("stroke max (cm)")
            axes[2 * i + 1, j].set_xlabel("gear ratio r_g (-)")
            for ax in (axes[2 * i, j], axes[2 * i + 1, j]):
                ax.grid(True, alpha=0.3)
                ax.legend(fontsize=7)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    return path
