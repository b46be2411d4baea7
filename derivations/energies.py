"""The models, written only as energies (T, U) and nonconservative loads (δW_nc).

Each builder returns an :class:`~sartmd_sym.symbolic.model.EnergyModel`. Equations of motion are
never written here: :func:`sartmd_sym.symbolic.lagrange.derive` obtains them with
``sympy.physics.mechanics.LagrangesMethod``. The flywheel radius R2(t) is a specified function of
time, so every Ṙ2 term in the equations is produced by the derivation.

Models (paper section in brackets):

- ``rolling_sdof``   a solid cylinder rolling without slip on a spring and dashpot [eqs 1-7]
- ``sartmd``         the SARTMD on its own, general M1, M2, M_case, R1, R2(t), r_g [eqs 8-11]
- ``primary_sdof``   the bare primary structure (the uncontrolled case)
- ``tmd_2dof``       primary + classical TMD, stroke coordinate u = y - x
- ``sartmd_2dof_rack_on_primary``  primary + SARTMD, the gear rolls on a rack fixed to the
  primary: θ1 = u/R1 with u the box displacement relative to the primary (the device as built)
- ``sartmd_2dof_inertial``  primary + SARTMD with the rotation referenced to an inertial frame,
  θ1 = (x + u)/R1: the "equivalent TMD of mass M̄" the paper reasons with

The two-degree-of-freedom models all use q = (x, u): x the primary's absolute displacement and
u the absorber's stroke relative to it, so the runtime treats them alike.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import Point, ReferenceFrame

from sartmd_sym.derivations.symbols import (
    C, C_p, K, K_p, M, M1, M2, M_case, M_p, P, R, R1, R2, c, k, m, r_g, theta0, theta1, theta2,
    u, u0, x,
)
from sartmd_sym.symbolic.model import EnergyModel, Load

half = sp.Rational(1, 2)


def _frame_and_point(name: str, velocity) -> tuple[ReferenceFrame, Point]:
    frame = ReferenceFrame("N")
    point = Point(name)
    point.set_vel(frame, velocity * frame.x)
    return frame, point


def rolling_sdof() -> EnergyModel:
    """Solid cylinder (J = ½ M R²) rolling without slip, spring K, dashpot C, force P."""
    frame, centre = _frame_and_point("O", u0.diff())
    J = half * M * R**2
    return EnergyModel(
        name="rolling_sdof",
        title="rolling cylinder without slip (SDOF)",
        source="eqs 1-7",
        q=(u0,),
        T_raw=half * M * u0.diff() ** 2 + half * J * theta0.diff() ** 2,
        constraints=((theta0, u0 / R),),
        U=half * K * u0**2,
        loads=(
            Load("P", "external", centre, P * frame.x),
            Load("damper C", "dissipative", centre, -C * u0.diff() * frame.x),
        ),
        frame=frame,
        inputs=(P,),
        params=(M, R, K, C),
    )


def _sartmd_kinetic(v_box, theta1_of) -> tuple[sp.Expr, tuple]:
    """T of the device: box + gear + flywheel translate at v_box; J1 = ½ M1 R1², J2 = M2 R2(t)²."""
    J1 = half * M1 * R1**2
    J2 = M2 * R2**2  # the expanding masses sit on a rim of radius R2 ("hollow disk")
    T = (half * (M1 + M2 + M_case) * v_box**2
         + half * J1 * theta1.diff() ** 2 + half * J2 * theta2.diff() ** 2)
    constraints = ((theta2, r_g * theta1), (theta1, theta1_of))
    return T, constraints


SARTMD_PARAMS = (M1, M2, M_case, R1, r_g, K, C)


def sartmd() -> EnergyModel:
    """The SARTMD alone: box on rails, gear M1 rolling on a fixed rack, flywheel M2 via r_g."""
    frame, box = _frame_and_point("B", u.diff())
    T, constraints = _sartmd_kinetic(u.diff(), u / R1)
    return EnergyModel(
        name="sartmd",
        title="SARTMD on its own (general M1, M2, M_case, R2(t))",
        source="eqs 8-11",
        q=(u,),
        T_raw=T,
        constraints=constraints,
        U=half * K * u**2,
        loads=(
            Load("P", "external", box, P * frame.x),
            Load("damper C", "dissipative", box, -C * u.diff() * frame.x),
        ),
        frame=frame,
        inputs=(P, R2),
        params=SARTMD_PARAMS,
    )


def primary_sdof() -> EnergyModel:
    """The primary structure alone (translational SDOF): the uncontrolled reference."""
    frame, primary = _frame_and_point("S", x.diff())
    return EnergyModel(
        name="primary_sdof",
        title="primary structure alone (uncontrolled)",
        source="Section 5",
        q=(x,),
        T_raw=half * M_p * x.diff() ** 2,
        constraints=(),
        U=half * K_p * x**2,
        loads=(
            Load("P", "external", primary, P * frame.x),
            Load("damper C_p", "dissipative", primary, -C_p * x.diff() * frame.x),
        ),
        frame=frame,
        inputs=(P,),
        params=(M_p, K_p, C_p),
    )


def _two_dof_loads(frame, spring_damper_c):
    """P and the primary's dashpot on the primary; the absorber dashpot acts on the stroke u̇."""
    primary = Point("S")
    primary.set_vel(frame, x.diff() * frame.x)
    box = Point("B")
    box.set_vel(frame, (x.diff() + u.diff()) * frame.x)
    f_abs = -spring_damper_c * u.diff() * frame.x  # on the box; reaction on the primary
    return (
        Load("P", "external", primary, P * frame.x),
        Load("damper C_p", "dissipative", primary, -C_p * x.diff() * frame.x),
        Load("absorber damper (box)", "dissipative", box, f_abs),
        Load("absorber damper (primary)", "dissipative", primary, -f_abs),
    )


