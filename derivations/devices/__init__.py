"""Devices: one module each, with its energies and its :class:`~sartmd_sym.schema.DeviceSpec`.

A device module defines

- ``DEVICE``: a :class:`sartmd_sym.schema.DeviceSpec` (TOML fields, couplings, tunable input);
- ``SYMBOLS``: glossary entries ``{name: (unit, description)}`` of the symbols it introduces;
- ``models()``: its :class:`~sartmd_sym.symbolic.model.EnergyModel` s, the device alone on a rigid
  host (``DEVICE.alone_model``) first, then one per coupling (``DEVICE.couplings``).

``make derive`` discovers every module here (in name order), derives its models and writes them,
with the registry, into ``generated/``. Nothing else needs an edit for a new device.
"""

from __future__ import annotations

import importlib
import pkgutil


def modules() -> tuple:
    """Every device module, in name order."""
    names = sorted(m.name for m in pkgutil.iter_modules(__path__) if not m.name.startswith("_"))
    return tuple(importlib.import_module(f"{__name__}.{name}") for name in names)
