"""Derived equations → one Numba module per model, as deterministic text.

Every generated function has the signature ``f(t, x, u, p)`` (python-control's convention):

    t : float            time (s)
    x : float64[2n]      state, ``STATES`` order: coordinates then their rates
    u : float64[n_u]     inputs, ``INPUTS`` order (force, radius schedule and its rate)
    p : float64[n_p]     parameters, ``PARAMS`` order

The module text depends only on the expressions, the options below and the SymPy version, and is
byte-identical across runs; its second line is the sha256 of exactly those. Code is refused when
any free symbol of an expression is not mapped to an argument.
"""

from __future__ import annotations

import hashlib
import re
from dataclasses import dataclass

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols, msubs
from sympy.printing.pycode import PythonCodePrinter

from sartmd_sym.derivations.symbols import GLOSSARY, unit_of
from sartmd_sym.symbolic.lagrange import DerivedModel

t = dynamicsymbols._t

#: Codegen options; they are part of the hash.
OPTIONS = {"numba": "njit(cache=True)", "rhs_out": "inline always", "cse": "per function",
           "solve": "closed-form on M, F", "template": 2}
#: rhs_out is inlined into its callers at Numba IR level: the integrator calls it four times a
#: step, and an out-of-line call with array arguments costs more than the arithmetic.
RHS_DECORATOR = '@njit(cache=True, inline="always")'


class CodegenError(ValueError):
    """The expressions cannot be emitted as asked (an unmapped symbol, say)."""


@dataclass(frozen=True)
class Layout:
    """How the model's symbols map onto the arguments ``x``, ``u``, ``p``."""

    states: tuple[str, ...]
    inputs: tuple[str, ...]
    params: tuple[str, ...]
    subs: dict  # sympy object -> plain local Symbol
    unpack: tuple[str, ...]  # source lines binding the locals


def _name(obj) -> str:
    if isinstance(obj, sp.Derivative):
        base = obj.expr.func.__name__
        return base + "_dot" * sum(count for _, count in obj.variable_count)
    if isinstance(obj, sp.Symbol):
        return obj.name
    return obj.func.__name__


def layout(derived: DerivedModel) -> Layout:
    n = len(derived.q)
    states = [_name(q) for q in derived.q] + [_name(q) + "_dot" for q in derived.q]
    subs, unpack = {}, []
    for q, name in zip(derived.qd, states[n:]):
        subs[q] = sp.Symbol("s_" + name)
    for q, name in zip(derived.q, states[:n]):
        subs[q] = sp.Symbol("s_" + name)
    for i, name in enumerate(states):
        unpack.append(f"    s_{name} = x[{i}]")
    inputs = [_name(s) for s in derived.inputs]
    for s, name in sorted(zip(derived.inputs, inputs), key=lambda sn: -len(sn[1])):
        subs[s] = sp.Symbol("i_" + name)  # derivatives (longer names) substituted first
    for i, name in enumerate(inputs):
        unpack.append(f"    i_{name} = u[{i}]")
    params = [prm.name for prm in derived.model.params]
    for prm in derived.model.params:
        subs[prm] = sp.Symbol("p_" + prm.name)
    for i, name in enumerate(params):
        unpack.append(f"    p_{name} = p[{i}]")
    return Layout(tuple(states), tuple(inputs), tuple(params), subs, tuple(unpack))


def _plain(expr, lay: Layout, what: str) -> sp.Expr:
    """Substitute the arguments into ``expr``; refuse any symbol left unmapped."""
    ordered = sorted(lay.subs.items(), key=lambda kv: 0 if isinstance(kv[0], sp.Derivative) else 1)
    out = expr
    for old, new in ordered:
        out = msubs(out, {old: new}) if isinstance(old, sp.Derivative) else out.subs(old, new)
    allowed = set(lay.subs.values())
    leftover = {s for s in out.free_symbols if s not in allowed}
    leftover |= {f for f in out.atoms(sp.Function) if isinstance(f, sp.core.function.AppliedUndef)}
    leftover |= out.atoms(sp.Derivative)
    if leftover:
        names = ", ".join(sorted(str(s) for s in leftover))
        raise CodegenError(f"{what}: symbols not mapped to an argument of f(t, x, u, p): {names}")
    return out


