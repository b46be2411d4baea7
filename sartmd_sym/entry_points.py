"""The compiled entry points of a generated model that the kernels call by address.

The kernels (`sartmd_sym.runtime.integrator`, `sartmd_sym.runtime.lanes`, the batch) are compiled
once for every model: a model's right-hand side, its actuator's load and its tuning law reach
them as the addresses of C-callable functions (`sartmd_sym.runtime.models.table`), not as code
compiled into each kernel. This module declares those functions once: the derive writes each
generated model's wrapper ``c_<name>`` from it (`sartmd_sym.codegen.numba_module`), and the
runtime builds each wrapper's C signature and its caller from it.

An argument is ``name:kind``: ``f8`` a float64, ``i8`` an int64, or an array passed as a pointer
to its first float64, with its shape in the model's sizes: ``NX`` = 2n states, ``NU`` inputs,
``NP`` parameters, ``N`` = n coordinates, ``L`` the lanes of a lane group (the argument ``L``).
A caller may pass a longer array than the shape (the runtime's extended state, a frame's
parameters after the model's): the wrapper reads and writes the leading entries, row by row for
an ``(entry, L)`` array (C order, so the leading rows are contiguous).
"""

from __future__ import annotations

from dataclasses import dataclass

#: Sizes an array argument's shape may name (`EntryPoint.args`).
SIZES = ("NX", "NU", "NP", "N", "L")


@dataclass(frozen=True)
class EntryPoint:
    """One C-callable function of every generated model: ``name`` the model function it wraps,
    ``returns`` ``"f8"`` or ``"void"``, ``args`` its arguments (``name:kind``, module docstring),
    ``device`` True for a function of the device's tuning law (NaN for a model without one)."""

    name: str
    returns: str
    args: tuple[str, ...]
    device: bool = False

    def __post_init__(self):
        if self.returns not in ("f8", "void"):
            raise ValueError(f"{self.name}: returns must be 'f8' or 'void', not {self.returns!r}")
        names = [a.split(":")[0] for a in self.args]
        if len(set(names)) != len(names):
            raise ValueError(f"{self.name}: repeated argument names {names}")
        for a in self.args:
            if a.count(":") != 1:
                raise ValueError(f"{self.name}: argument {a!r} is not 'name:kind'")
            kind = a.split(":")[1]
            if kind not in ("f8", "i8") and not all(d in SIZES for d in kind.split(",")):
                raise ValueError(f"{self.name}: argument {a!r}: kind is f8, i8 or a shape in {SIZES}")
            if "L" in kind.split(",") and "L" not in names:
                raise ValueError(f"{self.name}: argument {a!r} has lanes L but no argument L")

    def arguments(self) -> tuple[tuple[str, str], ...]:
        """(name, kind) of every argument, in order."""
        return tuple(tuple(a.split(":")) for a in self.args)

    def shape(self, kind: str) -> tuple[str, ...] | None:
        """The dimensions of an array argument's ``kind`` (None for a scalar)."""
        return None if kind in ("f8", "i8") else tuple(kind.split(","))


#: Every entry point, in the order of the runtime's model table (`runtime.models.Model`).
ENTRY_POINTS = (
    EntryPoint("rhs_out", "void", ("t:f8", "x:NX", "u:NU", "p:NP", "out:NX")),
    EntryPoint("rhs_lanes", "void", ("t:f8", "x:NX,L", "u:NU,L", "p:NP,L", "out:NX,L", "L:i8")),
    EntryPoint("mass_forcing", "void", ("t:f8", "x:NX", "u:NU", "p:NP", "Mo:N,N", "Fo:N")),
    EntryPoint("actuator_force", "f8", ("t:f8", "x:NX", "u:NU", "p:NP")),
    EntryPoint("actuator_force_at", "f8", ("t:f8", "x:NX", "u:NU", "p:NP", "a:N")),
    EntryPoint("actuator_force_lanes", "void", ("t:f8", "x:NX,L", "u:NU,L", "p:NP,L", "out:L", "L:i8")),
    EntryPoint("device_mass", "f8", ("s:f8", "p:NP"), device=True),
    EntryPoint("device_damping", "f8", ("s:f8", "sdot:f8", "p:NP"), device=True),
    EntryPoint("natural_frequency", "f8", ("s:f8", "p:NP"), device=True),
    EntryPoint("tunable_for_frequency", "f8", ("omega:f8", "p:NP", "s_lo:f8", "s_hi:f8"), device=True),
)

#: The prefix of a wrapper's name in a generated model (``c_rhs_out``).
PREFIX = "c_"
