"""Record files of the excitation kinds: force records and ground-acceleration records.

`force_record` and `ground_record` read and check a file and raise `RecordError` with a one-line
message; the configuration layer reports it on the field that named the file (the kinds call
them through their ``load`` hook's context, `sartmd_sym.schema.ExcitationSpec.load`).
"""

from __future__ import annotations

import io
import math
import re
import warnings
from pathlib import Path

import numpy as np

from sartmd_sym.constants import G

__all__ = ["RecordError", "force_record", "ground_record", "FORCE_SUFFIXES", "GROUND_SUFFIXES"]

#: Force record formats.
FORCE_SUFFIXES = (".npy", ".csv", ".txt")
#: Ground-acceleration record formats.
GROUND_SUFFIXES = (".csv", ".at2")


class RecordError(ValueError):
    """A record file that cannot be used (one line: what is wrong, with the path)."""


def _require(cond: bool, message: str) -> None:
    if not cond:
        raise RecordError(message)


def _safe_repr(value, limit: int = 200) -> str:
    text = " ".join(repr(value).split())
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _regular_file(path: Path) -> str:
    """The lower-case suffix of ``path``, a regular file that exists, else a `RecordError`."""
    try:
        exists, is_file = path.exists(), path.is_file()
    except (OSError, ValueError) as exc:
        raise RecordError(f"cannot access record file {_safe_repr(str(path), 200)} ({exc})") from None
    _require(exists, f"record file not found: {str(path)!r}")
    _require(is_file, f"record path is not a regular file: {str(path)!r}")
    return path.suffix.lower()


def _num(x: float) -> str:
    return f"{float(x):.12g}"


def ground_record(path: Path) -> tuple[np.ndarray, float]:
    """The ground-acceleration record at ``path``: (samples in m/s², sample rate in Hz), or a
    `RecordError`.

    ``.csv``: two columns t (s), a (m/s²), t starting at 0 with uniform steps (to 1e-6 relative);
    ``.AT2`` (PEER NGA): four header lines, the fourth giving NPTS and DT (``NPTS= 5000, DT= .005
    SEC`` or ``5000 .005 NPTS, DT``), then NPTS values in g (converted with ``constants.G``).
    """
    suffix = _regular_file(path)
    _require(suffix in GROUND_SUFFIXES, f"unsupported ground-motion record format {suffix or '(no suffix)'!r} "
                                              "(expected .csv with columns t, a or a PEER .AT2 file)")
    try:
        text = path.read_text(encoding="utf-8", errors="replace")
    except OSError as exc:
        raise RecordError(f"cannot read record {str(path)!r}: {exc}") from None
    _require(text.strip() != "", f"record {str(path)!r} is empty")
    if suffix == ".at2":
        return _parse_at2(path, text)
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            raw = np.loadtxt(io.StringIO(text), delimiter=",", comments="#", ndmin=2, dtype=float,
                             skiprows=_csv_header_lines(text))
    except Exception as exc:  # numpy raises several types; all mean "cannot parse"
        raise RecordError(f"cannot parse record {str(path)!r}: {type(exc).__name__}: {exc}") from None
    _require(raw.ndim == 2 and raw.shape[1] == 2,
             f"record {str(path)!r} must have two columns t (s), a (m/s^2) (got shape {raw.shape})")
    _require(raw.shape[0] >= 2, f"record must have at least 2 samples (got {raw.shape[0]})")
    bad = np.flatnonzero(~np.isfinite(raw).all(axis=1))
    _require(bad.size == 0, f"record contains a non-finite value in row {int(bad[0]) + 1 if bad.size else 0}")
    t, a = raw[:, 0], raw[:, 1]
    steps = np.diff(t)
    h = float(steps.mean())
    _require(h > 0.0 and float(np.max(np.abs(steps - h))) <= 1e-6 * h,
             f"the time column of {str(path)!r} is not uniform (steps from {_num(float(steps.min()))} "
             f"to {_num(float(steps.max()))} s)")
    _require(abs(t[0]) <= 1e-6 * h, f"the time column must start at 0 (got {_num(float(t[0]))} s)")
    return np.ascontiguousarray(a), 1.0 / h


