"""The variable-stiffness TMD: mass m on a spring whose stiffness k_v(t) an actuator sets.

U = ½ k_v(t) u²: a moving stiffness does work on the device, P_act = −∂L/∂t = ½ k̇_v u² (the
derivation's actuator power). The damping ratio is turned into c at mid-range stiffness.
"""

from __future__ import annotations

from sympy.physics.mechanics import dynamicsymbols

from sartmd_sym.derivations.energies import alone_on_rigid_host, box_velocity, half, on_sdof_host
from sartmd_sym.derivations.symbols import P, c, m, u, x
from sartmd_sym.schema import REQUIRED, Coupling, DampingRule, DeviceSpec, Field, Tunable

k_v = dynamicsymbols("k_v")  # the tunable stiffness, a specified function of time
SYMBOLS = {"k_v": ("N/m", "variable spring stiffness k_v(t)")}

_POS = dict(lo=0.0, lo_open=True)

DEVICE = DeviceSpec(
    kind="vs_tmd",
    title="variable-stiffness tuned mass damper",
    fields=(
        Field("absorber", "mass", "float", "kg", "Absorber mass m of the variable-stiffness TMD.",
              default=REQUIRED, symbol="m", **_POS),
        Field("absorber", "stiffness_min", "float", "N/m", "Smallest spring stiffness k_v.",
              default=REQUIRED, **_POS),
        Field("absorber", "stiffness_max", "float", "N/m",
              "Largest spring stiffness k_v; > stiffness_min.", default=REQUIRED, **_POS),
        Field("absorber", "damping_ratio", "float", "-",
              "Damping ratio zeta: c = 2 zeta sqrt(k_mid m) with k_mid the middle "
              "of [stiffness_min, stiffness_max].", lo=0.0, hi=1.0, hi_open=True),
        Field("absorber", "damping", "float", "N*s/m",
              "Damping coefficient c; overrides damping_ratio.", lo=0.0),
    ),
    couplings=(Coupling("on_host", "vs_tmd_2dof", "the mass rides on the host through k_v(t) and c"),),
    alone_model="vs_tmd",
    stroke="u",
    tunable=Tunable("k_v", "N/m", input="k_v", scale=None, range_keys=("stiffness_min", "stiffness_max"),
                    doc="spring stiffness k_v"),
    damping=DampingRule(symbol="c", stiffness=None),
)


def models() -> tuple:
    """The device alone on a rigid host, then on the SDOF primary."""
    alone = alone_on_rigid_host("vs_tmd", "variable-stiffness TMD on a rigid host", "energies (not in the paper)",
                                T=half * m * u.diff() ** 2, U=half * k_v * u**2, damper=c,
                                inputs=(P, k_v), params=(m, c))
    coupled = on_sdof_host("vs_tmd_2dof", "primary + variable-stiffness TMD", "energies (not in the paper)",
                           T_dev=half * m * box_velocity() ** 2, constraints=(),
                           U_dev=half * k_v * u**2, damper=c, inputs=(P, k_v), params=(m, c))
    return alone, coupled
