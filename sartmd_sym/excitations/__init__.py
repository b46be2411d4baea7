"""Excitation kinds: one module each, declaring its :class:`~sartmd_sym.schema.ExcitationSpec`.

A kind module defines ``KINDS``, a tuple of one or more specs (a force and its ground-motion twin
may share a module: ``harmonic`` and ``base_harmonic``), each with its ``[excitation]`` fields,
its flags, how it packs its parameters, how it prepares a record, and its compiled evaluators
(the value at t, the true frequency at t: plain Python marked ``@jit``, compiled by the generated
dispatch). It imports NumPy, never SymPy nor Numba: the configuration layer reads it.

Every module here (in name order; a name starting with ``_`` holds shared helpers) is discovered
when this package is imported. ``sartmd derive`` assigns the codes (the kinds in name order) and
writes the compiled dispatch over them (``force``, ``frequency_hz``) into
``generated/excitations.py``; `sartmd_sym.runtime.excitation` re-exports it. Nothing else needs
an edit for a new kind.
"""

from __future__ import annotations

import sys

from sartmd_sym.schema import ExcitationSpec, KindRegistry, kind_digest, kind_modules

__all__ = ["ExcitationKinds", "KINDS", "modules", "source_digest"]


def modules() -> tuple:
    """Every kind module, in name order."""
    return kind_modules(sys.modules[__name__])


def source_digest() -> str:
    """sha256 of the sources of this package (every module, the shared helpers too): the stamp
    ``generated/excitations.py`` is written with, so a kind edited without ``sartmd derive`` is
    detected (`sartmd_sym.runtime.excitation.check_generated`)."""
    return kind_digest(sys.modules[__name__])


class ExcitationKinds(KindRegistry):
    """The discovered excitation kinds, by name (`sartmd_sym.schema.KindRegistry`)."""

    def __init__(self, specs: tuple[ExcitationSpec, ...]) -> None:
        super().__init__("excitation", specs)


def _discover() -> ExcitationKinds:
    specs = []
    for mod in modules():
        kinds = getattr(mod, "KINDS", None)
        if not isinstance(kinds, tuple) or not kinds or not all(isinstance(k, ExcitationSpec) for k in kinds):
            raise ValueError(f"{mod.__name__}: KINDS must be a non-empty tuple of ExcitationSpec")
        specs.extend(kinds)
    return ExcitationKinds(tuple(specs))


#: Every excitation kind, discovered from this package's modules.
KINDS = _discover()
