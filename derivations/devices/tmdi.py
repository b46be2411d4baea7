"""The tuned mass damper inerter (TMDI): a TMD (m, k, c) with an inerter of inertance b.

An inerter develops a force b × (relative acceleration of its terminals); its kinetic energy is
½ b (relative velocity)². One terminal is the mass, the other the *reference*:

- ``ground``: the inerter runs from the mass to the ground, ½ b (ẋ + u̇)² (a grounded inerter:
  to the host, under a force on the host, exactly a TMD of mass m + b);
- ``host``: the inerter runs from the mass to the host, in parallel with the spring and dashpot,
  ½ b u̇² (an inertial coupling the host feels: exactly a TMD of mass m²/(m + b), stiffness and
  damping scaled by (m/(m + b))², plus a rigid mass m b/(m + b) on the host);
- ``floor``: the inerter runs from the mass to another floor k of a shear frame (``reference =
  "floor:k"``), ½ b (ẋ + u̇ − ẋ_r)² with x_r that floor's displacement relative to the ground
  (x_r ≡ 0 is the grounded inerter).

On a rigid host all references are the same device: mass m + b on k and c (the tuning law).
"""

from __future__ import annotations

import sympy as sp

from sartmd_sym.derivations.energies import (
    alone_on_rigid_host, box_velocity, half, on_sdof_host, on_sdof_host_referenced,
)
from sartmd_sym.derivations.symbols import P, c, k, m, u, x, x_r
from sartmd_sym.schema import REQUIRED, Coupling, DampingRule, DeviceSpec, Field
from sartmd_sym.symbolic.model import EnergyModel

b = sp.Symbol("b", positive=True)  # inertance
SYMBOLS = {"b": ("kg", "inertance b of the TMDI's inerter")}

_POS = dict(lo=0.0, lo_open=True)

DEVICE = DeviceSpec(
    kind="tmdi",
    title="tuned mass damper inerter (TMD + inerter to the ground, the host or another floor)",
    fields=(
        Field("absorber", "mass", "float", "kg", "Absorber mass m of the TMDI.",
              default=REQUIRED, symbol="m", **_POS),
        Field("absorber", "stiffness", "float", "N/m", "Stiffness k of the TMDI's spring.",
              default=REQUIRED, symbol="k", **_POS),
        Field("absorber", "inertance", "float", "kg", "Inertance b of the TMDI's inerter.",
              default=REQUIRED, symbol="b", **_POS),
        Field("absorber", "damping_ratio", "float", "-",
              "Damping ratio zeta of the TMDI: c = 2 zeta sqrt(k (m + b)).",
              lo=0.0, hi=1.0, hi_open=True),
        Field("absorber", "damping", "float", "N*s/m",
              "Damping coefficient c of the TMDI; overrides damping_ratio.", lo=0.0),
    ),
    couplings=(
        Coupling("ground", "tmdi_2dof_ground", "inerter from the mass to the ground: ½ b (ẋ + u̇)²",
                 reference="ground"),
        Coupling("host", "tmdi_2dof_host", "inerter from the mass to the host, in parallel with k and c: ½ b u̇²",
                 reference="host"),
        Coupling("floor", "tmdi_3dof_floor",
                 "inerter from the mass to another floor k of a frame: ½ b (ẋ + u̇ − ẋ_r)²", reference="floor"),
    ),
    alone_model="tmdi",
    stroke="u",
    damping=DampingRule(symbol="c"),
    coupling_key="reference",
)

PARAMS = (m, b, k, c)


def alone() -> EnergyModel:
    """The TMDI on a rigid host (= the ground): mass m and inerter b on k and c."""
    return alone_on_rigid_host("tmdi", "TMDI on a rigid host", "energies (not in the paper)",
                               T=half * (m + b) * u.diff() ** 2, U=half * k * u**2, damper=c,
                               inputs=(P,), params=PARAMS)


def models() -> tuple:
    """The TMDI alone, then with the inerter to the ground, to the host, and to another floor."""
    v_box = box_velocity()  # absolute: ẋ_g + ẋ + u̇
    v_rel = x.diff() + u.diff()  # the box relative to the ground, what a grounded inerter sees
    return (
        alone(),
        on_sdof_host("tmdi_2dof_ground", "primary + TMDI, inerter to the ground", "energies (not in the paper)",
                     T_dev=half * m * v_box**2 + half * b * v_rel**2, constraints=(),
                     U_dev=half * k * u**2, damper=c, inputs=(P,), params=PARAMS),
        on_sdof_host("tmdi_2dof_host", "primary + TMDI, inerter to the host", "energies (not in the paper)",
                     T_dev=half * m * v_box**2 + half * b * u.diff() ** 2, constraints=(),
                     U_dev=half * k * u**2, damper=c, inputs=(P,), params=PARAMS),
        on_sdof_host_referenced(
            "tmdi_3dof_floor", "host + TMDI, inerter to another floor", "energies (not in the paper)",
            T_dev=half * m * v_box**2 + half * b * (v_rel - x_r.diff()) ** 2, constraints=(),
            U_dev=half * k * u**2, damper=c, inputs=(P,), params=PARAMS,
            notes=("The inerter's far terminal is on the floor x_r: it sees the box relative to that "
                   "floor, ẋ + u̇ − ẋ_r (x_r ≡ 0 is the grounded inerter).",)),
    )
