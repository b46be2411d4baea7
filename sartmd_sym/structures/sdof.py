"""Structure kind ``sdof``: the single-degree-of-freedom primary (mass, spring, dashpot on the ground).

Its keys are those of the ``[primary]`` section, which `sartmd_sym.config` keeps accepting (the
same `FIELDS` with section ``primary``). A run on it uses the device models' own host (the
parameters M_p, K_p, C_p of ``generated/``, coordinate ``x``); `assemble` gives the same
structure as a one-storey frame, M = [M], C = [C], K = [K], G = [−M].
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from sartmd_sym import rules
from sartmd_sym.schema import REQUIRED, DampingRule, Field, dataclass_from_fields
from sartmd_sym.structures import StructureSpec
from sartmd_sym.structures.shear_frame import shear_frame

__all__ = ["STRUCTURE", "FIELDS", "DAMPING", "PrimaryConfig"]

_KIND = ("sdof",)
_POSITIVE = {"lo": 0.0, "lo_open": True}

#: The kind's keys (their docs the meaning only; units, bounds and defaults are the Fields').
FIELDS = (
    Field("structure", "mass", "float", "kg", "Mass M of the primary structure.",
          default=REQUIRED, symbol="M_p", kinds=_KIND, **_POSITIVE),
    Field("structure", "stiffness", "float", "N/m", "Stiffness K of the primary structure.",
          default=REQUIRED, symbol="K_p", kinds=_KIND, **_POSITIVE),
    Field("structure", "damping_ratio", "float", "-",
          "Viscous damping ratio zeta of the primary; 0 is an undamped primary; give it or damping.",
          lo=0.0, hi=1.0, hi_open=True, kinds=_KIND),
    Field("structure", "damping", "float", "N*s/m",
          "Viscous damping coefficient C of the primary; overrides damping_ratio.", lo=0.0, kinds=_KIND),
)

#: The damping as a coefficient (``damping``, wins) or a ratio (``damping_ratio``): C_p = 2 ζ √(K M).
DAMPING = DampingRule(symbol="C_p")


@dataclass_from_fields(FIELDS)
class PrimaryConfig:
    """Primary structure (section ``[primary]``): a single-degree-of-freedom oscillator; a key not
    given is None."""

    @property
    def c(self) -> float:
        """Damping coefficient (N s/m): ``damping`` if given, else ``2 zeta sqrt(K M)``."""
        if self.damping is not None:
            return self.damping
        zeta = self.damping_ratio if self.damping_ratio is not None else 0.0
        return rules.damping_coefficient(zeta, self.stiffness, self.mass)

    @property
    def omega_n(self) -> float:
        """Undamped natural circular frequency ``sqrt(K / M)`` (rad/s)."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def f_n(self) -> float:
        """Undamped natural frequency ``sqrt(K / M) / (2 pi)`` (Hz)."""
        return self.omega_n / (2.0 * math.pi)


def check(values: Mapping[str, Any]) -> None:
    """No rule between the keys ``values`` (name → value read) beyond `DAMPING`, which
    `sartmd_sym.config` applies as it does a device's damping rule."""


def assemble(primary):
    """The primary ``primary`` (attributes ``mass``, ``stiffness`` and the damping coefficient
    ``c``) as a one-storey `~sartmd_sym.structures.shear_frame.ShearFrame`."""
    return shear_frame([primary.mass], [primary.stiffness], storey_damping=[primary.c])


#: The kind: one floor, the device models' host coordinate ``x`` relative to the ground.
STRUCTURE = StructureSpec(
    kind="sdof", title="the single-degree-of-freedom primary (its keys those of [primary])",
    fields=FIELDS, section=PrimaryConfig, check=check, assemble=assemble, floors=lambda primary: 1,
    heights=lambda primary: None, coords=lambda primary: ("x",))
