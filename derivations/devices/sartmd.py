"""The semiactive rolling TMD: box on rails, gear M1 rolling on a rack, flywheel M2 of radius R2(t).

Energies (the derivation does the rest): the box, gear and flywheel translate with the box; the
gear (a solid disk, J1 = ½ M1 R1²) rolls without slip, θ1 = (rack-relative travel)/R1; the
planetary gearbox turns the flywheel at θ2 = r_g θ1; the flywheel's masses sit on a rim of radius
R2(t) = β(t) R1 (J2 = M2 R2²), set by the umbrella mechanism. Two couplings to a host:

- ``inertial``: the rotation is referenced to an inertial frame (rack on the ground),
  θ1 = (x + u)/R1: the paper's "equivalent TMD of mass M̄" (a grounded inerter: a TMDI);
- ``rack_on_primary``: the rack is fixed to the host, θ1 = u/R1 (the device as described; at
  frozen β a TMD of mass m²/M̄ with an inerter M̄ − m across the stroke).
"""

from __future__ import annotations

from sympy.physics.mechanics import Point, ReferenceFrame

import sympy as sp

from sartmd_sym.derivations.energies import box_velocity, half, on_sdof_host, on_sdof_host_referenced
from sartmd_sym.derivations.symbols import (
    C, K, M1, M2, M_case, P, R1, R2, r_g, theta1, theta2, u, x, x_r,
)
from sartmd_sym.schema import (
    REQUIRED, Coupling, DampingRule, DeviceSpec, Field, MassSplit, Tunable,
)
from sartmd_sym.symbolic.model import EnergyModel, Load

#: What T leaves out unless asked: the rim masses' radial motion and the linkage.
iota_rad, m_ring, lambda_link = sp.symbols("iota_rad m_ring lambda_link", nonnegative=True)
SYMBOLS: dict = {
    "iota_rad": ("-", "switch (0 or 1) of the rim masses' radial kinetic energy ½ M2 Ṙ2²"),
    "m_ring": ("kg", "mass of the umbrella linkage's sliding ring (translates with the stroke s)"),
    "lambda_link": ("-", "linkage ratio dR2/ds of the umbrella (rim travel per ring stroke)"),
}

_POS = dict(lo=0.0, lo_open=True)

DEVICE = DeviceSpec(
    kind="sartmd",
    title="semiactive rolling tuned mass damper (variable-radius flywheel)",
    fields=(
        Field("absorber", "mass", "float", "kg",
              "Total mass M = M1 + M2 of the SARTMD (m_case is extra); may be omitted "
              "if m1 and m2 are given.", **_POS),
        Field("absorber", "stiffness", "float", "N/m", "Stiffness K of the absorber spring.",
              default=REQUIRED, symbol="K", **_POS),
        Field("absorber", "damping_ratio", "float", "-",
              "Damping ratio zeta of the absorber: c = 2 zeta sqrt(K Mbar(beta_mid)) "
              "with beta_mid the middle of [beta_min, beta_max].", lo=0.0, hi=1.0, hi_open=True),
        Field("absorber", "damping", "float", "N*s/m",
              "Damping coefficient C of the absorber; overrides damping_ratio.", lo=0.0),
        Field("absorber", "gear_ratio", "float", "-",
              "Gear ratio r_g of the SARTMD, nonzero; negative allowed (planetary configuration B) "
              "since only r_g**2 enters.", default=REQUIRED, symbol="r_g"),
        Field("absorber", "r1", "float", "m", "Radius R1 of the SARTMD's rolling gear.",
              default=REQUIRED, symbol="R1", **_POS),
        Field("absorber", "beta_min", "float", "-",
              "Smallest radius ratio beta = R2/R1 of the SARTMD.", default=REQUIRED, **_POS),
        Field("absorber", "beta_max", "float", "-",
              "Largest radius ratio beta = R2/R1 of the SARTMD; > beta_min.", default=REQUIRED, **_POS),
        Field("absorber", "m1", "float", "kg",
              "Mass M1 of the rolling gear, a solid disk; give with m2, else mass / 2.",
              symbol="M1", **_POS),
        Field("absorber", "m2", "float", "kg",
              "Mass M2 of the flywheel, on a rim of radius R2 = beta R1; give with m1, else mass / 2.",
              symbol="M2", **_POS),
        Field("absorber", "m_case", "float", "kg",
              "Mass M_case of the box and gearbox casing, translation only.",
              lo=0.0, default=0.0, symbol="M_case"),
        Field("absorber", "radial_inertia", "bool", "-",
              "Add the rim masses' radial kinetic energy ½ M2 Ṙ2² to T (false: the paper's T). "
              "R2(t) is prescribed, so it changes the actuator's force (by M2 R̈2), not the equations of motion.",
              default=False, symbol="iota_rad"),
        Field("absorber", "ring_mass", "float", "kg",
              "Mass m_ring of the umbrella's sliding ring, which moves with the stroke s, R2 = R2(0) + "
              "link_ratio s; T gains ½ m_ring ṡ² = ½ (m_ring / link_ratio²) Ṙ2².",
              lo=0.0, default=0.0, symbol="m_ring"),
        Field("absorber", "link_ratio", "float", "-",
              "Linkage ratio lambda = dR2/ds of the umbrella. A linear link: arms of "
              "length l hinged on the ring give R2 = R0 + sqrt(l² − (h − s)²), i.e. lambda = (h − s)/(R2 − R0), "
              "taken constant at its value in the working range.",
              default=1.0, symbol="lambda_link", **_POS),
    ),
    couplings=(
        Coupling("inertial", "sartmd_2dof_inertial",
                 "rotation referenced to an inertial frame (rack on the ground): theta1 = (x + u)/R1",
                 reference="ground"),
        Coupling("rack_on_primary", "sartmd_2dof_rack_on_primary",
                 "gear rolling on a rack fixed to the host: theta1 = u/R1", reference="host"),
        Coupling("rack_on_floor", "sartmd_3dof_rack_on_floor",
                 "gear rolling on a rack fixed to another floor k of a frame: theta1 = (x + u - x_r)/R1",
                 reference="floor"),
    ),
    alone_model="sartmd",
    stroke="u",
    tunable=Tunable("beta", "-", input="R2", scale="R1", range_keys=("beta_min", "beta_max"),
                    doc="radius ratio beta = R2/R1 of the flywheel"),
    damping=DampingRule(symbol="C"),
    mass_split=MassSplit("mass", ("m1", "m2"), (0.5, 0.5)),
)

