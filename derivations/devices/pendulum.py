"""The pendulum TMD of variable length: a bob of mass m on an arm of length L(t) hung from the host.

Energies (the derivation does the rest): the pivot rides on the host at x; the bob hangs at the
angle θ from the vertical, at (x + L sin θ, −L cos θ) from the pivot's rest position. L(t) is a
specified input (the tuner sets it within [length_min, length_max] through the actuator's lag and
rate, as it sets β for the SARTMD), so every L̇ term — the Coriolis term 2 m L L̇ θ̇ and the
radial ones — comes out of Lagrange's equations, and the actuator's power P_act = −∂L/∂t
(with U = −m g L cos θ: lifting the bob against gravity and against the centrifugal pull) is
derived, not assumed. The runtime integrates the full sin θ equations (no small-angle shortcut);
the tuning law is the derivation's linearization about θ = 0 (``symbolic.tuning``): M̄ = m L²
(kg·m²), K̄ = m g L (N·m/rad), ω = √(g/L), L(ω) = g/ω².

Damping: a rotational viscous damper at the pivot, torque −c_θ θ̇ on the arm (c_θ in N·m·s/rad),
written as the force −(c_θ θ̇/L) e_θ on the bob (e_θ ⟂ the arm) with its reaction on the pivot:
its power is −c_θ θ̇², whatever L(t) does. Its damping ratio at a frozen length is
ζ = c_θ / (2 m L² ω) = c_θ / (2 m √g L^{3/2}).

The stroke is the angle θ (rad); the bob's horizontal travel relative to the host is L sin θ.
"""

from __future__ import annotations

import sympy as sp
from sympy.physics.mechanics import Point, ReferenceFrame, dynamicsymbols

from sartmd_sym.constants import G
from sartmd_sym.derivations.energies import half, host_velocity, on_sdof_host
from sartmd_sym.derivations.symbols import P, m, x
from sartmd_sym.schema import REQUIRED, Coupling, DampingRule, DeviceSpec, Field, Tunable
from sartmd_sym.symbolic.model import EnergyModel, Load

theta_p = dynamicsymbols("theta_p")  # the pendulum's angle from the vertical (its stroke)
L = dynamicsymbols("L")  # the arm's length, a specified function of time
g, c_theta = sp.symbols("g c_theta", positive=True)
SYMBOLS = {
    "theta_p": ("rad", "pendulum angle from the vertical (the pendulum's stroke, relative to the host)"),
    "L": ("m", "pendulum length L(t), pivot to bob"),
    "g": ("m/s^2", "gravitational acceleration"),
    "c_theta": ("N*m*s/rad", "rotational viscous damping coefficient of the pendulum's pivot"),
}

_POS = dict(lo=0.0, lo_open=True)

DEVICE = DeviceSpec(
    kind="pendulum",
    title="pendulum tuned mass damper of variable length (semi-active)",
    fields=(
        Field("absorber", "mass", "float", "kg", "Mass m of the pendulum's bob, a point mass.",
              default=REQUIRED, symbol="m", **_POS),
        Field("absorber", "length", "float", "m",
              "Nominal length L0 of the pendulum, pivot to bob, within [length_min, length_max]; "
              "default the middle of the range: the length a linear analysis or a passive optimisation "
              "freezes it at and the one damping_ratio refers to.", **_POS),
        Field("absorber", "length_min", "float", "m", "Shortest length L of the pendulum.",
              default=REQUIRED, **_POS),
        Field("absorber", "length_max", "float", "m", "Longest length L of the pendulum; > length_min.",
              default=REQUIRED, **_POS),
        Field("absorber", "damping", "float", "N*m*s/rad",
              "Rotational viscous damping coefficient c_theta of the pivot: the torque "
              "-c_theta dtheta/dt on the arm (a force -c_theta (dtheta/dt) / L on the bob, normal to the "
              "arm); overrides damping_ratio.", lo=0.0),
        Field("absorber", "damping_ratio", "float", "-",
              "Damping ratio zeta of the pendulum at its nominal length L0: "
              "c_theta = 2 zeta m L0**2 sqrt(g / L0).", lo=0.0, hi=1.0, hi_open=True),
        Field("absorber", "gravity", "float", "m/s^2",
              "Gravitational acceleration g (the default is standard gravity, constants.G).",
              default=G, symbol="g", **_POS),
    ),
    couplings=(Coupling("on_host", "pendulum_2dof", "the pivot rides on the host; the bob swings at theta"),),
    alone_model="pendulum",
    stroke="theta_p",
    tunable=Tunable("length", "m", input="L", scale=None, range_keys=("length_min", "length_max"),
                    doc="pendulum length L, pivot to bob", nominal="length"),
    damping=DampingRule(symbol="c_theta", stiffness=None),
    stroke_lever="L",
)

