"""Batch simulation: many designs (one per DataFrame row) through one parallel compiled kernel.

``simulate_batch(designs, base)`` overrides ``base`` with each row of ``designs`` (columns are
dotted configuration names, e.g. ``absorber.gear_ratio``), validates every row as a single
configuration is validated (``with_overrides`` then ``prepare``, which also checks the time step),
and runs the rows ``chunk_rows`` at a time through ``_batch_kernel``: a ``numba.prange`` loop over
the rows of padded 2-D arrays that calls ``integrator.simulate_core`` on each row's slices, with
no histories kept. The uncontrolled reference of each distinct (primary, excitation, simulation)
combination is run once, in the same kernel, and gives the performance indices.

A row's numbers depend only on its own configuration (the tuner's random draws come from the
row's ``tuner.seed``), so running a row alone, in another chunk, on another worker or through
``simulate`` gives bit-identical results.

``designs_from_axes(axes)`` builds a design table from grid axes (lists, linspaces) crossed with
a block of zipped random axes.
"""

from __future__ import annotations

import difflib
import math
import numbers
import sys
from collections.abc import Mapping
from dataclasses import dataclass

import numba
import numpy as np
import pandas as pd

from sartmd_sym import config as _config
from sartmd_sym.config import Config, ConfigError, with_overrides
from sartmd_sym.generated import dispatch
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime.simulate import (
    PI_KEYS,
    Plan,
    Result,
    blowup_message,
    performance_indices,
    prepare,
    uncontrolled,
)

__all__ = ["BatchError", "simulate_batch", "validate_designs", "designs_from_axes",
           "result_columns", "settable_fields", "PROGRESS_MIN_ROWS"]

#: Default ``progress=None`` shows a progress bar only above this many rows (and on a TTY).
PROGRESS_MIN_ROWS = 2000

class BatchError(ValueError):
    """A design row that cannot be run: invalid, or its run blew up.

    Attributes
    ----------
    row : object
        Index label of the offending row in the ``designs`` DataFrame.
    field : str or None
        Dotted name of the offending configuration field (None for a blow-up).
    message : str
        One-line description of the problem.
    time : float or None
        Simulated time (s) at which the state became non-finite (blow-ups only).

    ``str(err)`` is the single line ``"row <row>: <field>: <message>"`` (``"row <row>: <message>"``
    when there is no field). A validation error keeps the `ConfigError` as ``__cause__``.
    """

    def __init__(self, row, field: str | None, message: str, time: float | None = None) -> None:
        message = " ".join(str(message).split())
        super().__init__(row, field, message, time)  # all four: survives pickling (dask)
        self.row = row
        self.field = field
        self.message = message
        self.time = time

    def __str__(self) -> str:
        if self.field:
            return f"row {self.row}: {self.field}: {self.message}"
        return f"row {self.row}: {self.message}"


# --------------------------------------------------------------------------- compiled kernel


@numba.njit(cache=True, nogil=True)
def _batch_kernel(model_id, X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise, hist,
                  STATS, n_stats, INFO):  # pragma: no cover - compiled
    """Run ``simulate_core`` on every row of padded 2-D arrays of one model, rows in parallel.

    Row ``i`` uses ``X0[i, :nx[i]]``, ``P[i, :n_p[i]]``, the control record ``CP[i]``, ``E[i]``,
    ``REC[i, :n_rec[i]]``, ``WIN[i, :n_win[i]]``, ``NOISE[i, :n_noise[i]]`` and writes
    ``STATS[i, :n_stats]`` and ``INFO[i]``; ``hist`` is shared and has 0 rows (no histories).
    ``generated.dispatch.specialize`` forwards to the rows loop compiled for the model.
    """
    dispatch.specialize(model_id, _rows_args, (X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win,
                                               NOISE, n_noise, hist, STATS, n_stats, INFO))