def tmd_2dof() -> EnergyModel:
    """Primary + classical TMD of mass m, spring k, dashpot c."""
    frame = ReferenceFrame("N")
    return EnergyModel(
        name="tmd_2dof",
        title="primary + classical TMD",
        source="Section 5 (TMD case)",
        q=(x, u),
        T_raw=half * M_p * x.diff() ** 2 + half * m * (x.diff() + u.diff()) ** 2,
        constraints=(),
        U=half * K_p * x**2 + half * k * u**2,
        loads=_two_dof_loads(frame, c),
        frame=frame,
        inputs=(P,),
        params=(M_p, K_p, C_p, m, k, c),
    )


def _sartmd_2dof(name: str, title: str, theta1_of, notes: tuple) -> EnergyModel:
    frame = ReferenceFrame("N")
    T_dev, constraints = _sartmd_kinetic(x.diff() + u.diff(), theta1_of)
    return EnergyModel(
        name=name,
        title=title,
        source="Section 5, eqs 20-26",
        q=(x, u),
        T_raw=half * M_p * x.diff() ** 2 + T_dev,
        constraints=constraints,
        U=half * K_p * x**2 + half * K * u**2,
        loads=_two_dof_loads(frame, C),
        frame=frame,
        inputs=(P, R2),
        params=(M_p, K_p, C_p) + SARTMD_PARAMS,
        notes=notes,
    )


def sartmd_2dof_rack_on_primary() -> EnergyModel:
    """Primary + SARTMD; the rack is fixed to the primary, so the gear turns with the stroke."""
    return _sartmd_2dof(
        "sartmd_2dof_rack_on_primary",
        "primary + SARTMD, gear rolling on a rack fixed to the primary",
        u / R1,
        ("θ1 = u/R1: the gear rolls on the primary, so its rotation follows the stroke u.",),
    )


def sartmd_2dof_inertial() -> EnergyModel:
    """Primary + SARTMD with the rotation referenced to an inertial frame (rack on the ground)."""
    return _sartmd_2dof(
        "sartmd_2dof_inertial",
        "primary + SARTMD, rotation referenced to an inertial frame",
        (x + u) / R1,
        ("θ1 = (x + u)/R1: the gear's rotation follows the box's absolute displacement.",),
    )


def all_models() -> tuple[EnergyModel, ...]:
    """Every model, in the order ``make derive`` writes them."""
    return (
        rolling_sdof(),
        sartmd(),
        primary_sdof(),
        tmd_2dof(),
        sartmd_2dof_rack_on_primary(),
        sartmd_2dof_inertial(),
    )
