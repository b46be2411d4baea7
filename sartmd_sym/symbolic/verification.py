"""The paper's hand equations against the equations Lagrange gives from the energies.

Each check is done three ways:

1. symbolically — the residual is simplified (``cancel``) and must be exactly zero to match;
   for an equation of motion the residual is M q̈_hand − F, the derived equations evaluated on
   the accelerations the hand equations give (N), which is zero iff the two agree;
2. numerically — the largest relative difference at ``N_POINTS`` seeded random points;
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

from sartmd_sym.derivations import paper
from sartmd_sym.derivations.symbols import (
    C, K, M, Mbar, R1, R2, beta, n_r, omega_p, r_g, u, x,
)
from sartmd_sym.symbolic import gearbox
from sartmd_sym.symbolic.lagrange import DerivedModel

t = dynamicsymbols._t
N_POINTS = 200
SEED = 20250614
MATCH_TOL = 1e-9
IDS = ("eq6", "eq7", "eq11", "eq12", "eq13", "eq14", "eq15", "eq17-A", "eq17-B", "eq17-C",
       "eq17-D", "eq18", "eq19", "eq31", "eq32", "2dof-paper-vs-inertial",
       "2dof-paper-vs-rack_on_primary")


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


def to_r2_form(expr):
    """The paper writes β = R2/R1; the energies use R2(t). Express β, β̇ through R2, Ṙ2."""
    return msubs(sp.sympify(expr), {beta.diff(t): R2.diff(t) / R1, beta: R2 / R1})


def to_beta_form(expr):
    return msubs(sp.sympify(expr), {R2.diff(t): R1 * beta.diff(t), R2: R1 * beta})


def _sample(symbols, rng, n, overrides=None):
    """Seeded random values: positive symbols log-uniform in [0.2, 5], others N(0, 1)."""
    overrides = overrides or {}
    values = {}
    for s in sorted(symbols, key=lambda s: s.name):
        if s.name in overrides:
            continue
        if s.name == "r_g":
            values[s] = rng.uniform(1.0, 6.0, n)
        elif s.is_positive:
            values[s] = np.exp(rng.uniform(np.log(0.2), np.log(5.0), n))
        else:
            values[s] = rng.standard_normal(n)
    for s in symbols:
        if s.name in overrides:
            values[s] = overrides[s.name](rng, {k.name: v for k, v in values.items()}, n)
    return values


def _evaluate(expr, values, n):
    syms = sorted(values, key=lambda s: s.name)
    f = sp.lambdify(syms, expr, "numpy")
    return np.broadcast_to(np.asarray(f(*[values[s] for s in syms]), dtype=float), (n,))


def _latex(expr) -> str:
    return sp.latex(expr)


def _status(symbolic_zero: bool, numeric: float) -> str:
    numeric_zero = numeric < MATCH_TOL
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
    return CheckResult(cid, title, status, str(residual), rel, note, _latex(hand), _latex(derived))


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
        app = lambda e: sp.sympify(e).subs(subs)  # noqa: E731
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


def check_motion(cid, title, hand_eqs, eqs: Equations, coordinates=None, notes=None):
    """Compare an equation set with the derived one: accelerations, force and power residuals."""
    n = len(eqs.q)
    qdd_h, Mh, Fh = hand_accelerations(hand_eqs, eqs.q, coordinates)
    force_res = (eqs.M * qdd_h - eqs.F).applyfunc(sp.cancel)
    qd = sp.Matrix([qi.diff(t) for qi in eqs.q])
    power_res = sp.cancel((qd.T * force_res)[0, 0])
    symbolic_zero = all(r == 0 for r in force_res)

    # numeric: relative difference of accelerations, and of the power balance
    items = [plain(e) for e in list(eqs.M) + list(eqs.F) + list(Mh) + list(Fh)]
    syms = set().union(*[e.free_symbols for e in items])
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
    power_rel = float(np.max(np.abs(p_res) / np.maximum(p_scale, 1e-300)))

    status = _status(symbolic_zero, acc_rel)
    if status == "match":
        note = ("Lagrange's equations of the energies give exactly this equation; the energy balance "
                "closes along its motion.")
    else:
        const = [sp.cancel(r.subs(R2.diff(t), 0)) for r in force_res]
        if all(r == 0 for r in const):
            note = ("Agrees when the radius is held (Ṙ2 = 0); differs in the terms that carry Ṙ2. "
                    f"Power the hand equations create or destroy: {plain(sp.factor(power_res))} W.")
        else:
            note = ("Differs even with the radius held (Ṙ2 = 0): the inertia terms are not those "
                    "of the energies. "
                    f"Force residual at Ṙ2 = 0: {[plain(sp.factor(r)) for r in const]} N.")
        if notes:
            note += " " + notes
    derived_latex = _latex(sp.Eq(sp.MatMul(eqs.M, sp.Matrix([qi.diff(t, 2) for qi in eqs.q])),
                                 eqs.F, evaluate=False))
    hand_latex = r" \\ ".join(_latex(e) for e in hand_eqs)
    residual_str = str(plain(force_res[0])) if n == 1 else str([plain(r) for r in force_res])
    return CheckResult(cid, title, status, residual_str, acc_rel, note, hand_latex, derived_latex,
                       power_rel)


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
    rng_txt = f"{lo} < r_g < {hi}" if lo != hi else f"r_g = {lo}"
    title = (f"Table 1 config {config}: {cfg['fixed'] or 'none'} fixed, {cfg['driver']} drives "
             f"{cfg['driven']}, printed {rng_txt}")
    status = "match" if v_text == 0 else "mismatch"
    if status == "match":
        note = f"Willis gives r_g = {text_ratio} under both conventions; the printed value holds."
    else:
        note = (f"Under the text's definition (eq 17, ω_driven/ω_driver) Willis gives "
                f"r_g = {text_ratio}, outside the printed range (by up to {v_text:.3g}); "
                f"the printed range is ω_driver/ω_driven = {inverse_ratio}"
                + (" (holds for every tooth count sampled)." if v_inv == 0 else
                   f" (violated by up to {v_inv:.3g}: the table is wrong under both)."))
    return CheckResult(f"eq17-{config}", title, status, f"{text_ratio} vs printed {rng_txt}",
                       v_text, note, rng_txt, f"r_g = {sp.latex(text_ratio)}")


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
        "2dof-paper-vs-inertial", "paper's 2-DOF (equivalent TMD of mass M̄) vs inertial coupling",
        list(paper.PAPER_2DOF), inertial, paper.PAPER_2DOF_COORDINATES,
        notes=("The energies give d/dt(M̄ ẏ) = M̄ ÿ + (dM̄/dt) ẏ on the absolute velocity ẏ = ẋ + u̇, "
               "and the primary feels only the spring and dashpot C; the paper applies dM̄/dt as a "
               "dashpot C̄ − C on the relative velocity u̇ acting on both masses.")))
    checks.append(check_motion(
        "2dof-paper-vs-rack_on_primary",
        "paper's 2-DOF (equivalent TMD of mass M̄) vs rack-on-primary coupling",
        list(paper.PAPER_2DOF), rack, paper.PAPER_2DOF_COORDINATES,
        notes=("With the rack on the primary the rotation follows the stroke u, so the rotating "
               "inertia M̄ − M acts between box and primary (an inerter): the primary row of the "
               "mass matrix carries only the translating mass M.")))
    by_id = {c.id: c for c in checks}
    ordered = tuple(by_id[i] for i in IDS)
    return Report(ordered, tuple(findings(derived, special, rack)))


def findings(derived, special: Equations, rack: Equations) -> list[Finding]:
    """Computed facts beyond the equation-by-equation checks (every number from the code)."""
    from sartmd_sym.derivations.paper import TABLE2_PRINTED as T2

    out = []
    m_s, c_s, k_s = _single_dof_coefficients(special, u)
    in_beta = to_beta_form(sp.Matrix([m_s, c_s]))
    has_r1 = any(e.has(R1) for e in in_beta)
    out.append(Finding(
        "Only β = R2/R1 enters (Table 2's unlabelled 0.1 is R1)",
        "With R2 = β R1 the SARTMD's effective mass and damping are "
        f"M̄ = {plain(in_beta[0])} and C̄ = {plain(in_beta[1])}; R1 {'still appears' if has_r1 else 'cancels'}. "
        "The value of R1 (read as 0.1 m) fixes the physical size of R2 = β R1, not the dynamics."))
    sub = {M: T2["sartmd_M"], r_g: T2["r_g"], K: T2["sartmd_K"]}
    mb = [float(to_beta_form(m_s).subs(sub).subs(beta, bb)) for bb in T2["beta"]]
    fn = [math.sqrt(T2["sartmd_K"] / v) / (2 * math.pi) for v in mb]
    out.append(Finding(
        "Table 2's M̄ and f_n ranges follow from the derived M̄(β)",
        f"At M = {T2['sartmd_M']} kg, r_g = {T2['r_g']}, β = {T2['beta'][0]}–{T2['beta'][1]}: "
        f"M̄ = {mb[0]:.3f}–{mb[1]:.3f} kg (printed {T2['Mbar'][0]}–{T2['Mbar'][1]}), "
        f"f_n = {fn[1]:.2f}–{fn[0]:.2f} Hz (printed {T2['fn'][0]}–{T2['fn'][1]})."))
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
        f"The derived primary row of the mass matrix is {[plain(e) for e in row]}: the primary feels −M (ẍ + ü), "
        "M times the box's absolute acceleration, not M̄. The rotating part M̄ − M = "
        f"{plain(sp.factor(rack.M[1, 1] - row[1]))} couples only the stroke u. (Reconstruction guess confirmed "
        "symbolically; whether Table 3 is reproduced by the inertial coupling only is checked by "
        "`sartmd reproduce`.)"))
    out.append(steady_state_finding(derived))
    # gearbox
    a_text = gearbox.speed_ratio("A", "driven/driver")
    rg4 = sp.solve(sp.Eq(gearbox.speed_ratio("A", "driver/driven"), 4), n_r)
    out.append(Finding(
        "The gearbox as described slows the flywheel down",
        f"With the ring fixed, the sun on M1 and the carrier on M2 (the text's assignment), Willis "
        f"gives θ2/θ1 = ω_c/ω_s = {a_text} < 1/2 for any real gearbox (n_r > n_s). Table 1's "
        "ranges are ω_driver/ω_driven. A flywheel faster than the gear (r_g = 4) needs M1 on the "
        f"carrier and M2 on the sun, with n_r = {rg4[0] if rg4 else '?'}."))
    # steepest slope of eq 19
    bb = sp.Symbol("b", positive=True)
    w = paper.EQ19_OMEGA_ND.subs(beta, bb)
    crit = sp.solve(sp.diff(w, bb, 2), bb)
    out.append(Finding(
        "Where ω_nd(β) is steepest",
        f"|dω_nd/dβ| is largest at β* = {crit[0] if crit else '?'}: {', '.join(f'r_g = {g}: β* = {float(crit[0].subs(r_g, g)):.3f}' for g in (2, 3, 4, 5)) if crit else ''}."))
    return out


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
    from sartmd_sym.derivations.symbols import C_p, K_p, M_p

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
    sets = {"paper's 2-DOF": (Mh, Fh), "inertial": (inertial.M, inertial.F),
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
        f"bare primary is {ratios}. At constant β the paper's equations are the inertial coupling "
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
        f"seeded random points (seed {SEED}), and for equations of motion the largest relative "
        "power-balance residual dE/dt − (P_ext + P_diss + P_act) along the hand equations' motion, "
        "with P_act = −∂T/∂t the radius actuator's power. Where the paper and the energies "
        "disagree, the energies win.",
        "",
        "| id | status | numeric residual | power residual | what |",
        "|---|---|---|---|---|",
    ]
    for c in report.checks:
        lines.append(f"| {c.id} | **{c.status}** | {_fmt(c.max_numeric_residual)} | "
                     f"{_fmt(c.power_residual)} | {c.title} |")
    lines += ["", "## Findings", ""]
    for f in report.findings:
        lines += [f"### {f.title}", "", f.text, ""]
    lines += ["## Each check", ""]
    for c in report.checks:
        lines += [
            f"### {c.id}: {c.title} — {c.status}", "",
            f"Paper (hand): $${c.hand_latex}$$", "",
            f"Derived: $${c.derived_latex}$$", "",
            f"Symbolic residual: `{c.symbolic_residual}`", "",
            c.note, "",
        ]
    return "\n".join(lines).rstrip() + "\n"