PARAMS = (M1, M2, M_case, R1, r_g, K, C, iota_rad, m_ring, lambda_link)


def _kinetic(v_box, theta1_of):
    """T of the device: box + gear + flywheel translate at v_box; J1 = ½ M1 R1², J2 = M2 R2(t)²."""
    J1 = half * M1 * R1**2
    J2 = M2 * R2**2  # the expanding masses sit on a rim of radius R2 ("hollow disk")
    # the radius actuator's own inertia: the rim masses' radial motion (switched by iota_rad) and
    # the linkage's ring, ½ m_ring ṡ² with ṡ = Ṙ2/λ; R2 is prescribed, so these terms enter the
    # actuator's force and power, not the equations of motion of x, u
    M_radial = iota_rad * M2 + m_ring / lambda_link**2
    T = (half * (M1 + M2 + M_case) * v_box**2
         + half * J1 * theta1.diff() ** 2 + half * J2 * theta2.diff() ** 2
         + half * M_radial * R2.diff() ** 2)
    return T, ((theta2, r_g * theta1), (theta1, theta1_of))


def alone() -> EnergyModel:
    """The SARTMD alone: box on rails, gear M1 rolling on a fixed rack, flywheel M2 via r_g."""
    frame = ReferenceFrame("N")
    box = Point("B")
    box.set_vel(frame, u.diff() * frame.x)
    T, constraints = _kinetic(u.diff(), u / R1)
    return EnergyModel(
        name="sartmd", title="SARTMD on its own (general M1, M2, M_case, R2(t))", source="eqs 8-11",
        q=(u,), T_raw=T, constraints=constraints, U=half * K * u**2,
        loads=(Load("P", "external", box, P * frame.x),
               Load("damper C", "dissipative", box, -C * u.diff() * frame.x)),
        frame=frame, inputs=(P, R2), params=PARAMS, stroke=u,
    )


def _coupled(name: str, title: str, theta1_of, note: str) -> EnergyModel:
    T_dev, constraints = _kinetic(box_velocity(), theta1_of)  # the box's absolute velocity
    return on_sdof_host(name, title, "Section 5, eqs 20-26", T_dev=T_dev, constraints=constraints,
                        U_dev=half * K * u**2, damper=C, inputs=(P, R2), params=PARAMS, notes=(note,))


def models() -> tuple:
    """The SARTMD alone, then with the rack on the host, referenced to an inertial frame (the
    ground), and on another floor x_r (the ground's case with the ground moving as x_r)."""
    return (
        alone(),
        _coupled("sartmd_2dof_rack_on_primary",
                 "primary + SARTMD, gear rolling on a rack fixed to the primary", u / R1,
                 "θ1 = u/R1: the gear rolls on the primary, so its rotation follows the stroke u."),
        _coupled("sartmd_2dof_inertial",
                 "primary + SARTMD, rotation referenced to an inertial frame", (x + u) / R1,
                 "θ1 = (x + u)/R1: the gear's rotation follows the box's absolute displacement."),
        on_sdof_host_referenced(
            "sartmd_3dof_rack_on_floor", "host + SARTMD, gear rolling on a rack fixed to another floor",
            "energies (not in the paper)", T_dev=_kinetic(box_velocity(), (x + u - x_r) / R1)[0],
            constraints=_kinetic(box_velocity(), (x + u - x_r) / R1)[1], U_dev=half * K * u**2, damper=C,
            inputs=(P, R2), params=PARAMS,
            notes=("θ1 = (x + u − x_r)/R1: the rack is on the floor x_r, so the gear turns with the box "
                   "relative to that floor (x_r ≡ 0 is the inertial coupling).",)),
    )
