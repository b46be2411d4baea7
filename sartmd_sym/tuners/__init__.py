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

import dataclasses
import hashlib
import importlib
import pkgutil
from collections.abc import Iterator
from pathlib import Path

import numpy as np

from sartmd_sym.schema import Field, TunerSpec

__all__ = ["TunerKinds", "KINDS", "modules", "source_digest"]


def modules() -> tuple:
    """Every kind module, in name order."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    return tuple(importlib.import_module(f"{__name__}.{name}") for name in names)


def helper_modules() -> tuple:
    """The shared helper modules (names starting with ``_``), in name order."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if m.name.startswith("_"))
    return tuple(importlib.import_module(f"{__name__}.{name}") for name in names)


def source_digest() -> str:
    """sha256 of the sources of this package: the stamp ``generated/tuners.py`` is written with,
    so a kind edited without ``sartmd derive`` is detected (`sartmd_sym.runtime.tuners.check_generated`)."""
    h = hashlib.sha256()
    for path in sorted(Path(__file__).parent.glob("*.py")):
        h.update(path.name.encode())
        h.update(path.read_bytes())
    return h.hexdigest()


def _merged(specs, items, key, what):
    """One entry per ``key``, the declarations of one name equal across kinds; with the kinds
    declaring each."""
    by_name: dict = {}
    for spec in specs:
        for item in items(spec):
            name = key(item)
            if name in by_name:
                first, kinds = by_name[name]
                if first != item:
                    raise ValueError(f"tuner.{name}: {what} declared differently by kinds "
                                     f"{kinds[0]!r} and {spec.name!r} (one key, one meaning)")
                kinds.append(spec.name)
            else:
                by_name[name] = (item, [spec.name])
    return by_name


class TunerKinds:
    """The discovered kinds, by name (read-only): ``KINDS["stft"]``, iteration over the specs in
    name order (the order of the generated codes)."""

    def __init__(self, specs: tuple[TunerSpec, ...]) -> None:
        names = [s.name for s in specs]
        twice = sorted({n for n in names if names.count(n) > 1})
        if twice:
            raise ValueError(f"tuner kinds declared twice: {twice}")
        self._specs = tuple(sorted(specs, key=lambda s: s.name))
        self._by_name = {s.name: s for s in self._specs}
        fields = _merged(self._specs, lambda s: s.fields, lambda f: f.name, "the field")
        #: The kinds' fields of ``[tuner]``, merged: one Field per name, ``kinds`` every kind declaring it.
        self.fields: tuple[Field, ...] = tuple(dataclasses.replace(f, kinds=tuple(k)) for f, k in fields.values())
        control = _merged(self._specs, lambda s: s.control, lambda c: c[0], "the control entry")
        #: The kinds' entries of the control record, merged: (name, dtype, meaning).
        self.control: tuple = tuple((n, np.dtype(d), doc) for (n, d, doc), _ in control.values())

    def __getitem__(self, name: str) -> TunerSpec:
        return self._by_name[name]

    def __contains__(self, name: object) -> bool:
        return name in self._by_name

    def __iter__(self) -> Iterator[TunerSpec]:
        return iter(self._specs)

    def __len__(self) -> int:
        return len(self._specs)

    def names(self) -> tuple[str, ...]:
        """Every kind's name, in name order (code order)."""
        return tuple(self._by_name)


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