class _Printer(PythonCodePrinter):
    def __init__(self):
        super().__init__({"fully_qualified_modules": True, "standard": "python3"})

    def _print_Rational(self, expr):  # 3/2 -> 1.5 exactly as Python would evaluate it
        return repr(float(expr)) if expr.q != 1 else f"{expr.p}.0"

    def _print_Integer(self, expr):
        return f"{int(expr)}.0" if abs(int(expr)) > 2 else str(int(expr))


def _emit(outputs: list[tuple[str, sp.Expr]], indent: str = "    ") -> list[str]:
    """cse over the outputs; lines assigning intermediates then each output name."""
    printer = _Printer()
    names = [name for name, _ in outputs]
    replacements, reduced = sp.cse([e for _, e in outputs], symbols=sp.numbered_symbols("w"),
                                   order="canonical")
    lines = [f"{indent}{sym} = {printer.doprint(val)}" for sym, val in replacements]
    lines += [f"{indent}{name} = {printer.doprint(val)}" for name, val in zip(names, reduced)]
    return lines


def _solve_lines(n: int) -> list[str]:
    """Closed-form solution a = M⁻¹ F of the small systems of these models (n = 1 or 2)."""
    if n == 1:
        return ["    a0 = F0 / M00"]
    if n == 2:
        return ["    det = M00 * M11 - M01 * M10",
                "    a0 = (M11 * F0 - M01 * F1) / det",
                "    a1 = (M00 * F1 - M10 * F0) / det"]
    raise CodegenError(f"closed-form solve is written for n <= 2 coordinates, got n = {n}")


HEADER = '''\
# Generated by `make derive` (sartmd derive) from derivations/energies.py, model {name!r}. DO NOT EDIT.
# sha256: {digest}
# sympy {sympy_version}
"""{title} ({source}), compiled with Numba.

Every function is ``f(t, x, u, p)``:
    t : float        time (s)
    x : float64[{nx}]  state, in STATES order
    u : float64[{nu}]  inputs, in INPUTS order
    p : float64[{np_}]  parameters, in PARAMS order
Dimensions: n = {n} generalized coordinates, 2n = {nx} states, n_u = {nu} inputs, n_p = {np_} params.

STATES (x):
{states_doc}
INPUTS (u):
{inputs_doc}
PARAMS (p):
{params_doc}
Equations of motion: M(x, u, p) q'' = F(t, x, u, p), from Lagrange's equations of T, U and
the loads' virtual work. Energy terms: dE/dt = P_ext + P_diss + P_act with E = T + U.
"""

import math

import numpy as np
from numba import njit

MODEL = {name!r}
SHA256 = {digest!r}
STATES = {states!r}
INPUTS = {inputs!r}
PARAMS = {params!r}
STATE_UNITS = {state_units!r}
INPUT_UNITS = {input_units!r}
PARAM_UNITS = {param_units!r}
'''


def _doc_rows(names, units) -> str:
    rows = []
    for i, (name, unit) in enumerate(zip(names, units)):
        base = name.replace("_dot", "")
        desc = GLOSSARY[base][1]
        rate = " (rate of)" if name.endswith("_dot") else ""
        rows.append(f"    [{i}] {name:<8} {unit:<10} {desc}{rate}")
    return "\n".join(rows)


_LOCAL = re.compile(r"\b[sip]_\w+")


def _function(name: str, doc: str, lay: Layout, body: list[str], ret: str, extra_args: str = "",
              decorator: str = "@njit(cache=True)") -> str:
    """One njit function; only the arguments the body uses are unpacked."""
    used = set(_LOCAL.findall("\n".join(body + [ret])))
    unpack = [line for line in lay.unpack if line.split("=")[0].strip() in used]
    return "\n".join(
        ["", "", decorator, f"def {name}(t, x, u, p{extra_args}):", f'    """{doc}"""']
        + unpack + body + [f"    return {ret}"]
    )


