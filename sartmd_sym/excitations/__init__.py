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

import dataclasses
import hashlib
import importlib
import pkgutil
from collections.abc import Iterator
from pathlib import Path

from sartmd_sym.schema import ExcitationSpec, Field

__all__ = ["ExcitationKinds", "KINDS", "modules", "source_digest"]


def modules() -> tuple:
    """Every kind module, in name order."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    return tuple(importlib.import_module(f"{__name__}.{name}") for name in names)


def source_digest() -> str:
    """sha256 of the sources of this package (every module, the shared helpers too): the stamp
    ``generated/excitations.py`` is written with, so a kind edited without ``sartmd derive`` is
    detected (`sartmd_sym.runtime.excitation.check_generated`)."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _merged_fields(specs: tuple[ExcitationSpec, ...]) -> tuple[Field, ...]:
    """One Field per name, its ``kinds`` every kind declaring it (in name order); the
    declarations of one name must be equal (a key means one thing in every kind)."""
    by_name: dict[str, tuple[Field, list[str]]] = {}
    for spec in specs:
        for f in spec.fields:
            if f.name in by_name:
                first, kinds = by_name[f.name]
                if first != f:
                    raise ValueError(f"excitation.{f.name}: declared differently by kinds "
                                     f"{kinds[0]!r} and {spec.name!r} (one key, one meaning)")
                kinds.append(spec.name)
            else:
                by_name[f.name] = (f, [spec.name])
    return tuple(dataclasses.replace(f, kinds=tuple(kinds)) for f, kinds in by_name.values())


class ExcitationKinds:
    """The discovered kinds, by name (read-only): ``KINDS["harmonic"]``, ``KINDS.from_toml(s)``,
    iteration over the specs in name order (the order of the generated codes)."""

    def __init__(self, specs: tuple[ExcitationSpec, ...]) -> None:
        names = [s.name for s in specs]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"excitation kinds declared twice: {twice}")
        self._specs = tuple(sorted(specs, key=lambda s: s.name))
        self._by_name = {s.name: s for s in self._specs}
        #: The kinds' fields of ``[excitation]``, merged (`_merged_fields`).
        self.fields = _merged_fields(self._specs)

    def __getitem__(self, name: str) -> ExcitationSpec:
        return self._by_name[name]

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __iter__(self) -> Iterator[ExcitationSpec]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def from_toml(self, name: str) -> ExcitationSpec:
        """The spec of ``excitation.kind = name`` (KeyError if none)."""
        return self._by_name[name]

    def names(self) -> tuple[str, ...]:
        """Every kind's name, in name order (code order)."""
        return tuple(self._by_name)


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
