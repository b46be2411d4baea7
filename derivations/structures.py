"""Structures as energies: one storey of a shear frame, the element N storeys are assembled from.

A storey joins floor i−1 (below) to floor i (above). Coordinates are displacements relative to
the ground, whose own displacement x_g(t) is a specified input, so ground motion enters through
the energies: the floor's absolute velocity is ẋ_g + ẋ_i.

    T = ½ m (ẋ_g + ẋ_i)²        the floor mass sits on the upper node
    U = ½ k (x_i − x_{i−1})²     the storey's lateral stiffness
    δW = −c (ẋ_i − ẋ_{i−1}) δ(x_i − x_{i−1})   a dashpot across the storey

Lagrange gives the element's mass, damping and stiffness matrices and the ground load (the
coefficient of ẍ_g), which `sartmd_sym.structures.shear_frame` assembles for any number of storeys.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import Point, ReferenceFrame, dynamicsymbols

from sartmd_sym.symbolic.model import EnergyModel, Load

x_lo, x_up = dynamicsymbols("x_lo x_up")  # floor below and floor above, relative to the ground
from sartmd_sym.derivations.symbols import x_g  # noqa: E402  ground displacement, a specified input
m_s, k_s, c_s = sp.symbols("m_s k_s c_s", positive=True)  # floor mass, storey stiffness, dashpot

SYMBOLS = {
    "x_lo": ("m", "displacement of the floor below, relative to the ground"),
    "x_up": ("m", "displacement of the floor above, relative to the ground"),
    "x_g": ("m", "ground displacement"),
    "m_s": ("kg", "floor mass"),
    "k_s": ("N/m", "storey stiffness"),
    "c_s": ("N*s/m", "storey dashpot"),
}


def storey() -> EnergyModel:
    """One storey element: T, U and its dashpot (see the module docstring)."""
    half = sp.Rational(1, 2)
    frame = ReferenceFrame("N")
    lower, upper = Point("L"), Point("U")
    lower.set_vel(frame, x_lo.diff() * frame.x)
    upper.set_vel(frame, x_up.diff() * frame.x)
    f = -c_s * (x_up.diff() - x_lo.diff()) * frame.x
    return EnergyModel(
        name="storey", title="one storey of a shear frame (element)", source="structures",
        q=(x_lo, x_up), T_raw=half * m_s * (x_g.diff() + x_up.diff()) ** 2, constraints=(),
        U=half * k_s * (x_up - x_lo) ** 2,
        loads=(Load("storey dashpot (upper)", "dissipative", upper, f),
               Load("storey dashpot (lower)", "dissipative", lower, -f)),
        frame=frame, inputs=(x_g,), params=(m_s, k_s, c_s),
    )