@numba.njit(cache=True, nogil=True)
def _rows_args(model_id, args):  # pragma: no cover - compiled
    """``_rows`` with its arguments in a tuple (a parallel loop takes them one by one)."""
    model_id = numba.literally(model_id)
    X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise, hist, STATS, n_stats, INFO = args
    _rows(model_id, X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise, hist, STATS,
          n_stats, INFO)


@numba.njit(parallel=True, cache=True, nogil=True)
def _rows(model_id, X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise, hist, STATS,
          n_stats, INFO):  # pragma: no cover - compiled
    """The rows in parallel for one model (``model_id`` a literal)."""
    model_id = numba.literally(model_id)
    for i in numba.prange(X0.shape[0]):
        core._loop(model_id, X0[i, :nx[i]], P[i, :n_p[i]], CP[i], E[i], REC[i, :n_rec[i]],
                   WIN[i, :n_win[i]], NOISE[i, :n_noise[i]], hist, STATS[i, :n_stats], INFO[i])


def _recompile_kernels() -> None:
    """Drop the Numba caches compiled from older sources and recompile."""
    core.recompile_stale()
    _rows.recompile()
    _rows_args.recompile()
    _batch_kernel.recompile()


@dataclass
class _Packed:
    """The padded arrays of one kernel call (rows of one model: design rows and references)."""

    model: str
    X0: np.ndarray
    nx: np.ndarray
    P: np.ndarray
    n_p: np.ndarray
    CP: np.ndarray
    E: np.ndarray
    REC: np.ndarray
    n_rec: np.ndarray
    WIN: np.ndarray
    n_win: np.ndarray
    NOISE: np.ndarray
    n_noise: np.ndarray