def _csv_header_lines(text: str) -> int:
    """Lines to skip before a record CSV's data: through its first non-comment line when that
    line is a header (a field that is not a number, ``t,a``); else 0."""
    for i, line in enumerate(text.splitlines()):
        body = line.split("#", 1)[0].strip()
        if not body:
            continue
        try:
            [float(v) for v in body.split(",")]
        except ValueError:
            return i + 1
        return 0
    return 0


_AT2_HEAD = re.compile(r"NPTS\s*=\s*([0-9]+)\s*,?\s*DT\s*=\s*([0-9.eE+-]+)", re.IGNORECASE)
_AT2_OLD = re.compile(r"^\s*([0-9]+)\s+([0-9.eE+-]+)\s+NPTS", re.IGNORECASE)


def _parse_at2(path: Path, text: str) -> tuple[np.ndarray, float]:
    lines = text.splitlines()
    _require(len(lines) >= 4, f"AT2 record {str(path)!r} needs 4 header lines (got {len(lines)} lines)")
    units = re.search(r"UNITS\s+OF\s+([A-Z0-9/*^ .-]+)", lines[2].upper())
    _require(units is None or units.group(1).split()[0].rstrip(".,;") == "G",
             f"AT2 header line 3 of {str(path)!r} gives the units as {units.group(1).strip() if units else ''!r}; "
             "only acceleration in g is read")
    head = _AT2_HEAD.search(lines[3]) or _AT2_OLD.search(lines[3])
    _require(head is not None, f"AT2 header line 4 of {str(path)!r} does not give NPTS and DT "
                                    f"(got {_safe_repr(lines[3].strip(), 80)})")
    npts, dt = int(head.group(1)), head.group(2)
    try:
        dt = float(dt)
    except ValueError:
        raise RecordError(f"AT2 header DT is not a number (got {dt!r})") from None
    _require(math.isfinite(dt) and dt > 0.0, f"AT2 header DT must be > 0 s (got {_num(dt)})")
    try:
        values = np.array([float(v) for line in lines[4:] for v in line.split()], dtype=float)
    except ValueError as exc:
        raise RecordError(f"cannot parse AT2 data of {str(path)!r}: {exc}") from None
    _require(values.size == npts, f"AT2 header says NPTS = {npts}, the data has {values.size} values")
    _require(npts >= 2, f"record must have at least 2 samples (got {npts})")
    bad = np.flatnonzero(~np.isfinite(values))
    _require(bad.size == 0, f"record contains a non-finite value at index {int(bad[0]) if bad.size else 0}")
    return values * G, 1.0 / dt


def force_record(path: Path) -> np.ndarray:
    """The force record at ``path`` (N): a read-only 1-D float64 array, or a `RecordError`.

    ``.npy`` (one array), ``.csv`` or ``.txt`` (one column; ``#`` comments), at least two finite
    samples."""
    suffix = _regular_file(path)
    _require(suffix in FORCE_SUFFIXES,
        f"unsupported record format {suffix or '(no suffix)'!r} (expected one of {', '.join(FORCE_SUFFIXES)})",
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. numpy's "Empty input file" warning
            if suffix == ".npy":
                raw = np.load(path, allow_pickle=False)
            else:
                raw = np.loadtxt(path, delimiter="," if suffix == ".csv" else None, comments="#", ndmin=2, dtype=float)
    except Exception as exc:  # third-party parsers raise many types; all mean "cannot load"
        raise RecordError(f"cannot load record {str(path)!r}: {type(exc).__name__}: {exc}") from None
    if not isinstance(raw, np.ndarray):
        raise RecordError(f"record {str(path)!r} does not hold a single array")
    _require(raw.dtype.kind in "iuf", f"record must hold real numbers (got dtype {raw.dtype})")
    if raw.ndim == 2 and raw.shape[1] == 1:
        raw = raw[:, 0]
    _require(raw.ndim == 1, f"record must be 1-D or a single column (got shape {raw.shape})")
    _require(raw.shape[0] >= 2, f"record must have at least 2 samples (got {raw.shape[0]})")
    samples = np.array(raw, dtype=np.float64, copy=True)
    bad = np.flatnonzero(~np.isfinite(samples))
    if bad.size:
        i = int(bad[0])
        raise RecordError(f"record contains a non-finite value ({samples[i]}) at index {i} ({bad.size} bad sample(s))"
        )
    samples.setflags(write=False)
    return samples
