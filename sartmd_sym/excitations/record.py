"""Sampled excitations read from a file: a force record, or a ground-acceleration record.

The value is the record ``rec[k]`` at times ``k / sample_rate``, linearly interpolated; 0 before
``t = 0`` and after the last sample (a record shorter than the run leaves free vibration).
``record``: a force (N), ``.npy`` or a one-column ``.csv``/``.txt``. ``base_record``: the
ground's acceleration (m/s²), a two-column ``.csv`` (t, a) or a PEER NGA ``.AT2`` file (in g),
times ``scale``; ``files`` gives an ensemble instead (its members are the runs).

``e`` = [sample rate (Hz)]; the samples are ``rec``.
"""

from __future__ import annotations

import numpy as np

from sartmd_sym.excitations._shared import POSITIVE, jit, record_value
from sartmd_sym.schema import REQUIRED, ExcitationSpec, Field

E_RECORD_SAMPLE_RATE = 0

FILE = Field("excitation", "file", "path", "path",
             "Path of the record, relative to the config file. record: the force, .npy or a one-column "
             ".csv/.txt, in N. base_record: the ground's acceleration, a two-column .csv (t in s, uniform "
             "steps; a in m/s^2; an optional header line such as t,a) or a PEER NGA .AT2 file (header NPTS, "
             "DT; values in g). Either may be shorter than the run (0 after the last sample). Required for "
             "record; for base_record give it or files (exactly one).")
FILES = Field("excitation", "files", "paths", "path",
              "Paths of an ensemble of ground-acceleration records, each as excitation.file for base_record "
              "(relative to the config file, .csv or .AT2, scale applied to each), no path twice; instead "
              "of file (exactly one). A single run refuses it: its members (features.ensemble.members: "
              "one configuration per file, in order) are the runs.")
SCALE = Field("excitation", "scale", "float", "-", "Factor on the ground-acceleration record, != 0.", default=1.0)
SAMPLE_RATE = Field("excitation", "sample_rate", "float", "Hz", "Sample rate of the force record.",
                    default=REQUIRED, **POSITIVE)


def pack(ex, rate: float, t_end: float) -> np.ndarray:
    """``e`` of a record: its sample rate ``rate`` (Hz), > 0."""
    if not rate > 0.0:
        raise ValueError(f"record_sample_rate must be > 0 Hz, got {rate!r}")
    return np.array([rate], dtype=np.float64)


@jit
def value(t, e, rec):
    """The record linearly interpolated at ``t`` (N or m/s²)."""
    return record_value(t, e[E_RECORD_SAMPLE_RATE], rec)


def load_force(values: dict, ctx) -> dict:
    """Read the force record of ``file``."""
    if values["file"] is None:
        raise ctx.error("file", "missing required key 'file' in [excitation]")
    values["samples"] = ctx.load_force_record("file", values["file"])
    return values


def load_ground(values: dict, ctx) -> dict:
    """Read the ground-acceleration record of ``file`` (scaled), or check each of ``files``."""
    if values["scale"] == 0.0:
        raise ctx.error("scale", "must be != 0 (got 0)")
    one, many = values["file"], values["files"]
    if (one is None) == (many is None):
        raise ctx.error("file" if one is None else "files",
                        "give exactly one of file (one record) and files (an ensemble of records) in "
                        f"[excitation] (got {'both' if one is not None else 'neither'})")
    if many is not None:  # each record read and checked now; the runs are the members
        for i, path in enumerate(many):
            try:
                ctx.load_ground_record("files", path)
            except ValueError as err:
                raise ctx.error("files", f"element {i + 1}: {getattr(err, 'message', err)}") from None
    else:
        samples, rate = ctx.load_ground_record("file", one)
        samples = np.array(samples * values["scale"])
        samples.setflags(write=False)
        values["samples"], values["sample_rate"] = samples, rate
    return values


_COMMON = dict(frequency_known=False, is_broadband=True, pack=pack, value=value)
KINDS = (
    ExcitationSpec(name="record", title="a sampled force, linearly interpolated", fields=(FILE, SAMPLE_RATE),
                   is_base=False, load=load_force, **_COMMON),
    ExcitationSpec(name="base_record", title="an acceleration record from file", fields=(FILE, FILES, SCALE),
                   is_base=True, load=load_ground, derived=("sample_rate",), **_COMMON),
)
