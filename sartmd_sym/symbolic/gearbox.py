"""The planetary gearbox: Willis' equation (16) solved for the configurations of Table 1.

Willis: (ω_s − ω_c)/(ω_r − ω_c) = −n_r/n_s. Holding one member fixed and naming a driver and a
driven member leaves one speed ratio. Two conventions are in use and the paper mixes them:
``"driven/driver"`` (how its text defines r_g, eq 17) and ``"driver/driven"``.
"""

from __future__ import annotations

import numpy as np
import sympy as sp

from sartmd_sym.derivations.paper import EQ16_WILLIS, TABLE1
from sartmd_sym.derivations.symbols import n_r, n_s, w_c, w_r, w_s

MEMBERS = {"sun": w_s, "carrier": w_c, "ring": w_r}
CONVENTIONS = ("driven/driver", "driver/driven")


def speed_ratio(config: str, convention: str) -> sp.Expr:
    """Speed ratio of Table 1's configuration ``config`` under ``convention``."""
    if convention not in CONVENTIONS:
        raise ValueError(f"convention must be one of {CONVENTIONS}, got {convention!r}")
    cfg = TABLE1[config]
    if cfg["fixed"] is None:  # direct drive: two members locked, so Willis forces all three equal
        return sp.S.One
    eq = EQ16_WILLIS.subs(MEMBERS[cfg["fixed"]], 0)
    (driven,) = sp.solve(eq, MEMBERS[cfg["driven"]])
    ratio = sp.simplify(driven / MEMBERS[cfg["driver"]])
    return ratio if convention == "driven/driver" else sp.simplify(1 / ratio)


def tooth_samples(n: int = 200, seed: int = 16) -> tuple[np.ndarray, np.ndarray]:
    """Seeded feasible tooth counts: n_s in 12..60, planets n_p in 12..40, n_r = n_s + 2 n_p."""
    rng = np.random.default_rng(seed)
    ns = rng.integers(12, 61, n).astype(float)
    npl = rng.integers(12, 41, n).astype(float)
    return ns, ns + 2 * npl


def range_violation(values: np.ndarray, lo, hi) -> float:
    """Largest distance of ``values`` outside the interval [lo, hi] (0 when all inside)."""
    lo = -np.inf if lo == -sp.oo else float(lo)
    hi = np.inf if hi == sp.oo else float(hi)
    below = np.where(values < lo, lo - values, 0.0)
    above = np.where(values > hi, values - hi, 0.0)
    return float(np.max(np.maximum(below, above)))


def evaluate(ratio: sp.Expr, ns: np.ndarray, nr: np.ndarray) -> np.ndarray:
    f = sp.lambdify((n_s, n_r), ratio, "numpy")
    return np.broadcast_to(np.asarray(f(ns, nr), dtype=float), ns.shape)