PARAMS = (m, g, c_theta)


def _bob(frame: ReferenceFrame, pivot_velocity) -> tuple[Point, Point, object]:
    """The pivot and the bob as points of ``frame``, and the bob's velocity."""
    e_r = sp.sin(theta_p) * frame.x - sp.cos(theta_p) * frame.y  # pivot to bob, unit
    pivot = Point("O")
    pivot.set_vel(frame, pivot_velocity * frame.x)
    bob = Point("Bob")
    v_bob = pivot_velocity * frame.x + (L * e_r).dt(frame)
    bob.set_vel(frame, v_bob)
    return pivot, bob, v_bob


def _damper(frame: ReferenceFrame, pivot: Point, bob: Point) -> tuple:
    """The pivot's rotational dashpot as a force on the bob normal to the arm, and its reaction."""
    e_theta = sp.cos(theta_p) * frame.x + sp.sin(theta_p) * frame.y
    f = -(c_theta * theta_p.diff() / L) * e_theta
    return (Load("pivot damper (bob)", "dissipative", bob, f),
            Load("pivot damper (pivot)", "dissipative", pivot, -f))


def _energies(pivot_velocity):
    frame = ReferenceFrame("N")
    pivot, bob, v_bob = _bob(frame, pivot_velocity)
    T = half * m * v_bob.dot(v_bob)
    U = -m * g * L * sp.cos(theta_p)
    return frame, pivot, bob, T, U


def alone() -> EnergyModel:
    """The pendulum on a fixed pivot: q = (θ,), a force P on the bob normal to the arm (so that P
    does no work through L̇: a horizontal force's share P L̇ sin θ would be the actuator's)."""
    frame, pivot, bob, T, U = _energies(sp.S.Zero)
    e_theta = sp.cos(theta_p) * frame.x + sp.sin(theta_p) * frame.y
    return EnergyModel(
        name="pendulum", title="variable-length pendulum on a fixed pivot", source="energies (not in the paper)",
        q=(theta_p,), T_raw=sp.expand(sp.simplify(T)), constraints=(), U=U,
        loads=(Load("P", "external", bob, P * e_theta),) + _damper(frame, pivot, bob),
        frame=frame, inputs=(P, L), params=PARAMS, stroke=theta_p,
    )


def models() -> tuple:
    """The pendulum alone, then hung from the SDOF primary (q = (x, θ)); the pivot moves with the
    host's absolute velocity ẋ_g + ẋ (x relative to the ground)."""
    frame, pivot, bob, T, U = _energies(host_velocity())
    coupled = on_sdof_host("pendulum_2dof", "primary + variable-length pendulum TMD", "energies (not in the paper)",
                           T_dev=sp.expand(sp.simplify(T)), constraints=(), U_dev=U, damper=None,
                           inputs=(P, L), params=PARAMS, stroke=theta_p,
                           device_loads=_damper_on)
    return alone(), coupled


def _damper_on(frame: ReferenceFrame, primary: Point) -> tuple:
    """The pivot damper in the host model's frame, the pivot being the host's point."""
    _, bob, _ = _bob(frame, x.diff())
    return _damper(frame, primary, bob)
