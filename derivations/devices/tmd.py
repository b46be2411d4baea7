"""The classical tuned mass damper: a mass m on a spring k and a dashpot c (passive)."""

from __future__ import annotations

from sartmd_sym.derivations.energies import alone_on_rigid_host, box_velocity, half, on_sdof_host
from sartmd_sym.derivations.symbols import P, c, k, m, u
from sartmd_sym.schema import REQUIRED, Coupling, DampingRule, DeviceSpec, Field
from sartmd_sym.symbolic.model import EnergyModel

SYMBOLS: dict = {}  # m, k, c are in the base glossary

DEVICE = DeviceSpec(
    kind="tmd",
    title="classical tuned mass damper",
    fields=(
        Field("absorber", "mass", "float", "kg", "Absorber mass m.", lo=0.0, lo_open=True,
              default=REQUIRED, symbol="m"),
        Field("absorber", "stiffness", "float", "N/m", "Stiffness k of the absorber spring.",
              lo=0.0, lo_open=True, default=REQUIRED, symbol="k"),
        Field("absorber", "damping_ratio", "float", "-",
              "Damping ratio zeta of the absorber: c = 2 zeta sqrt(k m).",
              lo=0.0, hi=1.0, hi_open=True),
        Field("absorber", "damping", "float", "N*s/m",
              "Damping coefficient c of the absorber; overrides damping_ratio.", lo=0.0),
    ),
    couplings=(Coupling("on_host", "tmd_2dof", "the mass rides on the host through k and c"),),
    alone_model="tmd",
    stroke="u",
    damping=DampingRule(symbol="c"),
)


def alone() -> EnergyModel:
    """The TMD on a rigid host: mass m, spring k, dashpot c, force P on the mass."""
    return alone_on_rigid_host("tmd", "classical TMD on a rigid host", "Section 5 (TMD case)",
                               T=half * m * u.diff() ** 2, U=half * k * u**2, damper=c,
                               inputs=(P,), params=(m, k, c))


def models() -> tuple:
    """The TMD alone, then on the SDOF primary (stroke u = y - x)."""
    return (
        alone(),
        on_sdof_host("tmd_2dof", "primary + classical TMD", "Section 5 (TMD case)",
                     T_dev=half * m * box_velocity() ** 2, constraints=(),
                     U_dev=half * k * u**2, damper=c, inputs=(P,), params=(m, k, c)),
    )


