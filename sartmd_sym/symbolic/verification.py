"""The paper's hand equations against the equations Lagrange gives from the energies.

Each check is done three ways:

1. symbolically — the residual is simplified (``cancel``) and must be exactly zero to match;
   for an equation of motion the residual is M q̈_hand − F, the derived equations evaluated on
   the accelerations the hand equations give (N), which is zero iff the two agree;
2. numerically — the largest relative difference at ``N_POINTS`` seeded random points, drawn at
   the paper case's physical scale (``PHYSICAL_RANGES``: β in [0.3, 0.7], β̇ within the
   actuator's 5 1/s, Table 2's masses and stiffnesses), so a printed residual means something;
3. for every equation of motion, the power balance — dE/dt − (P_ext + P_diss + P_act) along the
   hand equations' motion, measured with the energies (W), relative to the size of the terms.

A mismatch is a finding, reported with both forms and a note. A check whose symbolic and
numeric verdicts disagree is *inconclusive*: the CLI then exits 1.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import sympy as sp
from sympy.core.function import AppliedUndef
from sympy.physics.mechanics import dynamicsymbols, msubs
from sympy.physics.vector.printing import vlatex

from sartmd_sym.derivations import paper
from sartmd_sym.derivations.symbols import (
    C, C_p, K, K_p, M, M_p, Mbar, R1, R2, beta, c, k, m, n_r, omega_p, r_g, u, x,
)
from sartmd_sym.symbolic import gearbox
from sartmd_sym.symbolic.lagrange import DerivedModel

t = dynamicsymbols._t
N_POINTS = 200
SEED = 20250614
MATCH_TOL = 1e-9
#: The exact-equivalence rows compare FRFs: they must agree to this relative difference.
EQUIVALENCE_TOL = 1e-10
IDS = ("eq6", "eq7", "eq11", "eq12", "eq13", "eq14", "eq15", "eq17-A", "eq17-B", "eq17-C",
       "eq17-D", "eq18", "eq19", "eq31", "eq32", "2dof-paper-vs-inertial",
       "2dof-paper-vs-rack_on_primary", "2dof-hybrid-reading", "rack-equivalent-tmd",
       "inertial-equivalent-tmd")
#: The 2-DOF equations the checks call "the paper's": eqs 20-25 were images.
READING = "reconstructed reading of eqs 20–25"


@dataclass(frozen=True)
class CheckResult:
    """Outcome of one hand-vs-derived comparison.

    Attributes
    ----------
    id, title : str
        Identifier (``"eq11"``) and a one-line description.
    status : str
        ``"match"``, ``"mismatch"`` or ``"inconclusive"``.
    symbolic_residual : str
        The simplified residual (``"0"`` for a match).
    max_numeric_residual : float
        Largest relative residual over the random points (dimensionless).
    note : str
        What the residual means, in plain words.
    hand_latex, derived_latex : str
        The two sides, in LaTeX.
    power_residual : float or None
        Largest relative power-balance residual (equations of motion only).
    residual_latex : str
        The symbolic residual in LaTeX (what ``generated/verification.md`` prints).
    hand_label : str
        What the ``hand_latex`` side is (the report's label for it).
    """

    id: str
    title: str
    status: str
    symbolic_residual: str
    max_numeric_residual: float
    note: str
    hand_latex: str
    derived_latex: str
    power_residual: float | None = None
    residual_latex: str = ""
    hand_label: str = "Paper (hand)"

    def as_json(self) -> dict:
        return {"id": self.id, "title": self.title, "status": self.status,
                "symbolic_residual": self.symbolic_residual,
                "max_numeric_residual": self.max_numeric_residual, "note": self.note,
                "power_balance_residual": self.power_residual}


@dataclass(frozen=True)
class Finding:
    """A computed fact the report states (with the numbers it rests on)."""

    title: str
    text: str


@dataclass(frozen=True)
class Report:
    checks: tuple[CheckResult, ...]
    findings: tuple[Finding, ...] = field(default=())

    @property
    def ok(self) -> bool:
        return all(c.status in ("match", "mismatch") for c in self.checks)


# --- symbol plumbing ----------------------------------------------------------------------------

def plain(expr):
    """Replace functions of time and their derivatives by plain symbols (``u_dot``...)."""
    expr = sp.sympify(expr)
    mapping = {}
    for d in sorted(expr.atoms(sp.Derivative), key=lambda d: -d.derivative_count):
        mapping[d] = sp.Symbol(d.expr.func.__name__ + "_dot" * d.derivative_count, real=True)
    for f in expr.atoms(AppliedUndef):
        name = f.func.__name__
        mapping[f] = sp.Symbol(name, positive=True) if name in ("R2", "beta") else sp.Symbol(name, real=True)
    return msubs(expr, mapping) if mapping else expr


#: Functions of time, by name: what ``plain`` symbols stand for (see ``unplain``).
_TIME_FUNCTIONS = ("u0", "theta0", "u", "theta1", "theta2", "x", "y", "P", "R2", "beta")


def unplain(expr):
    """The inverse of ``plain``: ``u_dot`` back to u̇(t), so that LaTeX prints dots."""
    expr = sp.sympify(expr)
    mapping = {}
    for s in expr.free_symbols:
        base, order = s.name, 0
        while base.endswith("_dot"):
            base, order = base[: -len("_dot")], order + 1
        if base in _TIME_FUNCTIONS:
            f = dynamicsymbols(base)
            mapping[s] = f.diff(t, order) if order else f
    return expr.xreplace(mapping)


def to_r2_form(expr):
    """The paper writes β = R2/R1; the energies use R2(t). Express β, β̇ through R2, Ṙ2."""
    return msubs(sp.sympify(expr), {beta.diff(t): R2.diff(t) / R1, beta: R2 / R1})


def to_beta_form(expr):
    return msubs(sp.sympify(expr), {R2.diff(t): R1 * beta.diff(t), R2: R1 * beta})


#: Where the random points lie: the paper's case (Table 2) and its motion (Table 3), so that a
#: printed residual is one at physical scale. ``name: (law, a, b)``: ``"log"`` log-uniform in
#: [a, b], ``"uniform"`` uniform in [a, b], ``"normal"`` N(0, a²). SI units.
PHYSICAL_RANGES = {
    "beta": ("uniform", 0.3, 0.7), "beta_dot": ("uniform", -5.0, 5.0),  # actuator rate 5 1/s
    "R1": ("log", 0.05, 0.2), "R": ("log", 0.05, 0.2), "r_g": ("uniform", 2.0, 5.0),
    "M": ("log", 1.54 / 1.5, 1.54 * 1.5), "M1": ("log", 0.77 / 1.5, 0.77 * 1.5),
    "M2": ("log", 0.77 / 1.5, 0.77 * 1.5), "M_case": ("uniform", 0.01, 0.5),
    "K": ("log", 123.37e3 / 1.5, 123.37e3 * 1.5), "C": ("log", 2.0, 10.0),
    "M_p": ("log", 100.0 / 1.5, 100.0 * 1.5), "K_p": ("log", 2467.42e3 / 1.5, 2467.42e3 * 1.5),
    "C_p": ("log", 400.0, 2000.0),
    "m": ("log", 5.0 / 1.5, 5.0 * 1.5), "k": ("log", 123.37e3 / 1.5, 123.37e3 * 1.5),
    "c": ("log", 2.0, 20.0),
    "omega_p": ("uniform", 2 * math.pi * 19.8, 2 * math.pi * 32.1),
    "P": ("normal", 500.0, None),  # m_t r_t ω² = 0.1 · 0.2 · (2π 25)² ≈ 490 N
    "x": ("normal", 1e-3, None), "u": ("normal", 1e-3, None), "u0": ("normal", 1e-3, None),
    "y": ("normal", 1e-3, None),
    "x_dot": ("normal", 0.3, None), "u0_dot": ("normal", 0.3, None),
    "u_dot": ("normal", 1.0, None), "y_dot": ("normal", 1.0, None),
    "x_dot_dot": ("normal", 50.0, None), "u_dot_dot": ("normal", 150.0, None),
}
#: Ranges drawn after ``PHYSICAL_RANGES`` (so the earlier points are unchanged): the radius
#: actuator's own inertia (``absorber.radial_inertia``, ``ring_mass``), β̈ of the lag up to β̇_max/τ = 5/0.02. The rim masses'
#: radial energy and the ring are off (0) at these points: the paper's T has neither, and they
#: enter no equation of motion (R2 is prescribed); ``lagrange.derive`` checks their power balance.
LATER_RANGES = {
    "beta_dot_dot": ("uniform", -250.0, 250.0), "iota_rad": ("uniform", 0.0, 0.0),
    "m_ring": ("uniform", 0.0, 0.0), "lambda_link": ("log", 0.5, 2.0),
}
#: Symbols sampled through others: R2 = β R1 and Ṙ2 = β̇ R1 keep β in its range.
DEPENDENT = {"R2": lambda v: v["beta"] * v["R1"], "R2_dot": lambda v: v["beta_dot"] * v["R1"],
             "R2_dot_dot": lambda v: v["beta_dot_dot"] * v["R1"]}


def _draw(rng, law, a, b, n):
    if law == "log":
        return np.exp(rng.uniform(np.log(a), np.log(b), n))
    if law == "uniform":
        return rng.uniform(a, b, n)
    return a * rng.standard_normal(n)


def _sample(symbols, rng, n, overrides=None):
    """Seeded random values at physical scale (``PHYSICAL_RANGES``) for ``symbols``.

    Every range is drawn, in name order, whatever the symbols, so a point does not depend on which
    symbols an expression happens to contain. ``overrides`` maps a name to
    ``f(rng, values_by_name, n)``.
    """
    overrides = overrides or {}
    base = {name: _draw(rng, *PHYSICAL_RANGES[name], n) for name in sorted(PHYSICAL_RANGES)}
    base.update({name: _draw(rng, *LATER_RANGES[name], n) for name in sorted(LATER_RANGES)})
    for name, f in DEPENDENT.items():
        base[name] = f(base)
    for name in sorted(overrides):
        base[name] = overrides[name](rng, base, n)
    values = {}
    for s in symbols:
        if s.name not in base:
            raise KeyError(f"symbol {s.name!r} has no physical range (PHYSICAL_RANGES)")
        values[s] = base[s.name]
    return values


def _evaluate(expr, values, n):
    syms = sorted(values, key=lambda s: s.name)
    f = sp.lambdify(syms, expr, "numpy")
    return np.broadcast_to(np.asarray(f(*[values[s] for s in syms]), dtype=float), (n,))


def _latex(expr) -> str:
    """LaTeX with dots for time derivatives (ẋ as \\dot{x})."""
    return vlatex(expr)


def tex(expr) -> str:
    """An expression inline in prose: ``$…$`` LaTeX (never SymPy's ``**`` syntax)."""
    return f"${_latex(expr)}$"


def beta_form(expr):
    """An expression (or matrix) in the paper's β form (R2 = β R1), cancelled and factored."""
    e = to_beta_form(expr)
    tidy = lambda z: sp.factor(sp.cancel(z))  # noqa: E731
    return e.applyfunc(tidy) if isinstance(e, sp.MatrixBase) else tidy(e)


def beta_tex(expr) -> str:
    """``tex`` of ``beta_form(expr)``."""
    return tex(beta_form(expr))


def _status(symbolic_zero: bool, numeric: float, tol: float = MATCH_TOL) -> str:
    numeric_zero = numeric < tol
    if symbolic_zero and numeric_zero:
        return "match"
    if not symbolic_zero and not numeric_zero:
        return "mismatch"
    return "inconclusive"


# --- scalar expressions -------------------------------------------------------------------------

def check_expression(cid, title, hand, derived, note_match, note_mismatch, overrides=None):
    hand_p, der_p = plain(to_r2_form(hand)), plain(to_r2_form(derived))
    residual = sp.simplify(hand_p - der_p)
    syms = (hand_p.free_symbols | der_p.free_symbols)
    rng = np.random.default_rng(SEED)
    vals = _sample(syms, rng, N_POINTS, overrides)
    h, d = _evaluate(hand_p, vals, N_POINTS), _evaluate(der_p, vals, N_POINTS)
    rel = float(np.max(np.abs(h - d) / np.maximum(np.maximum(np.abs(h), np.abs(d)), 1e-300)))
    status = _status(residual == 0, rel)
    note = note_match if status == "match" else note_mismatch
    return CheckResult(cid, title, status, str(residual), rel, note, _latex(hand), _latex(derived),
                       residual_latex=_latex(unplain(residual)))


# --- equations of motion ------------------------------------------------------------------------

@dataclass(frozen=True)
class Equations:
    """M q̈ = F with the energy terms, for the derived side of a comparison."""

    q: tuple
    M: sp.Matrix
    F: sp.Matrix
    E: sp.Expr
    P_sum: sp.Expr

    @classmethod
    def from_derived(cls, d: DerivedModel, subs=None) -> "Equations":
        subs = subs or {}
        g = d.model.ground  # the paper's ground is fixed: x_g ≡ 0 (its derivatives first)
        ground = {g.diff(t, 2): 0, g.diff(t): 0, g: 0} if g is not None else {}
        app = lambda e: sp.sympify(e).subs(ground).subs(subs)  # noqa: E731
        return cls(d.q, d.mass_matrix.applyfunc(app), d.forcing.applyfunc(app),
                   app(d.T + d.U), app(d.P_ext + d.P_diss + d.P_act))


def hand_accelerations(eqs, q, coordinates=None):
    """Solve the hand equations for q̈ (in the derived coordinates q)."""
    exprs = []
    for eq in eqs:
        e = to_r2_form(eq.lhs - eq.rhs)
        if coordinates:
            repl = {}
            for old, new in coordinates.items():
                repl[old.diff(t, 2)] = new.diff(t, 2)
                repl[old.diff(t)] = new.diff(t)
            e = msubs(e, repl).subs(coordinates)
        exprs.append(sp.expand(e))
    qdd = [qi.diff(t, 2) for qi in q]
    Mh = sp.Matrix([[sp.diff(e, a) for a in qdd] for e in exprs])
    Fh = sp.Matrix([-e.subs({a: 0 for a in qdd}) for e in exprs])
    return Mh.LUsolve(Fh).applyfunc(sp.cancel), Mh, Fh


def check_motion(cid, title, hand_eqs, eqs: Equations, coordinates=None, notes=None, *,
                 energies=True, hand_label="Paper (hand)"):
    """Compare an equation set with the derived one: accelerations, force and power residuals.

    ``energies=False`` when ``eqs`` is not one model's (no power balance to measure with).
    """
    n = len(eqs.q)
    qdd_h, Mh, Fh = hand_accelerations(hand_eqs, eqs.q, coordinates)
    force_res = (eqs.M * qdd_h - eqs.F).applyfunc(sp.cancel)
    qd = sp.Matrix([qi.diff(t) for qi in eqs.q])
    power_res = sp.cancel((qd.T * force_res)[0, 0])
    symbolic_zero = all(r == 0 for r in force_res)

    # numeric: relative difference of accelerations, and of the power balance
    items = [plain(e) for e in list(eqs.M) + list(eqs.F) + list(Mh) + list(Fh)]
    syms = set().union(*[e.free_symbols for e in items + [plain(eqs.P_sum)]])
    rng = np.random.default_rng(SEED)
    vals = _sample(syms, rng, N_POINTS)
    ev = [_evaluate(e, vals, N_POINTS) for e in items]
    Mn = np.stack(ev[: n * n], axis=-1).reshape(N_POINTS, n, n)
    Fn = np.stack(ev[n * n: n * n + n], axis=-1)
    Mhn = np.stack(ev[n * n + n: 2 * n * n + n], axis=-1).reshape(N_POINTS, n, n)
    Fhn = np.stack(ev[2 * n * n + n:], axis=-1)
    a = np.linalg.solve(Mn, Fn[..., None])[..., 0]
    ah = np.linalg.solve(Mhn, Fhn[..., None])[..., 0]
    acc_rel = float(np.max(np.linalg.norm(ah - a, axis=1)
                           / np.maximum(np.linalg.norm(a, axis=1), 1e-300)))
    qdn = np.stack([vals[plain(qi.diff(t))] for qi in eqs.q], axis=-1)
    p_res = np.einsum("ni,nij,nj->n", qdn, Mn, ah - a)  # q̇ᵀ M (q̈_h − q̈) = q̇ᵀ (M q̈_h − F)
    p_scale = (np.abs(np.einsum("ni,ni->n", qdn, Fn)) + np.abs(_evaluate(plain(eqs.P_sum), vals, N_POINTS))
               + np.abs(np.einsum("ni,nij,nj->n", qdn, Mn, ah)))
    power_rel = float(np.max(np.abs(p_res) / np.maximum(p_scale, 1e-300))) if energies else None

    status = _status(symbolic_zero, acc_rel)
    if status == "match" and not energies:
        note = "The two equation sets are identical."
        if notes:
            note += " " + notes
    elif status == "match":
        note = ("Lagrange's equations of the energies give exactly this equation; the energy balance "
                "closes along its motion.")
    else:
        const = [sp.cancel(r.subs(R2.diff(t), 0)) for r in force_res]
        if all(r == 0 for r in const):
            note = ("Agrees when the radius is held (Ṙ2 = 0); differs in the terms that carry Ṙ2. "
                    f"Power the hand equations create or destroy: {beta_tex(power_res)} W.")
        else:
            note = ("Differs even with the radius held (Ṙ2 = 0): the inertia terms are not those "
                    "of the energies. "
                    f"Force residual at Ṙ2 = 0: {tex(sp.Matrix([sp.factor(r) for r in const]))} N.")
        if notes:
            note += " " + notes
    derived_latex = _latex(sp.Eq(sp.MatMul(eqs.M, sp.Matrix([qi.diff(t, 2) for qi in eqs.q])),
                                 eqs.F, evaluate=False))
    hand_latex = r" \\ ".join(_latex(e) for e in hand_eqs)
    if symbolic_zero:
        residual_str, residual_latex = "0", "0"
    else:
        residual_str = str(plain(force_res[0])) if n == 1 else str([plain(r) for r in force_res])
        residual_latex = _latex(force_res[0] if n == 1 else sp.Matrix([sp.factor(r) for r in force_res]))
    return CheckResult(cid, title, status, residual_str, acc_rel, note, hand_latex, derived_latex,
                       power_rel, residual_latex, hand_label)


# --- the gearbox --------------------------------------------------------------------------------

def check_gearbox(config: str) -> CheckResult:
    cfg = paper.TABLE1[config]
    lo, hi = cfg["range"]
    text_ratio = gearbox.speed_ratio(config, paper.EQ17_CONVENTION)
    other = "driver/driven" if paper.EQ17_CONVENTION == "driven/driver" else "driven/driver"
    inverse_ratio = gearbox.speed_ratio(config, other)
    ns, nr = gearbox.tooth_samples(N_POINTS, SEED)
    v_text = gearbox.range_violation(gearbox.evaluate(text_ratio, ns, nr), lo, hi)
    v_inv = gearbox.range_violation(gearbox.evaluate(inverse_ratio, ns, nr), lo, hi)
    uni = lambda v: {sp.oo: "∞", -sp.oo: "−∞"}.get(v, str(v))  # noqa: E731
    rng_txt = f"{uni(lo)} < r_g < {uni(hi)}" if lo != hi else f"r_g = {lo}"
    rng_tex = (f"{sp.latex(lo)} < r_g < {sp.latex(hi)}" if lo != hi else f"r_g = {sp.latex(lo)}")
    title = (f"Table 1 config {config}: {cfg['fixed'] or 'none'} fixed, {cfg['driver']} drives "
             f"{cfg['driven']}, printed {rng_txt}")
    status = "match" if v_text == 0 else "mismatch"
    if status == "match":
        note = f"Willis gives r_g = {tex(text_ratio)} under both conventions; the printed value holds."
    else:
        note = (f"Under the text's definition (eq 17, ω_driven/ω_driver) Willis gives "
                f"r_g = {tex(text_ratio)}, outside the printed range (by up to {v_text:.3g}); "
                f"the printed range is ω_driver/ω_driven = {tex(inverse_ratio)}"
                + (" (holds for every tooth count sampled)." if v_inv == 0 else
                   f" (violated by up to {v_inv:.3g}: the table is wrong under both)."))
    return CheckResult(f"eq17-{config}", title, status, f"{text_ratio} vs printed {rng_txt}",
                       v_text, note, rng_tex, f"r_g = {sp.latex(text_ratio)}",
                       residual_latex=rf"{sp.latex(text_ratio)} \text{{ vs printed }} {rng_tex}")


# --- all checks ---------------------------------------------------------------------------------

def _single_dof_coefficients(eqs: Equations, q):
    F = eqs.F[0]
    return eqs.M[0, 0], -sp.diff(F, q.diff(t)), -sp.diff(F, q)


def run_checks(derived: dict[str, DerivedModel]) -> Report:
    sp_case = paper.SPECIAL_CASE
    rolling = Equations.from_derived(derived["rolling_sdof"])
    general = Equations.from_derived(derived["sartmd"])
    special = Equations.from_derived(derived["sartmd"], sp_case)
    m_r, _, k_r = _single_dof_coefficients(rolling, derived["rolling_sdof"].q[0])
    m_s, c_s, k_s = _single_dof_coefficients(special, u)
    omega_derived = sp.sqrt(k_s / m_s)
    mbar_d = to_beta_form(m_s)
    checks = [
        check_motion("eq6", "rolling SDOF equation of motion", [paper.EQ6], rolling),
        check_expression("eq7", "rolling SDOF natural frequency ω_n", paper.EQ7_OMEGA_N,
                         sp.sqrt(k_r / m_r), "ω_n² = K/(3M/2): the rolling mass acts as 3M/2.",
                         "The derived frequency differs."),
        check_motion("eq11", "SARTMD alone, general M1, M2, M_case, R2(t)", [paper.EQ11], general),
        check_motion("eq12", "SARTMD alone, M1 = M2 = M/2, M_case = 0", [paper.EQ12], special),
        check_expression("eq13", "effective mass M̄(t)", paper.EQ13_MBAR, m_s,
                         "M̄ = 3M1/2 + M2 + M2 r_g² β² with M1 = M2 = M/2.",
                         "The derived effective mass differs."),
        check_expression("eq14", "effective damping C̄(t)", paper.EQ14_CBAR, c_s,
                         "C̄ = C + dM̄/dt: the Ṙ2 term is the rate of change of the rotating "
                         "inertia, produced by the derivation.",
                         "The derived velocity coefficient differs."),
        check_expression("eq15", "natural frequency ω_n(t) at frozen β", paper.EQ15_OMEGA_N,
                         omega_derived, "ω_n = √(K/M̄).", "The derived frequency differs."),
    ]
    checks += [check_gearbox(c) for c in "ABCD"]
    mtmd = k_s / omega_derived**2  # a TMD with the same K tuned to the same frequency
    checks += [
        check_expression("eq18", "mass ratio φ = M_SARTMD / M_TMD at equal K and frequency",
                         paper.EQ18_PHI, M / mtmd,
                         "Confirmed: equal K and frequency need M_TMD = M̄, so φ = M/M̄.",
                         "The derived mass ratio differs."),
        check_expression("eq19", "dimensionless frequency ω_nd = ω_n / √(K/M)", paper.EQ19_OMEGA_ND,
                         omega_derived / sp.sqrt(K / M),
                         "Guess confirmed: ω_nd = √(M/M̄) = 1/√(5/4 + r_g² β²/2).",
                         "The reconstruction's guess for eq 19 is refuted."),
    ]
    b = sp.Symbol("b", positive=True)
    beta_star = [s for s in sp.solve(sp.Eq(to_beta_form(omega_derived).subs(beta, b), omega_p), b)]
    mbar_at = sp.simplify(mbar_d.subs(beta, beta_star[0])) if beta_star else sp.nan
    checks.append(check_expression(
        "eq31", "effective mass for a tuning frequency ω_p", paper.EQ31_MBAR, mbar_at,
        "Solving ω_n(β) = ω_p for β and evaluating M̄ there gives K/ω_p².",
        "The derived tuning mass differs."))
    roots = [s for s in sp.solve(sp.Eq(mbar_d.subs(beta, b), Mbar), b)]
    beta_derived = roots[0] if roots else sp.nan
    checks.append(check_expression(
        "eq32", "radius ratio β for an effective mass M̄", paper.EQ32_BETA, beta_derived,
        "The positive root of M̄(β) = M̄; real only for M̄ > 5M/4.",
        "The derived inverse differs.",
        overrides={"Mbar": lambda rng, v, n: v["M"] * (1.25 + rng.uniform(0.05, 5.0, n))}))

    inertial = Equations.from_derived(derived["sartmd_2dof_inertial"], sp_case)
    rack = Equations.from_derived(derived["sartmd_2dof_rack_on_primary"], sp_case)
    checks.append(check_motion(
        "2dof-paper-vs-inertial", f"{READING} (equivalent TMD of mass M̄) vs inertial coupling",
        list(paper.PAPER_2DOF), inertial, paper.PAPER_2DOF_COORDINATES,
        notes=("The energies give d/dt(M̄ ẏ) = M̄ ÿ + (dM̄/dt) ẏ on the absolute velocity ẏ = ẋ + u̇, "
               "and the primary feels only the spring and dashpot C; the reading applies dM̄/dt as a "
               "dashpot C̄ − C on the relative velocity u̇ acting on both masses."),
        hand_label=f"Paper ({READING})"))
    checks.append(check_motion(
        "2dof-paper-vs-rack_on_primary",
        f"{READING} (equivalent TMD of mass M̄) vs rack-on-primary coupling",
        list(paper.PAPER_2DOF), rack, paper.PAPER_2DOF_COORDINATES,
        notes=("With the rack on the primary the rotation follows the stroke u, so the rotating "
               "inertia M̄ − M acts between box and primary (an inerter): the primary row of the "
               "mass matrix carries only the translating mass M."),
        hand_label=f"Paper ({READING})"))
    checks.append(check_hybrid(inertial, rack))
    translating = derived["sartmd_2dof_rack_on_primary"].mass_matrix[0, 1]  # M1 + M2 + M_case
    for cid, name in (("rack-equivalent-tmd", "sartmd_2dof_rack_on_primary"),
                      ("inertial-equivalent-tmd", "sartmd_2dof_inertial")):
        checks.append(check_equivalent_tmd(cid, derived[name], derived["tmd_2dof"], translating))
    by_id = {c.id: c for c in checks}
    ordered = tuple(by_id[i] for i in IDS)
    return Report(ordered, tuple(findings(derived, special, rack, by_id)))


# --- the 2-DOF readings -------------------------------------------------------------------------

def reading_forces(hand_eqs=paper.PAPER_2DOF, hand_q=paper.PAPER_2DOF_Q,
                   coordinates=paper.PAPER_2DOF_COORDINATES, q=(x, u)) -> sp.Matrix:
    """The hand equations as generalized forces conjugate to ``q``: Jᵀ E, J = ∂(hand_q)/∂q.

    E are the hand equations' residuals lhs − rhs (one per coordinate of ``hand_q``) with the
    hand coordinates written in ``q``; Jᵀ E is what Lagrange's equations in ``q`` compare with
    M q̈ − F (for y = x + u: the x row is E_x + E_y, the u row E_y).
    """
    repl = {}
    for old, new in coordinates.items():
        repl.update({old.diff(t, 2): new.diff(t, 2), old.diff(t): new.diff(t)})
    E = sp.Matrix([msubs(to_r2_form(e.lhs - e.rhs), repl).subs(coordinates) for e in hand_eqs])
    J = sp.Matrix([coordinates.get(h, h) for h in hand_q]).jacobian(list(q))
    return (J.T * E).applyfunc(sp.expand)


def decomposition(eqs: Equations) -> sp.Matrix:
    """Reconstructed reading of eqs 20-25 minus the coupling's equations, Jᵀ E − (M q̈ − F), as
    linear forms in q̈, q̇, q (N): which terms the reading has that the energies do not."""
    qdd = sp.Matrix([qi.diff(t, 2) for qi in eqs.q])
    return (reading_forces(q=eqs.q) - (eqs.M * qdd - eqs.F)).applyfunc(
        lambda e: sp.factor(sp.expand(e)))


def check_hybrid(inertial: Equations, rack: Equations) -> CheckResult:
    """The reconstructed reading against the hybrid of the two derivations: the inertial
    coupling's mass matrix with the rack-on-host coupling's velocity, stiffness and load terms."""
    hybrid = Equations(inertial.q, inertial.M, rack.F, sp.S.Zero, sp.S.Zero)
    d_rack, d_inertial = decomposition(rack), decomposition(inertial)
    qdd = sp.Matrix([qi.diff(t, 2) for qi in rack.q])
    mass_only = all(sp.expand(e.subs({a: 0 for a in qdd})) == 0 for e in d_rack)
    rate_only = all(e.subs(R2.diff(t), 0) == 0 for e in d_inertial)
    notes = (f"Reading − rack on primary = {beta_tex(d_rack)} N "
             f"({'acceleration terms only' if mass_only else 'not only acceleration terms'}); "
             f"reading − inertial = {beta_tex(d_inertial)} N "
             f"({'Ṁ̄ terms only' if rate_only else 'not only Ṁ̄ terms'}). So the {READING} has the "
             "inertial coupling's mass matrix and the rack-on-host coupling's velocity terms (C̄ on "
             "u̇): it is the second natural reading of eqs 20–25 (the equivalent-TMD mass matrix with "
             "the rack-on-host velocity terms) exactly, and neither coupling's energies give it.")
    return check_motion("2dof-hybrid-reading",
                        f"{READING} vs the hybrid: inertial mass matrix, rack-on-host velocity terms",
                        list(paper.PAPER_2DOF), hybrid, paper.PAPER_2DOF_COORDINATES, notes=notes,
                        energies=False, hand_label=f"Paper ({READING})")


# --- exact equivalence with a classical TMD at frozen β -----------------------------------------

def frozen_matrices(eqs: Equations):
    """M, C, K, f of M q̈ + C q̇ + K q = f P at frozen radius (Ṙ2 = 0)."""
    return _linear_matrices(eqs.M, eqs.F, eqs.q)


def equivalent_tmd(eqs: Equations) -> tuple:
    """(λ, substitution) making the coupling at frozen β a classical TMD on an SDOF host.

    With m the translating mass M[0, 1] and M̄ = M[1, 1]: q = T q', T = diag(1, λ), λ = m/M̄,
    turns the rack-on-host coupling into a TMD of mass m²/M̄, stiffness K λ², damping C λ² on a
    host of mass M_p + m (M̄ − m)/M̄ (TᵀMT, TᵀCT, TᵀKT, Tᵀf are the TMD's). With the inertial
    coupling M[0, 1] = M̄, so λ = 1 and the TMD has mass M̄.
    """
    m_t, mbar = eqs.M[0, 1], eqs.M[1, 1]
    lam = sp.cancel(m_t / mbar)
    return lam, {m: sp.cancel(m_t**2 / mbar), k: K * lam**2, c: C * lam**2,
                 M_p: sp.cancel(M_p + m_t * (mbar - m_t) / mbar)}


def _frf(Mm, Cm, Km, f, s):
    """(numerators, denominator) of (s² M + s C + K)⁻¹ f for a 2 × 2 system (Cramer's rule)."""
    Z = s**2 * Mm + s * Cm + Km
    det = Z[0, 0] * Z[1, 1] - Z[0, 1] * Z[1, 0]
    return (Z[1, 1] * f[0] - Z[0, 1] * f[1], Z[0, 0] * f[1] - Z[1, 0] * f[0]), det


def _same_ratio(n1, d1, n2, d2) -> bool:
    """n1/d1 == n2/d2 identically (cross-multiplied, cleared of denominators, expanded)."""
    return sp.expand(sp.numer(sp.together(n1 * d2 - n2 * d1))) == 0


def check_equivalent_tmd(cid: str, coupling: DerivedModel, tmd: DerivedModel,
                         translating) -> CheckResult:
    """The coupling at frozen β against the classical TMD ``equivalent_tmd`` names: congruence of
    M, C, K, f under q = T q' (exact for every input P(t)), the transfer functions from P to the
    primary x and to the stroke, the inerter form of T, and the FRFs at physical points.
    ``translating`` is the device's translating mass m (M1 + M2 + M_case)."""
    ceq, teq = Equations.from_derived(coupling), Equations.from_derived(tmd)
    lam, subs = equivalent_tmd(ceq)
    Mc, Cc, Kc, fc = frozen_matrices(ceq)
    Mt, Ct, Kt, ft = (A.xreplace(subs) for A in frozen_matrices(teq))
    T = sp.diag(1, lam)
    congruence = [(T.T * A * T - B).applyfunc(sp.cancel) for A, B in ((Mc, Mt), (Cc, Ct), (Kc, Kt))]
    congruence.append((T.T * fc - ft).applyfunc(sp.cancel))
    s_ = sp.Symbol("s")
    (nc, dc), (nt, dt_) = _frf(Mc, Cc, Kc, fc, s_), _frf(Mt, Ct, Kt, ft, s_)
    tf_same = [_same_ratio(nc[0], dc, nt[0], dt_), _same_ratio(nc[1], dc, lam * nt[1], dt_)]
    # the kinetic energy as the translating mass plus an inerter b = M̄ − m (Smith 2002): across
    # the stroke (rack on the host) or from the box to the ground (inertial)
    mbar = ceq.M[1, 1]
    b = sp.cancel(mbar - translating)
    xd, ud = x.diff(t), u.diff(t)
    grounded = sp.cancel(ceq.M[0, 1] - mbar) == 0
    inerter_T = (M_p * xd**2 / 2 + translating * (xd + ud)**2 / 2
                 + b * ((xd + ud) if grounded else ud)**2 / 2)
    frozen_T = coupling.model.T.subs(R2.diff(t), 0)  # frozen β: no radial motion (no Ṙ2 terms)
    if coupling.model.ground is not None:  # a fixed ground (ẋ_g = 0), as the TMD it is compared with
        frozen_T = frozen_T.subs(coupling.model.ground.diff(t), 0)
    inerter_res = sp.cancel(sp.expand(frozen_T - inerter_T))
    symbolic_zero = all(A.is_zero_matrix for A in congruence) and all(tf_same) and inerter_res == 0

    # numeric: FRFs at seeded physical points and forcing frequencies
    rng = np.random.default_rng(SEED)
    mats = [plain(A) for A in (Mc, Cc, Kc, fc, Mt, Ct, Kt, ft)] + [plain(lam)]
    syms = set().union(*[A.free_symbols for A in mats])
    vals = _sample(syms, rng, N_POINTS)
    omega = 2 * np.pi * rng.uniform(5.0, 50.0, N_POINTS)
    args = sorted(syms, key=lambda z: z.name)
    fns = [sp.lambdify(args, A, "numpy") for A in mats]
    rel = 0.0
    for i in range(N_POINTS):
        point = [vals[z][i] for z in args]
        Mn, Cn, Kn, fn, Mtn, Ctn, Ktn, ftn = (np.array(f(*point), dtype=float) for f in fns[:-1])
        lam_n = float(fns[-1](*point))
        jw = 1j * omega[i]
        Xc = np.linalg.solve(jw**2 * Mn + jw * Cn + Kn, fn.ravel())
        Xt = np.linalg.solve(jw**2 * Mtn + jw * Ctn + Ktn, ftn.ravel())
        rel = max(rel, abs(Xc[0] - Xt[0]) / abs(Xc[0]), abs(Xc[1] - lam_n * Xt[1]) / abs(Xc[1]))
    status = _status(symbolic_zero, rel, EQUIVALENCE_TOL)
    # the substitution in terms of m and M̄ (the shape of M is all it depends on)
    template = Equations(ceq.q, sp.Matrix([[M_p + (Mbar if grounded else m), Mbar if grounded else m],
                                           [Mbar if grounded else m, Mbar]]), ceq.F, 0, 0)
    lam_t, subs_t = equivalent_tmd(template)
    tmd_text = (f"mass {tex(subs_t[m])}, stiffness {tex(subs_t[k])}, damping {tex(subs_t[c])}, "
                f"host mass {tex(subs_t[M_p])}")
    where = (f"m = M1 + M2 + M_case the translating mass, M̄ = M[1, 1] = {beta_tex(mbar)}")
    if grounded:
        note = (f"At frozen β the inertial coupling is a classical TMD ({tmd_text}; {where}) in the "
                "same coordinates (T = I): its kinetic energy is ½ M_p ẋ² + ½ m ẏ² + ½ b ẏ², the "
                f"translating mass plus a grounded inerter b = M̄ − m = {beta_tex(b)} on the box "
                "(a TMDI whose inerter's second terminal is the ground).")
    else:
        note = (f"At frozen β, q = T q' with T = diag(1, λ), λ = {tex(lam_t)}, gives TᵀMT, TᵀCT, "
                f"TᵀKT, Tᵀf of a classical TMD exactly ({tmd_text}; {where}): the primary's x(t) "
                "is the same for every force P(t) (T leaves x alone; the TMD's stroke is "
                "u' = u/λ = (M̄/m) u). The transfer functions P → x and P → u agree symbolically, "
                "the FRFs numerically. The kinetic energy is ½ M_p ẋ² + ½ m (ẋ + u̇)² + ½ b u̇²: the "
                f"translating mass m plus Smith's (2002) rack-pinion-flywheel inerter b = M̄ − m = "
                f"{beta_tex(b)} across the absorber (between box and primary).")
    title = ("rack-on-primary SARTMD at frozen β ≡ TMD of mass m²/M̄ on a host M_p + m(M̄ − m)/M̄"
             if not grounded else "inertial SARTMD at frozen β ≡ TMD of mass M̄ (grounded inerter)")
    derived_latex = (r"M = " + _latex(Mc) + r",\; C = " + _latex(Cc) + r",\; K = " + _latex(Kc)
                     + r",\; f = " + _latex(fc))
    shown = [A.xreplace(subs_t).applyfunc(sp.factor) for A in frozen_matrices(teq)[:3]]
    hand_latex = (r"M' = " + _latex(shown[0]) + r",\; C' = " + _latex(shown[1]) + r",\; K' = "
                  + _latex(shown[2]) + r",\; T = " + _latex(sp.diag(1, lam_t))
                  + r",\; m = M_{1} + M_{2} + M_{case},\; \bar{M} = M_{11}")
    residual = [plain(A) for A in congruence] + [plain(inerter_res)]
    residual_str = "0" if symbolic_zero else f"{residual}; transfer functions equal: {tf_same}"
    residual_tex = (r"T^{T} M T - M' = T^{T} C T - C' = T^{T} K T - K' = T^{T} f - f' = 0,\; "
                    r"H_x = H'_x,\; H_u = \lambda H'_{u},\; T_{\text{kin}} - T_{\text{inerter}} = 0"
                    if symbolic_zero else _latex(congruence[0]))
    return CheckResult(cid, title, status, residual_str, rel, note, hand_latex, derived_latex, None,
                       residual_tex, "Classical TMD")


def findings(derived, special: Equations, rack: Equations, checks: dict | None = None) -> list[Finding]:
    """Computed facts beyond the equation-by-equation checks (every number from the code)."""
    from sartmd_sym.derivations.paper import TABLE2_PRINTED as T2

    checks = checks or {}
    out = []
    m_s, c_s, k_s = _single_dof_coefficients(special, u)
    in_beta = to_beta_form(sp.Matrix([m_s, c_s]))
    has_r1 = any(e.has(R1) for e in in_beta)
    out.append(Finding(
        "Only β = R2/R1 enters (Table 2's unlabelled 0.1 is R1)",
        "With R2 = β R1 the SARTMD's effective mass and damping are "
        f"M̄ = {tex(in_beta[0])} and C̄ = {tex(in_beta[1])}; R1 {'still appears' if has_r1 else 'cancels'}. "
        "The value of R1 (read as 0.1 m) fixes the physical size of R2 = β R1, not the dynamics."))
    out.append(table2_mass_finding(to_beta_form(m_s)))
    sub = {M: T2["sartmd_M"], r_g: T2["r_g"], K: T2["sartmd_K"]}
    mb = [float(to_beta_form(m_s).subs(sub).subs(beta, bb)) for bb in T2["beta"]]
    fn = [math.sqrt(T2["sartmd_K"] / v) / (2 * math.pi) for v in mb]
    zeta = T2["sartmd_zeta"]
    cands = {
        "2ζ√(K M̄)": [2 * zeta * math.sqrt(T2["sartmd_K"] * v) for v in mb],
        "2ζ M ω_n (M physical)": [2 * zeta * T2["sartmd_M"] * 2 * math.pi * f for f in fn],
        "2ζ M ω_TMD (25 Hz)": [2 * zeta * T2["sartmd_M"] * 2 * math.pi * 25.0] * 2,
    }
    lst = "; ".join(f"{k}: {min(v):.2f}–{max(v):.2f}" for k, v in cands.items())
    out.append(Finding(
        "Table 2's absorber damping C = 2.65–4.82 N·s/m is not reproduced by any static reading",
        f"Candidate readings at the printed β range give {lst} N·s/m (printed "
        f"{T2['sartmd_C'][0]}–{T2['sartmd_C'][1]}). The reconstruction's guess C = 2ζ√(K M̄) is "
        "therefore refuted as the source of the printed numbers. Since C̄(t) = C + M r_g² β β̇ "
        "varies with β̇, a printed range may be the range of C̄ over the simulation, which no static "
        "formula can confirm. The toolkit uses a constant C = 2ζ√(K M̄(β_mid)) unless `damping` is "
        "given."))
    cp = 2 * T2["primary_zeta"] * math.sqrt(T2["primary_K"] * T2["primary_M"])
    out.append(Finding(
        "Table 2's primary damping C = 500 N·s/m contradicts its ζ = 5 %",
        f"2ζ√(K M) = {cp:.1f} N·s/m at K = {T2['primary_K']:.0f} N/m, M = {T2['primary_M']} kg; "
        f"500 N·s/m would be ζ = {500 / (2 * math.sqrt(T2['primary_K'] * T2['primary_M'])):.4f}."))
    # rack on primary: the primary's row carries the translating mass only
    row = rack.M[0, :]
    out.append(Finding(
        "Rack on primary: the rotating inertia is an inerter between box and primary",
        f"The derived primary row of the mass matrix is {tex(row)}: the primary feels −M (ẍ + ü), "
        "M times the box's absolute acceleration, not M̄. The rotating part M̄ − M = "
        f"{beta_tex(rack.M[1, 1] - row[1])} couples only the stroke u. "
        "(Reconstruction guess confirmed symbolically; whether Table 3 is reproduced by the "
        "inertial coupling only is checked by `sartmd reproduce`.)"))
    inertial = Equations.from_derived(derived["sartmd_2dof_inertial"], paper.SPECIAL_CASE)
    out.append(reading_finding(inertial, rack, checks))
    out.append(den_hartog_finding(rack, inertial))
    out.append(steady_state_finding(derived))
    # gearbox
    a_text = gearbox.speed_ratio("A", "driven/driver")
    rg4 = sp.solve(sp.Eq(gearbox.speed_ratio("A", "driver/driven"), 4), n_r)
    out.append(Finding(
        "The gearbox as described slows the flywheel down",
        f"With the ring fixed, the sun on M1 and the carrier on M2 (the text's assignment), Willis "
        f"gives θ2/θ1 = ω_c/ω_s = {tex(a_text)} < 1/2 for any real gearbox (n_r > n_s). Table 1's "
        "ranges are ω_driver/ω_driven. A flywheel faster than the gear (r_g = 4) needs M1 on the "
        f"carrier and M2 on the sun, with {tex(sp.Eq(n_r, rg4[0])) if rg4 else 'no real n_r'}."))
    # steepest slope of eq 19
    bb = sp.Symbol("b", positive=True)
    w = paper.EQ19_OMEGA_ND.subs(beta, bb)
    crit = sp.solve(sp.diff(w, bb, 2), bb)
    out.append(Finding(
        "Where ω_nd(β) is steepest",
        f"|dω_nd/dβ| is largest at β* = {tex(crit[0]) if crit else '?'}: {', '.join(f'r_g = {g}: β* = {float(crit[0].subs(r_g, g)):.3f}' for g in (2, 3, 4, 5)) if crit else ''}."))
    return out


def _digits_match(value: float, printed: float) -> bool:
    """Does ``value`` round to ``printed`` at the printed number of decimals?"""
    decimals = len(repr(float(printed)).split(".")[1].rstrip("0")) if "." in repr(float(printed)) else 0
    return round(value, decimals) == round(printed, decimals)


def table2_mass_finding(mbar_beta) -> Finding:
    """Which physical mass M reproduces Table 2's printed M̄ and f_n ranges: 1.54 kg or the M that
    makes M̄(β = 0.5) = 5 kg (the TMD's mass, eqs 31-32)."""
    from sartmd_sym.derivations.paper import TABLE2_PRINTED as T2

    base = {r_g: T2["r_g"], K: T2["sartmd_K"]}
    target = sp.nsimplify(T2["tmd_M"])
    m_five = sp.solve(sp.Eq(mbar_beta.subs(base).subs(beta, sp.Rational(1, 2)), target), M)[0]
    rows, verdict = [], {}
    ratio = float(target / m_five)  # M̄/M at β = 1/2: 5/4 + r_g²/8
    for label, mass in ((f"M = {T2['sartmd_M']} kg", T2["sartmd_M"]),
                        (f"M = {target}/{ratio:g} = {tex(m_five)} kg", m_five)):
        mb = [float(mbar_beta.subs(base).subs({M: mass, beta: bb})) for bb in T2["beta"]]
        fn = sorted(math.sqrt(T2["sartmd_K"] / v) / (2 * math.pi) for v in mb)
        printed = list(T2["Mbar"]) + list(T2["fn"])
        ok = [_digits_match(v, p) for v, p in zip(mb + fn, printed)]
        verdict[label] = sum(ok)
        cells = [f"{v:.4f} ({'✓' if o else '✗'} {p})" for v, p, o in zip(mb + fn, printed, ok)]
        exact = "" if isinstance(mass, float) else f" ({float(mass):.6f} kg)"
        rows.append(f"{label}{exact}: M̄ = {cells[0]} – {cells[1]} kg, "
                    f"f_n = {cells[2]} – {cells[3]} Hz: {sum(ok)} of 4 printed values")
    return Finding(
        "Table 2's M̄ and f_n ranges come from M = 5/3.25 kg, printed as 1.54 kg",
        f"Solving M̄(β = 1/2) = {T2['tmd_M']:g} kg (the TMD's mass at equal K and frequency, eqs "
        f"31–32, r_g = {T2['r_g']}) gives M = {target}/{ratio:g} = {tex(m_five)} = {float(m_five):.6f} kg. "
        "At the printed "
        f"β = {T2['beta'][0]}–{T2['beta'][1]} (✓: rounds to the printed digits): "
        + "; ".join(rows) + f". The paper computed its ranges with M = {target}/{ratio:g} kg and "
        f"printed M rounded to {T2['sartmd_M']} kg (μ = 1.54 %).")


def reading_finding(inertial: Equations, rack: Equations, checks: dict) -> Finding:
    """The reconstructed reading decomposed against both couplings, and the power each coupling's
    energies say it creates or destroys along its motion."""
    qd = sp.Matrix([qi.diff(t) for qi in rack.q])
    qdd = sp.Matrix([qi.diff(t, 2) for qi in rack.q])
    parts = []
    for label, eqs, cid in (("rack on primary", rack, "2dof-paper-vs-rack_on_primary"),
                            ("inertial", inertial, "2dof-paper-vs-inertial")):
        D = decomposition(eqs)
        # along the reading's motion Jᵀ E = 0, so M q̈ − F = −D there: the residual power is −q̇ᵀ D
        p_expr = beta_form(-(qd.T * D)[0, 0])
        frozen = sp.simplify(p_expr.subs(beta.diff(t), 0)) == 0
        rel = checks[cid].power_residual if cid in checks else None
        parts.append(
            f"with the {label} coupling's energies dE/dt − ΣP = {tex(p_expr)} W, q̈ the reading's "
            f"accelerations ({'zero at frozen β' if frozen else 'nonzero even at frozen β'}; up to "
            f"{_fmt(rel)} of the power terms at the physical points)")
    return Finding(
        f"The {READING} is the hybrid of the two couplings, and breaks both power balances",
        f"SymPy gives reading − rack on primary = {beta_tex(decomposition(rack))} N, i.e. "
        "(M̄ − M)·[ẍ + ü, ẍ] (acceleration terms only), and reading − inertial = "
        f"{beta_tex(decomposition(inertial))} N, i.e. −Ṁ̄·[ẋ + u̇, ẋ] (Ṁ̄ terms only). The "
        "reading is therefore exactly the second natural reading — the equivalent-TMD mass matrix "
        "with the rack-on-host velocity terms, C̄ acting on u̇ (row 2dof-hybrid-reading: match) — and "
        "neither coupling's energies give it. Along its motion, " + "; ".join(parts) + ". The inertial balance is "
        "broken only while β changes (the reading puts Ṁ̄ on u̇ instead of ẏ); the rack balance is "
        "broken always (the rotating inertia M̄ − M is put on the primary).")


def den_hartog_finding(rack: Equations, inertial: Equations) -> Finding:
    """Den Hartog's optimum peak of the paper's device with the rack on the host (its exact
    equivalent TMD) against plain TMDs and the inertial (grounded-inerter) reading."""
    from sartmd_sym.derivations.paper import TABLE2_PRINTED as T2

    lam, subs = equivalent_tmd(rack)
    mu_eq = beta_form(subs[m] / subs[M_p])
    mu_in = to_beta_form(equivalent_tmd(inertial)[1][m] / M_p)
    dmu = sp.factor(sp.diff(mu_eq.subs(beta, sp.Symbol("b", positive=True)), sp.Symbol("b", positive=True)))
    vals = {M: T2["sartmd_M"], M_p: T2["primary_M"], r_g: T2["r_g"]}
    peak = lambda mu: math.sqrt(1 + 2 / mu)  # noqa: E731  Den Hartog: X/x_st at optimum
    lo, hi = T2["beta"]
    rows = []
    for bb in (lo, 0.5, hi):
        mu_r = float(mu_eq.subs(vals).subs(beta, bb))
        mu_i = float(mu_in.subs(vals).subs(beta, bb))
        rows.append(f"β = {bb}: μ_eq = {mu_r:.5f}, peak {peak(mu_r):.2f} (inertial reading, a TMD "
                    f"of M̄: μ = {mu_i:.4f}, peak {peak(mu_i):.2f})")
    mu_same, mu_five = T2["sartmd_M"] / T2["primary_M"], T2["tmd_M"] / T2["primary_M"]
    return Finding(
        "With the rack on the host the SARTMD is a smaller TMD than its own 1.54 kg",
        f"By row rack-equivalent-tmd the device is, at frozen β, a TMD of mass M²/M̄ on a host "
        f"M_p + M(M̄ − M)/M̄, so μ_eq = {tex(mu_eq)}, which falls as M̄ grows "
        f"(dμ_eq/dβ = {tex(dmu.subs(sp.Symbol('b', positive=True), beta))} < 0): every kilogram of "
        "rotating inertia makes it a weaker absorber. Den Hartog's optimum (tuning and damping "
        "free, undamped host) peak of the host displacement per static deflection √(1 + 2/μ), with "
        f"M = {T2['sartmd_M']} kg, M_p = {T2['primary_M']:g} kg, r_g = {T2['r_g']}: "
        + "; ".join(rows) + f". A plain TMD of the same {T2['sartmd_M']} kg: μ = {mu_same:.4f}, peak "
        f"{peak(mu_same):.2f}; the paper's {T2['tmd_M']:g} kg TMD: μ = {mu_five:.2f}, peak "
        f"{peak(mu_five):.2f}. The mass saving the paper reports needs the inertial coupling (a "
        "grounded inerter, row inertial-equivalent-tmd), which a box on the primary does not have.")


def _linear_matrices(M, F, q):
    """M, C, K, f of M q̈ = F = −C q̇ − K q + f P at Ṙ2 = 0."""
    F = F.subs(R2.diff(t), 0)
    qd = [qi.diff(t) for qi in q]
    Cm = -F.jacobian(qd)
    Km = -F.jacobian(list(q))
    fv = F.diff(paper.P)
    return M, Cm, Km, fv


def steady_state_finding(derived) -> Finding:
    """Steady-state primary amplitude at the 25 Hz forcing, absorber tuned to it (β fixed)."""
    from sartmd_sym.derivations.paper import TABLE2_PRINTED as T2

    omega = 2 * math.pi * 25.0
    mbar = T2["sartmd_K"] / omega**2
    beta_t = math.sqrt(2 * (mbar / T2["sartmd_M"] - 1.25)) / T2["r_g"]
    r1 = T2["unlabelled"]
    zeta = T2["sartmd_zeta"]
    values = {M_p: T2["primary_M"], K_p: T2["primary_K"],
              C_p: 2 * T2["primary_zeta"] * math.sqrt(T2["primary_K"] * T2["primary_M"]),
              M: T2["sartmd_M"], K: T2["sartmd_K"], C: 2 * zeta * math.sqrt(T2["sartmd_K"] * mbar),
              r_g: T2["r_g"], R1: r1}
    amp = {}
    inertial = Equations.from_derived(derived["sartmd_2dof_inertial"], paper.SPECIAL_CASE)
    rack = Equations.from_derived(derived["sartmd_2dof_rack_on_primary"], paper.SPECIAL_CASE)
    _, Mh, Fh = hand_accelerations(list(paper.PAPER_2DOF), (x, u), paper.PAPER_2DOF_COORDINATES)
    sets = {READING: (Mh, Fh), "inertial": (inertial.M, inertial.F),
            "rack on primary": (rack.M, rack.F)}
    for label, (Mq, Fq) in sets.items():
        Mq, Cq, Kq, fq = _linear_matrices(sp.Matrix(Mq), sp.Matrix(Fq), (x, u))
        num = lambda A: np.array(to_r2_form(A).subs(R2, beta_t * r1).subs(values), dtype=complex)  # noqa: E731
        Z = num(Kq) - omega**2 * num(Mq) + 1j * omega * num(Cq)
        X = np.linalg.solve(Z, num(fq).ravel())
        amp[label] = abs(X[0])
    bare = abs(1.0 / (values[K_p] - omega**2 * values[M_p] + 1j * omega * values[C_p]))
    ratios = ", ".join(f"{k}: {v / bare:.4f}" for k, v in amp.items())
    return Finding(
        "Steady state at the 25 Hz forcing, absorber tuned (β fixed): which coupling is the paper's",
        f"With β = {beta_t:.4f} (M̄ = K/ω² = {mbar:.3f} kg) the primary's amplitude relative to the "
        f"bare primary is {ratios}. At constant β the {READING} is the inertial coupling "
        "exactly; with the rack on the primary the same device suppresses far less. Table 3's "
        "time-domain numbers (STFT tuner in the loop) are compared by `sartmd reproduce` (the "
        "README's computed block; tests/test_reproduce.py asserts that the inertial coupling alone "
        "reproduces them, that the absorber columns are the stroke — the TMD's RMS — and that "
        "Table 3's TMD x_max = 0.064 cm is a dropped digit).")


# --- output -------------------------------------------------------------------------------------

def _fmt(v: float | None) -> str:
    if v is None:
        return "—"
    if v < 1e-12:
        return "< 1e-12"
    return f"{v:.3g}"


def report_table(report: Report) -> str:
    """Terminal table."""
    rows = [f"{'id':<31} {'status':<12} {'numeric':>9} {'power':>9}  title"]
    for c in report.checks:
        rows.append(f"{c.id:<31} {c.status:<12} {_fmt(c.max_numeric_residual):>9} "
                    f"{_fmt(c.power_residual):>9}  {c.title}")
    n_mis = sum(c.status == "mismatch" for c in report.checks)
    rows.append(f"{len(report.checks)} checks: {len(report.checks) - n_mis} match, {n_mis} mismatch"
                + ("" if report.ok else " — SOME COULD NOT BE CHECKED"))
    return "\n".join(rows)


def report_markdown(report: Report) -> str:
    """``generated/verification.md``: deterministic (numbers rounded to 3 significant digits)."""
    lines = [
        "<!-- Generated by `make derive` (sartmd derive) from derivations/. DO NOT EDIT. -->",
        "# Verification: the paper's hand equations against Lagrange's equations of the energies",
        "",
        f"Each check: symbolic residual (simplified), the largest relative residual at {N_POINTS} "
        f"seeded random points (seed {SEED}) at the paper case's physical scale (β in "
        f"[{PHYSICAL_RANGES['beta'][1]}, {PHYSICAL_RANGES['beta'][2]}], |β̇| ≤ "
        f"{PHYSICAL_RANGES['beta_dot'][2]:g} 1/s, displacements ~{PHYSICAL_RANGES['x'][1]:g} m, "
        f"velocities ~{PHYSICAL_RANGES['x_dot'][1]:g} m/s (primary) and "
        f"~{PHYSICAL_RANGES['u_dot'][1]:g} m/s (stroke), masses and stiffnesses within ×1.5 of "
        "Table 2's), and for equations of motion the largest relative "
        "power-balance residual dE/dt − (P_ext + P_diss + P_act) along the hand equations' motion, "
        "with P_act = −∂T/∂t the radius actuator's power. Where the paper and the energies "
        f"disagree, the energies win. The paper's eqs 20–25 were images: the 2-DOF rows compare the "
        f"{READING}, not a transcription.",
        "",
        "| id | status | numeric residual | power residual | what |",
        "|---|---|---|---|---|",
    ]
    for c in report.checks:
        lines.append(f"| {c.id} | {c.status} | {_fmt(c.max_numeric_residual)} | "
                     f"{_fmt(c.power_residual)} | {c.title} |")
    lines += ["", "## Findings", ""]
    for f in report.findings:
        lines += [f"### {f.title}", "", f.text, ""]
    lines += ["## Each check", ""]
    for c in report.checks:
        lines += [
            f"### {c.id}: {c.title} — {c.status}", "",
            f"{c.hand_label}: $${c.hand_latex}$$", "",
            f"Derived: $${c.derived_latex}$$", "",
            f"Symbolic residual: $${c.residual_latex or _latex(c.symbolic_residual)}$$", "",
            c.note, "",
        ]
    return "\n".join(lines).rstrip() + "\n"
