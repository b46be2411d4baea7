"""Energies → equations of motion, with Lagrange's equations (``LagrangesMethod``).

For a model with generalized coordinates q (n of them), :func:`derive` returns

    M(q, t) q̈ = F(q, q̇, t)            (mass matrix M: n × n, forcing F: n)

and the power terms of the energy balance along the motion. Because T depends on time through
R2(t), energy is *not* conserved: with E = T + U,

    dE/dt = P_ext + P_diss + P_act,   P_act = −∂L/∂t |_(q, q̇) = −∂T/∂t + ∂U/∂t

where P_act is the power the actuator of a specified input puts into the mechanical system:
for the SARTMD's radius it is −½ J̇2 θ̇2² (moving the masses outward while the flywheel spins
takes energy out); for a stiffness k(t) it is ½ k̇ u². The
identity follows from Lagrange's equations with a quadratic T; :func:`derive` checks it
symbolically for every model and refuses to return a model for which it does not close.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp
from sympy.physics.mechanics import LagrangesMethod, dynamicsymbols

from sartmd_sym.symbolic.model import EnergyModel

t = dynamicsymbols._t


@dataclass(frozen=True)
class DerivedModel:
    """Equations of motion and energy terms of one model.

    Attributes
    ----------
    model : EnergyModel
        What it was derived from.
    mass_matrix : sympy.Matrix
        M (n × n), in the units of the generalized coordinates' equations.
    forcing : sympy.Matrix
        F (n), everything but the q̈ terms, so that M q̈ = F.
    T, U : sympy.Expr
        Kinetic and potential energy (J).
    P_ext, P_diss, P_act : sympy.Expr
        Power of the external loads, of the dashpots, and of the radius actuator (W).
    P_ground : sympy.Expr
        Power the moving ground feeds in, F_g ẋ_g with F_g = d/dt ∂T/∂ẋ_g (the base shear's
        inertial part; it holds q̈, so it is not generated), 0 without a ground input (W).
    inputs : tuple
        Specified functions in input order, each followed by its first time derivative when that
        derivative appears in the equations or in P_act (``P, R2, R2'``).
    """

    model: EnergyModel
    mass_matrix: sp.Matrix
    forcing: sp.Matrix
    T: sp.Expr
    U: sp.Expr
    P_ext: sp.Expr
    P_diss: sp.Expr
    P_act: sp.Expr
    inputs: tuple
    P_ground: sp.Expr = sp.S.Zero

    @property
    def q(self) -> tuple:
        return self.model.q

    @property
    def qd(self) -> tuple:
        return tuple(qi.diff(t) for qi in self.model.q)

    @property
    def name(self) -> str:
        return self.model.name

    def force_residual(self, qdd) -> sp.Matrix:
        """M q̈ − F evaluated on the accelerations ``qdd`` of another equation set (N, or N·m).

        Zero exactly when ``qdd`` are this model's accelerations (M is nonsingular).
        """
        return (self.mass_matrix * sp.Matrix(qdd) - self.forcing).applyfunc(sp.cancel)

    def power_residual(self, qdd) -> sp.Expr:
        """dE/dt − (P_ext + P_diss + P_act) along a motion with accelerations ``qdd`` (W).

        :func:`derive` proves dE/dt − ΣP = q̇ᵀ (M q̈ − F) identically, so along the model's own
        motion the balance closes; along the motion of another equation set (the paper's) this is
        the power that set creates or destroys, measured with this model's energies.
        """
        qd = sp.Matrix(self.qd)
        return sp.cancel((qd.T * self.force_residual(qdd))[0, 0])

    def energy_balance_identity(self) -> sp.Expr:
        """dE/dt − ΣP − q̇ᵀ(M q̈ − F), with q̈ left symbolic: identically zero for a sound model
        (E = T + U; a moving ground's power is P_ground, or P_act for a model that does not name
        its ground)."""
        qdd = sp.Matrix([qi.diff(t, 2) for qi in self.q])
        qd = sp.Matrix(self.qd)
        balance = (self.T + self.U).diff(t) - (self.P_ext + self.P_diss + self.P_act + self.P_ground)
        return sp.expand(balance - (qd.T * (self.mass_matrix * qdd - self.forcing))[0, 0])


def actuator_power(T: sp.Expr, specified: tuple, U: sp.Expr = sp.S.Zero) -> sp.Expr:
    """Σ F_s ṡ over the specified inputs s (R2(t), a stiffness k(t)), F_s = ``actuator_force``:
    the power the inputs' actuators feed into the mechanical system. Where T has no ṡ this is
    −∂L/∂t = −∂T/∂t + ∂U/∂t at fixed q, q̇; a radial kinetic energy ½ M ṡ² adds M s̈ ṡ (the
    actuator also accelerates its own inertia)."""
    total = sp.S.Zero
    for s in specified:
        total += actuator_force(T, U, s) * s.diff(t)
    return sp.expand(total)


def actuator_force(T: sp.Expr, U: sp.Expr, r) -> sp.Expr:
    """The generalized force the actuator of the specified input ``r(t)`` must exert on it (N for
    a length r): F = d/dt ∂T/∂ṙ − ∂T/∂r + ∂U/∂r at the motion's q, q̇ (Lagrange's equation of r
    with r a coordinate), so that F·ṙ = −∂L/∂t = P_act when T has no ṙ terms.

    The d/dt ∂T/∂ṙ term (a radial kinetic energy ½ M ṙ²) brings r̈ in; the caller maps it to an
    input. Without such terms F = ∂U/∂r − ∂T/∂r: for the SARTMD the centrifugal pull of the rim
    masses, −M2 r_g² R2 θ̇1² (negative: the masses pull outwards, the actuator holds them in).
    """
    dummy, dummy_dot = sp.Dummy("r"), sp.Dummy("r_dot")
    rdot = r.diff(t)
    T_ = T.subs(rdot, dummy_dot).subs(r, dummy)
    U_ = U.subs(rdot, dummy_dot).subs(r, dummy)
    dT_r = sp.diff(T_, dummy).subs(dummy_dot, rdot).subs(dummy, r)
    dU_r = sp.diff(U_, dummy).subs(dummy_dot, rdot).subs(dummy, r)
    p_r = sp.diff(T_, dummy_dot).subs(dummy_dot, rdot).subs(dummy, r)
    return sp.expand(p_r.diff(t) - dT_r + dU_r)


def derive(model: EnergyModel) -> DerivedModel:
    """Apply Lagrange's equations to ``model``; verify the energy balance closes."""
    T, U = model.T, sp.expand(model.U)
    lm = LagrangesMethod(T - U, list(model.q), forcelist=model.forcelist, frame=model.frame)
    lm.form_lagranges_equations()
    mass = sp.Matrix(lm.mass_matrix).applyfunc(sp.expand)
    forcing = sp.Matrix(lm.forcing).applyfunc(lambda e: sp.collect(sp.expand(e), [qi.diff(t) for qi in model.q]))

    specified = tuple(s for s in model.inputs if (T.has(s) or U.has(s)) and s is not model.ground)
    P_act = actuator_power(T, specified, U)
    P_ground = actuator_power(T, (model.ground,), U) if model.ground is not None else sp.S.Zero
    inputs = []
    for s in model.inputs:
        inputs.append(s)
        for order in (1, 2):  # a rate or an acceleration the equations or P_act contain
            d = s.diff(t, order)
            if forcing.has(d) or mass.has(d) or P_act.has(d):
                inputs.append(d)
    derived = DerivedModel(
        model=model,
        mass_matrix=mass,
        forcing=forcing,
        T=T,
        U=U,
        P_ext=model.load_power("external"),
        P_diss=model.load_power("dissipative"),
        P_act=P_act,
        inputs=tuple(inputs),
        P_ground=P_ground,
    )
    residual = sp.simplify(derived.energy_balance_identity())
    if residual != 0:
        raise RuntimeError(f"{model.name}: the energy balance does not close: {residual}")
    return derived


def derive_all(models) -> dict[str, DerivedModel]:
    return {mdl.name: derive(mdl) for mdl in models}