def module_source(derived: DerivedModel) -> str:
    """The full text of ``generated/<model>.py``."""
    lay = layout(derived)
    n = len(derived.q)
    Mp = [[_plain(derived.mass_matrix[i, j], lay, f"{derived.name}: M[{i},{j}]") for j in range(n)]
          for i in range(n)]
    Fp = [_plain(derived.forcing[i], lay, f"{derived.name}: F[{i}]") for i in range(n)]
    scalars = {
        "kinetic_energy": ("Kinetic energy T (J).", derived.T),
        "potential_energy": ("Potential energy U (J).", derived.U),
        "power_external": ("Power of the external force P_ext (W).", derived.P_ext),
        "power_dissipation": ("Power of the dashpots P_diss (W, <= 0).", derived.P_diss),
        "power_actuator": ("Power the radius actuator feeds in, P_act = -dT/dt at fixed x (W).",
                           derived.P_act),
        "effective_mass": ("Inertia coefficient of the last coordinate, M[n-1, n-1] (kg): the "
                           "absorber's effective mass M̄ (the primary's mass for an SDOF model).",
                           derived.mass_matrix[n - 1, n - 1]),
    }
    scalars = {k: (doc, _plain(e, lay, f"{derived.name}: {k}")) for k, (doc, e) in scalars.items()}

    mf = [(f"M{i}{j}", Mp[i][j]) for i in range(n) for j in range(n)] + [(f"F{i}", Fp[i]) for i in range(n)]
    digest_src = repr((derived.name, [sp.srepr(e) for _, e in mf],
                       [(k, sp.srepr(e)) for k, (_, e) in scalars.items()], sorted(OPTIONS.items()),
                       sp.__version__))
    digest = hashlib.sha256(digest_src.encode()).hexdigest()

    state_units = tuple(unit_of(s) for s in lay.states)
    input_units = tuple(unit_of(s) for s in lay.inputs)
    param_units = tuple(unit_of(s) for s in lay.params)
    text = HEADER.format(
        name=derived.name, digest=digest, sympy_version=sp.__version__, title=derived.model.title,
        source=derived.model.source, nx=2 * n, nu=len(lay.inputs), np_=len(lay.params), n=n,
        states_doc=_doc_rows(lay.states, state_units), inputs_doc=_doc_rows(lay.inputs, input_units),
        params_doc=_doc_rows(lay.params, param_units), states=lay.states, inputs=lay.inputs,
        params=lay.params, state_units=state_units, input_units=input_units, param_units=param_units,
    )
    mf_lines = _emit(mf)
    solve = _solve_lines(n)
    accs = ", ".join(f"a{i}" for i in range(n))
    parts = [text.rstrip("\n")]
    parts.append(_function(
        "rhs_out", "Write dx/dt into ``out`` (float64[2n]) and return it.", lay,
        mf_lines + solve + [f"    out[{i}] = s_{lay.states[n + i]}" for i in range(n)]
        + [f"    out[{n + i}] = a{i}" for i in range(n)], "out", extra_args=", out",
        decorator=RHS_DECORATOR,
    ))
    parts.append("\n".join([
        "", "", "@njit(cache=True)", "def rhs(t, x, u, p):", '    """dx/dt (float64[2n]), a new array."""',
        f"    return rhs_out(t, x, u, p, np.empty({2 * n}))",
    ]))
    parts.append(_function(
        "accelerations", "Generalized accelerations q'' (float64[n]).", lay,
        mf_lines + solve, f"np.array([{accs}])",
    ))
    mlist = ", ".join("[" + ", ".join(f"M{i}{j}" for j in range(n)) + "]" for i in range(n))
    parts.append(_function(
        "mass_matrix", "Mass matrix M (float64[n, n]).", lay,
        _emit([(f"M{i}{j}", Mp[i][j]) for i in range(n) for j in range(n)]), f"np.array([{mlist}])",
    ))
    parts.append(_function(
        "forcing", "Forcing F (float64[n]): M q'' = F.", lay,
        _emit([(f"F{i}", Fp[i]) for i in range(n)]), "np.array([" + ", ".join(f"F{i}" for i in range(n)) + "])",
    ))
    for fname, (doc, expr) in scalars.items():
        parts.append(_function(fname, doc, lay, _emit([("value", expr)]), "value"))
    return "\n".join(parts) + "\n"