def _ragged(arrays: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    lengths = np.array([a.shape[0] for a in arrays], dtype=np.int64)
    out = np.zeros((len(arrays), max(int(lengths.max(initial=0)), 1)))
    for i, a in enumerate(arrays):
        out[i, : a.shape[0]] = a
    return out, lengths


def _pack(plans: list[Plan]) -> _Packed:
    X0, nx = _ragged([pl.x0 for pl in plans])
    P, n_p = _ragged([pl.p for pl in plans])
    REC, n_rec = _ragged([pl.rec for pl in plans])
    WIN, n_win = _ragged([pl.win for pl in plans])
    NOISE, n_noise = _ragged([pl.noise for pl in plans])
    CP = np.ascontiguousarray(np.stack([pl.cp for pl in plans]))
    E = np.ascontiguousarray(np.stack([pl.e for pl in plans]))
    return _Packed(plans[0].model, X0, nx, P, n_p, CP, E, REC, n_rec, WIN, n_win, NOISE, n_noise)


def _run_packed(pk: _Packed) -> tuple[np.ndarray, np.ndarray]:
    """Call the kernel; return (STATS, INFO) with one row per packed row."""
    rows = pk.X0.shape[0]
    n_stats = len(core.stat_names(pk.model))
    stats = np.zeros((rows, n_stats))
    info = np.zeros((rows, core.N_INFO))
    hist = np.empty((0, len(core.channel_names(pk.model))))
    _batch_kernel(int(pk.CP[0]["model"]), pk.X0, pk.nx, pk.P, pk.n_p, pk.CP, pk.E, pk.REC, pk.n_rec,
                  pk.WIN, pk.n_win, pk.NOISE, pk.n_noise, hist, stats, n_stats, info)
    return stats, info


def _run_plans(plans: list[Plan]) -> tuple[list[np.ndarray], np.ndarray]:
    """Run plans of any models, one kernel call per model; stats rows and info in plan order."""
    stats: list = [None] * len(plans)
    info = np.zeros((len(plans), core.N_INFO))
    groups: dict[str, list[int]] = {}
    for i, pl in enumerate(plans):
        groups.setdefault(pl.model, []).append(i)
    for idx in groups.values():
        st, inf = _run_packed(_pack([plans[i] for i in idx]))
        for j, i in enumerate(idx):
            stats[i] = st[j]
            info[i] = inf[j]
    return stats, info


# --------------------------------------------------------------------------- helpers


def _plain(value):
    """A NumPy scalar as the equivalent Python scalar (validation and JSON see plain types)."""
    if isinstance(value, np.generic):
        return value.item()
    return value


def _row_overrides(designs: pd.DataFrame):
    """Yield (label, {column: value}) per row, keeping each column's own dtype."""
    columns = [str(c) for c in designs.columns]
    values = [designs.iloc[:, j].tolist() for j in range(designs.shape[1])]
    for k, label in enumerate(designs.index):
        yield label, {c: _plain(v[k]) for c, v in zip(columns, values)}


def _row_config(base: Config, label, overrides: dict) -> Config:
    try:
        return with_overrides(base, overrides)
    except ConfigError as err:
        raise BatchError(label, err.field, err.message) from err


def _row_plan(cfg: Config, label) -> Plan:
    if cfg.structure is not None:  # the packed statistics are per model, a frame's per run
        raise BatchError(label, "structure", "batch runs take the SDOF primary only in this version "
                                             "(run shear frames one by one with simulate)")
    try:
        return prepare(cfg)
    except ConfigError as err:
        raise BatchError(label, err.field, err.message) from err


def _reference_key(cfg: Config) -> tuple:
    """What the uncontrolled reference run depends on."""
    return (cfg.primary, cfg.excitation, cfg.simulation)


def _result(model: str, stats_row: np.ndarray, updates: float) -> Result:
    return Result(model, dict(zip(core.stat_names(model), map(float, stats_row))), None,
                  int(updates), np.zeros(0))


def result_columns() -> list[str]:
    """Names of the columns `simulate_batch` adds, in order.

    ``primary.<s>`` and ``absorber.<s>`` for each key ``s`` of ``Result.summary()`` (paper units:
    cm, cm/s, cm/s²), ``pi.<k>`` for each performance index in ``PI_KEYS`` (-), then
    ``tuner_updates`` (-).
    """
    summary = Result("", {}, None, 0, np.zeros(0)).summary()
    cols = [f"{block}.{key}" for block, values in summary.items() for key in values]
    return cols + [f"pi.{k}" for k in PI_KEYS] + ["tuner_updates"]


def _check_blowup(info_row: np.ndarray, label, what: str = "") -> None:
    if info_row[1] >= 0:
        raise BatchError(label, None, f"{what}{blowup_message(info_row)}", time=float(info_row[3]))


def _want_progress(progress: bool | None, n_rows: int) -> bool:
    if progress is not None:
        return bool(progress)
    try:
        tty = sys.stderr.isatty()
    except (AttributeError, ValueError):
        tty = False
    return n_rows > PROGRESS_MIN_ROWS and tty


# --------------------------------------------------------------------------- public API


def validate_designs(designs: pd.DataFrame, base: Config) -> None:
    """Check every row's configuration (``with_overrides``), without the time-step check.

    Parameters
    ----------
    designs : pandas.DataFrame
        Design table as for `simulate_batch`.
    base : Config
        Configuration every row starts from.

    Raises
    ------
    BatchError
        For the first invalid row, naming its index label and the field.
    """
    for label, overrides in _row_overrides(designs):
        _row_config(base, label, overrides)


def simulate_batch(designs: pd.DataFrame, base: Config, *, progress: bool | None = None,
                   chunk_rows: int = 256) -> pd.DataFrame:
    """Simulate every design row in compiled code, rows in parallel; no histories kept.

    Parameters
    ----------
    designs : pandas.DataFrame
        One row per design. Column names are dotted configuration fields (e.g.
        ``"absorber.gear_ratio"`` (-), ``"absorber.mass"`` (kg), ``"tuner.seed"`` (-),
        ``"absorber.coupling"``) whose values override ``base`` for that row (SI units; a value
        None deletes the key, see ``with_overrides``). The index labels name the rows in errors.
    base : Config
        Configuration every row starts from.
    progress : bool or None, optional
        Show a tqdm progress bar over chunks on stderr. None (default): only for more than
        `PROGRESS_MIN_ROWS` rows and when stderr is a terminal.
    chunk_rows : int, optional
        Design rows per kernel call (>= 1); the working arrays are O(chunk_rows), independent of
        the number of rows.

    Returns
    -------
    pandas.DataFrame
        The input columns (same index) followed by `result_columns()`: the primary's and the
        absorber stroke's max and RMS of displacement (cm), velocity (cm/s) and acceleration
        (cm/s²) -- the keys of ``Result.summary()`` prefixed by ``primary.``/``absorber.`` --, the
        performance indices ``pi.d_max`` ... ``pi.a_rms`` (-) against the uncontrolled run of the
        row's primary, excitation and simulation settings, and ``tuner_updates`` (-).
        ``attrs["uncontrolled_runs"]`` is the number of distinct uncontrolled reference runs made.

    Raises
    ------
    BatchError
        A row fails validation (``__cause__`` is the `ConfigError`; ``.row`` is its index label,
        ``.field`` the dotted field) or its run becomes non-finite (``.time``, s). Rows are
        validated (configuration and time step) as their chunk is prepared, before it runs, so
        each row's configuration is built once; `validate_designs` checks a whole table up
        front (``sartmd sweep`` does).
    """
    if not isinstance(designs, pd.DataFrame):
        raise TypeError(f"designs must be a pandas DataFrame (got {type(designs).__name__})")
    if not isinstance(base, Config):
        raise TypeError(f"base must be a Config (got {type(base).__name__})")
    if isinstance(chunk_rows, bool) or not isinstance(chunk_rows, numbers.Integral) or chunk_rows < 1:
        raise ValueError(f"chunk_rows must be an integer >= 1 (got {chunk_rows!r})")
    chunk_rows = int(chunk_rows)
    n_rows = len(designs)

    cols = result_columns()
    out_values = np.zeros((n_rows, len(cols) - 1))
    updates = np.zeros(n_rows, dtype=np.int64)
    references: dict[tuple, Result] = {}
    state = {"recompiled": False}

    starts = range(0, n_rows, chunk_rows)
    bar = None
    if _want_progress(progress, n_rows):
        from tqdm import tqdm

        bar = tqdm(total=len(starts), unit="chunk", desc=f"simulate_batch ({n_rows} rows)",
                   file=sys.stderr)
    try:
        for start in starts:
            chunk = designs.iloc[start:start + chunk_rows]
            values, upd = _run_chunk(chunk, base, references, state)
            out_values[start:start + len(chunk)] = values
            updates[start:start + len(chunk)] = upd
            if bar is not None:
                bar.update(1)
    finally:
        if bar is not None:
            bar.close()

    out = designs.copy()
    for j, name in enumerate(cols[:-1]):
        out[name] = out_values[:, j]
    out["tuner_updates"] = updates
    out.attrs["uncontrolled_runs"] = len(references)
    return out


def _run_chunk(chunk: pd.DataFrame, base: Config, references: dict, state: dict):
    """Prepare, pack and run one chunk (plus the references it needs that are not known yet)."""
    labels, plans, keys = [], [], []
    new_refs: dict[tuple, tuple] = {}  # key -> (plan, label of the first row needing it)
    for label, overrides in _row_overrides(chunk):
        cfg = _row_config(base, label, overrides)
        plans.append(_row_plan(cfg, label))
        labels.append(label)
        key = _reference_key(cfg)
        keys.append(key)
        if key not in references and key not in new_refs:
            new_refs[key] = (_row_plan(uncontrolled(cfg), label), label)
    ref_keys = list(new_refs)
    all_plans = plans + [new_refs[k][0] for k in ref_keys]
    if not state["recompiled"] and core.is_stale():  # rebuild a cache older than its sources
        _recompile_kernels()
        state["recompiled"] = True
    stats, info = _run_plans(all_plans)
    if (info[:, 0] != float(core.SOURCE_STAMP)).any():  # the kernel was built from older sources
        if not state["recompiled"]:
            _recompile_kernels()
            state["recompiled"] = True
            stats, info = _run_plans(all_plans)
        if (info[:, 0] != float(core.SOURCE_STAMP)).any():
            raise RuntimeError("the compiled batch kernel does not match its sources "
                               f"(stamp {core.SOURCE_STAMP}) even after recompiling")
    n = len(plans)
    for i, label in enumerate(labels):
        _check_blowup(info[i], label)
    for j, key in enumerate(ref_keys):
        _check_blowup(info[n + j], new_refs[key][1], "uncontrolled reference: ")
        references[key] = _result(all_plans[n + j].model, stats[n + j], info[n + j, 2])
    values = np.empty((n, len(result_columns()) - 1))
    for i in range(n):
        res = _result(plans[i].model, stats[i], info[i, 2])
        summary = res.summary()
        row = [v for block in summary.values() for v in block.values()]
        pis = performance_indices(res, references[keys[i]])
        row += [pis[k] for k in PI_KEYS]
        values[i] = row
    return values, info[:n, 2].astype(np.int64)


# --------------------------------------------------------------------------- design tables

_GRID_KEYS = ("start", "stop", "num")
_RANDOM_KEYS = ("dist", "low", "high", "n", "seed")
_DISTS = ("uniform",)


def settable_fields() -> tuple[str, ...]:
    """Dotted names a design column (or sweep axis) may set: `config.settable_fields` (every
    section's declared keys, every device's, their alternative spellings; not derived ones)."""
    return _config.settable_fields()


def _axis_error(name: str, message: str) -> ConfigError:
    return ConfigError(f"axes.{name}" if not name.startswith("axes.") else name, message)


def _is_number(x) -> bool:
    return isinstance(x, numbers.Real) and not isinstance(x, (bool, np.bool_))


def _finite_number(name: str, spec: Mapping, key: str) -> float:
    if key not in spec:
        raise _axis_error(name, f"missing key '{key}' in the axis spec")
    x = spec[key]
    if not _is_number(x) or not math.isfinite(float(x)):
        raise _axis_error(name, f"'{key}' must be a finite number (got {x!r})")
    return float(x)


def _count(name: str, spec: Mapping, key: str) -> int:
    if key not in spec:
        raise _axis_error(name, f"missing key '{key}' in the axis spec")
    x = spec[key]
    if isinstance(x, (bool, np.bool_)) or not isinstance(x, numbers.Integral):
        raise _axis_error(name, f"'{key}' must be an integer >= 1 (got {x!r})")
    if x < 1:
        raise _axis_error(name, f"'{key}' must be >= 1 (got {x})")
    return int(x)


def _check_keys(name: str, spec: Mapping, allowed: tuple[str, ...]) -> None:
    for key in spec:
        if key not in allowed:
            match = difflib.get_close_matches(str(key), list(allowed), n=1, cutoff=0.6)
            hint = f" (did you mean '{match[0]}'?)" if match else ""
            raise _axis_error(name, f"unknown key {key!r} in the axis spec (expected "
                                    f"{', '.join(allowed)}){hint}")


def _check_field(name) -> str:
    if not isinstance(name, str):
        raise ConfigError("axes", f"axis names must be strings (got {name!r})")
    known = settable_fields()
    if name not in known:
        match = difflib.get_close_matches(name, list(known), n=1, cutoff=0.6)
        hint = f" (did you mean '{match[0]}'?)" if match else ""
        if name == "excitation.samples":
            hint = " (derived from excitation.file, not settable)"
        raise _axis_error(name, f"not a configuration field{hint}")
    return name


def designs_from_axes(axes: Mapping) -> pd.DataFrame:
    """Design table: the Cartesian product of grid axes, crossed with a block of random axes.

    Parameters
    ----------
    axes : mapping of str to axis spec
        Keys are dotted configuration fields (checked against `config.FIELD_DOCS`, with a
        did-you-mean hint); values, in the field's SI unit, are one of

        * a non-empty list of values, e.g. ``[2, 3, 4]`` or ``["inertial", "rack_on_primary"]``;
        * ``{"start": a, "stop": b, "num": n}``: ``numpy.linspace(a, b, n)``, n >= 1;
        * ``{"dist": "uniform", "low": a, "high": b, "n": n, "seed": s}``: n draws of
          U(a, b) from ``numpy.random.default_rng(s)`` (seed: integer >= 0, default 0).

        Random axes are not crossed with each other: they must all have the same ``n`` and are
        zipped into one block of n rows, which is crossed with the grid axes like one axis (at
        the position of the first random axis).

    Returns
    -------
    pandas.DataFrame
        One row per design (``RangeIndex``), one column per axis in the order given; the first
        axis varies slowest.

    Raises
    ------
    ConfigError
        One line naming the axis (``field = "axes.<name>"``): unknown field, unknown key in an
        axis spec, empty list, ``num`` or ``n`` < 1, non-finite bounds, unknown ``dist``, random
        axes of different ``n``, or no axes at all.
    """
    if not isinstance(axes, Mapping):
        raise ConfigError("axes", f"axes must be a table/mapping (got {type(axes).__name__})")
    if not axes:
        raise ConfigError("axes", "no axes given: a sweep needs at least one axis")
    factors: list[tuple[list[str], list[list]]] = []  # (names, columns) per crossed factor
    random_block: tuple[list[str], list[list]] | None = None
    random_n: tuple[str, int] | None = None
    for name, spec in axes.items():
        name = _check_field(name)
        if isinstance(spec, (list, tuple, np.ndarray)):
            values = [_plain(v) for v in spec]
            if not values:
                raise _axis_error(name, "empty list of values")
            factors.append(([name], [values]))
        elif isinstance(spec, Mapping):
            if "dist" in spec:
                _check_keys(name, spec, _RANDOM_KEYS)
                dist = spec["dist"]
                if dist not in _DISTS:
                    raise _axis_error(name, f"unknown dist {dist!r} (expected one of "
                                            f"{', '.join(map(repr, _DISTS))})")
                low = _finite_number(name, spec, "low")
                high = _finite_number(name, spec, "high")
                if not low <= high:
                    raise _axis_error(name, f"'low' must be <= 'high' (got {low:g} > {high:g})")
                n = _count(name, spec, "n")
                seed = spec.get("seed", 0)
                if isinstance(seed, (bool, np.bool_)) or not isinstance(seed, numbers.Integral) \
                        or seed < 0:
                    raise _axis_error(name, f"'seed' must be an integer >= 0 (got {seed!r})")
                if random_n is not None and n != random_n[1]:
                    raise _axis_error(name, f"random axes are zipped and need the same n (got "
                                            f"n = {n}, but {random_n[0]} has n = {random_n[1]})")
                random_n = (name, n)
                values = np.random.default_rng(int(seed)).uniform(low, high, n).tolist()
                if random_block is None:
                    random_block = ([], [])
                    factors.append(random_block)
                random_block[0].append(name)
                random_block[1].append(values)
            else:
                _check_keys(name, spec, _GRID_KEYS)
                start = _finite_number(name, spec, "start")
                stop = _finite_number(name, spec, "stop")
                num = _count(name, spec, "num")
                factors.append(([name], [np.linspace(start, stop, num).tolist()]))
        else:
            raise _axis_error(name, "axis spec must be a list of values, {start, stop, num} or "
                                    f"{{dist, low, high, n, seed}} (got {type(spec).__name__})")
    sizes = [len(cols[0]) for _, cols in factors]
    total = math.prod(sizes)
    # index of each factor's level per row: first factor slowest (C order)
    levels = np.indices(sizes).reshape(len(sizes), total) if total else np.zeros((len(sizes), 0))
    data = {}
    for f, (names, cols) in enumerate(factors):
        idx = levels[f]
        for name, values in zip(names, cols):
            data[name] = [values[i] for i in idx]
    order = [n for n in axes]
    return pd.DataFrame({n: data[n] for n in order}, index=pd.RangeIndex(total))
