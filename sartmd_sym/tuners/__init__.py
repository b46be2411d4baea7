"""Tuner kinds: one module each, declaring its :class:`~sartmd_sym.schema.TunerSpec` as ``KIND``.

A kind module declares its ``[tuner]`` fields, its flags (whether it updates at all, needs the
excitation's true frequency, analyses a measured signal), its entries of the control record and
how it fills them, and its compiled state and update (plain Python marked ``@jit``, compiled by
the generated dispatch). It imports NumPy, never SymPy nor Numba: the configuration layer reads
it. The kinds: ``fixed`` (the command held), ``ideal`` (the excitation's true frequency),
``stft`` (the dominant frequency of a sliding DFT), ``zero_crossing`` (the mean interval between
zero crossings), each with its module's docstring for the formulas.

Every module here (in name order; a name starting with ``_`` holds shared helpers) is discovered
when this package is imported. ``sartmd derive`` assigns the codes (the kinds in name order) and
writes the compiled dispatch over them (``size``, ``init``, ``update``, ``same``) into
``generated/tuners.py``; `sartmd_sym.runtime.tuners` re-exports it. Nothing else needs an edit
for a new kind.
"""

from __future__ import annotations

import importlib
import pkgutil
import sys

import numpy as np

from sartmd_sym.schema import KindRegistry, TunerSpec, kind_digest, kind_modules, merge_declared

__all__ = ["TunerKinds", "KINDS", "modules", "helper_modules", "source_digest"]


def modules() -> tuple:
    """Every kind module, in name order."""
    return kind_modules(sys.modules[__name__])


def helper_modules() -> tuple:
    """The shared helper modules (names starting with ``_``), in name order."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name.startswith("_"))
    return tuple(importlib.import_module(f"{__name__}.{name}") for name in names)


def source_digest() -> str:
    """sha256 of the sources of this package: the stamp ``generated/tuners.py`` is written with,
    so a kind edited without ``sartmd derive`` is detected (`sartmd_sym.runtime.tuners.check_generated`)."""
    return kind_digest(sys.modules[__name__])


class TunerKinds(KindRegistry):
    """The discovered tuner kinds, by name (`sartmd_sym.schema.KindRegistry`), and their entries
    of the control record merged."""

    def __init__(self, specs: tuple[TunerSpec, ...]) -> None:
        super().__init__("tuner", specs)
        control = merge_declared("tuner", self, lambda s: s.control, lambda c: c[0])
        #: The kinds' entries of the control record, merged: (name, dtype, meaning).
        self.control: tuple = tuple((n, np.dtype(d), doc) for (n, d, doc), _ in control.values())


def _discover() -> TunerKinds:
    specs = []
    for mod in modules():
        spec = getattr(mod, "KIND", None)
        if not isinstance(spec, TunerSpec):
            raise ValueError(f"{mod.__name__}: KIND must be a TunerSpec")
        specs.append(spec)
    return TunerKinds(tuple(specs))


#: Every tuner kind, discovered from this package's modules.
KINDS = _discover()
