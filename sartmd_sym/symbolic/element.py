"""Linear element matrices from a derived model: M, C, K and the load of a specified input.

For a model linear in its coordinates, Lagrange's M q̈ = F gives K = −∂F/∂q, C = −∂F/∂q̇ and,
for a specified input s whose second derivative appears (a ground displacement), the load
coefficient G = ∂F/∂s̈ (so the element equations are M q̈ + C q̇ + K q = G s̈). The derivation
checks that F is exactly −C q̇ − K q + G s̈ and refuses otherwise.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.physics.mechanics import dynamicsymbols

from sartmd_sym.symbolic.lagrange import DerivedModel

t = dynamicsymbols._t


@dataclass(frozen=True)
class ElementMatrices:
    """M, C, K (n × n) and G (n) of a linear element, in its parameters."""

    name: str
    M: sp.Matrix
    C: sp.Matrix
    K: sp.Matrix
    G: sp.Matrix
    params: tuple


def element_matrices(derived: DerivedModel, input_symbol) -> ElementMatrices:
    """The element matrices of ``derived``, with ``input_symbol`` the specified input whose
    second derivative loads the element (the ground displacement)."""
    q = sp.Matrix(derived.q)
    qd = sp.Matrix(derived.qd)
    sdd = input_symbol.diff(t, 2)
    F = derived.forcing
    K = -F.jacobian(q)
    C = -F.jacobian(qd)
    G = F.diff(sdd)
    residual = (F + C * qd + K * q - G * sdd).applyfunc(sp.expand)
    if residual != sp.zeros(*F.shape) or derived.mass_matrix.free_symbols & set(q):
        raise ValueError(f"{derived.name}: not linear in its coordinates (residual {residual})")
    return ElementMatrices(derived.name, derived.mass_matrix.applyfunc(sp.expand),
                           C.applyfunc(sp.expand), K.applyfunc(sp.expand), G.applyfunc(sp.expand),
                           tuple(derived.model.params))
