"""Configuration layer: TOML schema, validation and derived quantities.

A run is described by a TOML file (SI units throughout) with the sections
``[primary]``, ``[absorber]``, ``[tuner]``, ``[actuator]``, ``[excitation]`` and
``[simulation]``; see the class docstrings below (and `FIELD_DOCS`) for every
key. `load_config` / `config_from_dict` turn a document into a frozen,
fully validated `Config`; any problem is reported as a single `ConfigError`
naming the offending dotted field, e.g.::

    absorber.beta_min: must be < absorber.beta_max (got 0.7 >= 0.3)

Rules that depend on the kinds:

* ``absorber.kind = "none"``: only ``kind`` is used; the other *known* absorber
  keys are accepted and ignored (not validated), so a sweep can switch the
  absorber off by overriding ``absorber.kind`` alone. Unknown keys are errors.
* ``absorber.kind = "tmd"``: ``gear_ratio``, ``r1``, ``beta_min``, ``beta_max``,
  ``coupling``, ``m1``, ``m2`` and ``m_case`` must not be given.
* ``[tuner]`` and ``[actuator]`` are required only for ``absorber.kind =
  "sartmd"``; for the other kinds they may be absent (if present they are
  validated and kept). Tuner keys that do not apply to ``tuner.kind`` are errors
  (``with_overrides`` deletes a key when given the value ``None``).

The controller samples on integrator steps, so ``simulation.dt`` must divide
the tuner's sample period ``1 / tuner.sample_rate`` (to within 1e-9 relative).
Likewise ``simulation.t_end`` must be an integer multiple of ``simulation.dt``
(else the run would end at ``round(t_end / dt) * dt``, not at ``t_end``), a run
has at most ``10**9`` steps, and every forcing frequency reached (harmonic
``frequency``; start-up ``ramp_rate * min(t_acc, t_end)`` and ``f_max``) must
not exceed the step grid's Nyquist frequency ``1 / (2 dt)`` (else the sampled
force aliases). Derived quantities the runtime divides by or squares (``K/M``,
``c``, ``M2 r_g**2 / r1**2``, ``Mbar(beta)``) must be finite, and the absorber's
effective mass at most ``1e9`` times the primary mass (beyond that the 2-DOF
mass matrix, written in the stroke coordinate, loses its determinant to rounding).
A force record shorter than the run is allowed: the force is 0 after its last
sample (free vibration for the rest of the run).
The integrator-stability check of ``dt`` against the stiffest mode needs the
equations of motion and is provided as the hook `check_time_step`.

This module depends on the standard library and NumPy only (no SymPy/Numba).
Python run with ``-OO`` strips docstrings, and `FIELD_DOCS` (parsed from the
class docstrings) is then empty.
"""

from __future__ import annotations

import dataclasses
import difflib
import inspect
import math
import numbers
import os
import re
import tomllib
import types
import warnings
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

__all__ = [
    "ConfigError",
    "PrimaryConfig",
    "AbsorberConfig",
    "TunerConfig",
    "ActuatorConfig",
    "ExcitationConfig",
    "SimulationSettings",
    "Config",
    "FIELD_DOCS",
    "load_config",
    "config_from_dict",
    "config_to_dict",
    "with_overrides",
    "check_time_step",
    "paper_case_dict",
    "RK4_REAL_AXIS_LIMIT",
]

#: Real-axis stability limit of the classical 4th-order Runge-Kutta method:
#: ``|lambda| * dt <= 2.785`` for real negative eigenvalues ``lambda``.
RK4_REAL_AXIS_LIMIT = 2.785

_ABSORBER_KINDS = ("none", "tmd", "sartmd")
_COUPLINGS = ("inertial", "rack_on_primary")
_TUNER_KINDS = ("fixed", "stft", "ideal")
_SIGNALS = ("primary_displacement", "excitation", "absorber_stroke")
_EXCITATION_KINDS = ("machine_startup", "harmonic", "record")
_RECORD_SUFFIXES = (".npy", ".csv", ".txt")
_INT_MAX = 2**63 - 1
_REL_TOL = 1e-9
_MAX_STEPS = 10**9  # integrator steps per run
_MAX_MASS_RATIO = 1e9  # absorber effective mass / primary mass


# --------------------------------------------------------------------------- errors


class ConfigError(ValueError):
    """Invalid configuration.

    Attributes:
        field: Dotted name of the offending field, e.g. ``"absorber.beta_min"``
            (a section name, or the file path for unreadable/malformed files).
        message: One-line description of the problem.

    ``str(err)`` is the single line ``"<field>: <message>"``.
    """

    def __init__(self, field: str, message: str) -> None:
        field = _one_line(str(field))
        message = _one_line(str(message))
        super().__init__(field, message)
        self.field = field
        self.message = message

    def __str__(self) -> str:
        return f"{self.field}: {self.message}"


def _one_line(text: str) -> str:
    return " ".join(text.split())


def _safe_repr(value: Any, limit: int = 60) -> str:
    try:
        text = repr(value)
    except Exception:  # a user object whose __repr__ fails must not escape
        text = f"<{type(value).__name__} object>"
    text = _one_line(text)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _num(x: float) -> str:
    """Compact, precise rendering of a number for messages."""
    if isinstance(x, numbers.Integral):
        return str(int(x))
    return f"{float(x):.12g}"


def _describe(value: Any) -> str:
    """Type-and-value description of an input value (TOML vocabulary)."""
    if value is None:
        return "None"
    if isinstance(value, (bool, np.bool_)):
        return f"boolean {str(bool(value)).lower()}"
    if isinstance(value, str):
        return f"string {_safe_repr(value)}"
    if isinstance(value, Mapping):
        return "table"
    if isinstance(value, (list, tuple)):
        return f"array of length {len(value)}"
    if isinstance(value, numbers.Integral):
        return f"integer {_safe_repr(value)}"
    if isinstance(value, numbers.Real):
        return f"float {_safe_repr(value)}"
    return f"{type(value).__name__} {_safe_repr(value)}"


def _key_text(name: str) -> str:
    """``name`` as written in TOML: bare if possible, else quoted (and shortened)."""
    if re.fullmatch(r"[A-Za-z0-9_-]{1,60}", name):
        return name
    inner = repr(name)[1:-1].replace('"', '\\"')
    if len(inner) > 40:
        inner = inner[:37] + "..."
    return f'"{inner}"'


def _did_you_mean(word: str, candidates: tuple[str, ...] | list[str], quote: str = "'") -> str:
    match = difflib.get_close_matches(word, list(candidates), n=1, cutoff=0.6)
    if match:
        return f" (did you mean {quote}{match[0]}{_closing(quote)}?)"
    return ""


def _closing(quote: str) -> str:
    return "]" if quote == "[" else quote


def _choices(items: tuple[str, ...]) -> str:
    return ", ".join(f"'{s}'" for s in items)


# --------------------------------------------------------------------------- dataclasses


@dataclass(frozen=True)
class PrimaryConfig:
    """Primary structure (section ``[primary]``): a single-degree-of-freedom oscillator.

    Attributes:
        mass: Mass M of the primary structure (kg), > 0.
        stiffness: Stiffness K of the primary structure (N/m), > 0.
        damping_ratio: Viscous damping ratio zeta of the primary, 0 <= zeta < 1 (-); None if only damping is given.
        damping: Viscous damping coefficient C of the primary (N s/m), >= 0; overrides damping_ratio; None if not given.
    """

    mass: float
    stiffness: float
    damping_ratio: float | None = None
    damping: float | None = None

    @property
    def c(self) -> float:
        """Damping coefficient (N s/m): ``damping`` if given, else ``2 zeta sqrt(K M)``."""
        if self.damping is not None:
            return self.damping
        zeta = self.damping_ratio if self.damping_ratio is not None else 0.0
        return 2.0 * zeta * math.sqrt(self.stiffness * self.mass)

    @property
    def omega_n(self) -> float:
        """Undamped natural circular frequency ``sqrt(K / M)`` (rad/s)."""
        return math.sqrt(self.stiffness / self.mass)

    @property
    def f_n(self) -> float:
        """Undamped natural frequency ``sqrt(K / M) / (2 pi)`` (Hz)."""
        return self.omega_n / (2.0 * math.pi)


@dataclass(frozen=True)
class AbsorberConfig:
    """Vibration absorber (section ``[absorber]``): none, a TMD, or a SARTMD.

    For a SARTMD the effective (mean) mass is
    ``Mbar(beta) = m_case + 1.5 m1 + m2 + m2 r_g**2 beta**2`` (kg). When
    ``damping`` is not given, the damping coefficient is derived from
    ``damping_ratio`` as ``c = 2 zeta sqrt(K Mbar_ref)`` with the reference mass
    ``Mbar_ref = Mbar((beta_min + beta_max) / 2)`` for a SARTMD and
    ``Mbar_ref = mass`` for a TMD. The paper's value of c is not recoverable;
    this rule makes zeta exact at mid-range beta (for the paper's case
    c = 7.858 N s/m, close to the TMD's 7.85 N s/m). Fields that do not apply to
    ``kind`` are None.

    Attributes:
        kind: Absorber type, one of 'none', 'tmd', 'sartmd' (-).
        mass: Absorber mass m (kg), > 0; for sartmd the total M1 + M2 (m_case is extra) and may be omitted if m1, m2 are given.
        stiffness: Stiffness k of the absorber spring (N/m), > 0.
        damping_ratio: Damping ratio zeta of the absorber, 0 <= zeta < 1 (-); None if only damping is given.
        damping: Damping coefficient c of the absorber (N s/m), >= 0; overrides damping_ratio; None if not given.
        gear_ratio: Gear ratio r_g of the SARTMD, nonzero; negative allowed (planetary configuration B) since only r_g**2 enters (-).
        r1: Radius R1 of the SARTMD's rolling gear (m), > 0.
        beta_min: Smallest radius ratio beta = R2/R1 of the SARTMD, > 0 (-).
        beta_max: Largest radius ratio beta = R2/R1 of the SARTMD, > beta_min (-).
        coupling: How the SARTMD couples to the primary, 'inertial' or 'rack_on_primary' (-); default 'inertial'.
        m1: Mass M1 of the rolling gear, a solid disk (kg), > 0; give with m2, else mass / 2.
        m2: Mass M2 of the flywheel, on a rim of radius R2 = beta R1 (kg), > 0; give with m1, else mass / 2.
        m_case: Mass M_case of the box and gearbox casing, translation only (kg), >= 0; default 0.
    """

    kind: str
    mass: float | None = None
    stiffness: float | None = None
    damping_ratio: float | None = None
    damping: float | None = None
    gear_ratio: float | None = None
    r1: float | None = None
    beta_min: float | None = None
    beta_max: float | None = None
    coupling: str | None = None
    m1: float | None = None
    m2: float | None = None
    m_case: float | None = None

    def mean_mass_eff(self, beta: Any) -> Any:
        """Effective mass Mbar(beta) (kg).

        ``m_case + 1.5 m1 + m2 + m2 r_g**2 beta**2`` for a SARTMD (``beta`` may be a
        float or a NumPy array), ``mass`` for a TMD, 0 for ``kind = 'none'``.
        """
        if self.kind == "sartmd":
            assert self.m1 is not None and self.m2 is not None and self.gear_ratio is not None
            m_case = self.m_case or 0.0
            return m_case + 1.5 * self.m1 + self.m2 + self.m2 * self.gear_ratio**2 * beta**2
        if self.kind == "tmd":
            assert self.mass is not None
            return self.mass
        return 0.0

    @property
    def beta_mid(self) -> float | None:
        """Mid-range radius ratio ``(beta_min + beta_max) / 2`` (-); None unless sartmd."""
        if self.beta_min is None or self.beta_max is None:
            return None
        return 0.5 * (self.beta_min + self.beta_max)

    @property
    def reference_mass(self) -> float:
        """Mass Mbar_ref (kg) used to turn damping_ratio into c (see class docstring)."""
        if self.kind == "sartmd":
            return float(self.mean_mass_eff(self.beta_mid))
        if self.kind == "tmd":
            assert self.mass is not None
            return self.mass
        return 0.0

    @property
    def c(self) -> float:
        """Damping coefficient (N s/m): ``damping`` if given, else ``2 zeta sqrt(k Mbar_ref)``.

        ``Mbar_ref = Mbar((beta_min + beta_max) / 2)`` for a SARTMD, ``mass`` for a
        TMD; 0 for ``kind = 'none'``.
        """
        if self.kind == "none":
            return 0.0
        if self.damping is not None:
            return self.damping
        zeta = self.damping_ratio if self.damping_ratio is not None else 0.0
        assert self.stiffness is not None
        return 2.0 * zeta * math.sqrt(self.stiffness * self.reference_mass)


@dataclass(frozen=True)
class TunerConfig:
    """Tuning law for beta (section ``[tuner]``); fields not used by ``kind`` are None.

    ``fixed`` holds ``beta``; ``stft`` estimates the dominant frequency of
    ``signal`` by a short-time Fourier transform; ``ideal`` uses the true
    instantaneous excitation frequency (not available for a recorded excitation).

    Attributes:
        kind: Tuning law, one of 'fixed', 'stft', 'ideal' (-).
        beta: Constant radius ratio commanded by the fixed tuner (-), > 0; within [beta_min, beta_max] for a sartmd.
        signal: Signal analysed by the stft tuner, 'primary_displacement', 'excitation' or 'absorber_stroke' (-).
        sample_rate: Controller sample rate (Hz), > 0; for ideal None means every integrator step.
        window: STFT window length (samples), integer >= 8.
        hop: Samples between STFT updates (samples), integer >= 1.
        nfft: DFT length, zero padding included (samples), integer >= window; default window.
        interpolate: Refine the STFT peak by parabolic interpolation (bool); default true.
        band: Frequency search band [f_lo, f_hi] of the stft tuner (Hz), 0 <= f_lo < f_hi <= sample_rate / 2.
        off_tune: Relative amplitude of the tuning error injected into the frequency estimate, 0 <= off_tune < 1 (-); default 0.
        seed: Seed of the random tuning error (-), integer >= 0; default 0.
    """

    kind: str
    beta: float | None = None
    signal: str | None = None
    sample_rate: float | None = None
    window: int | None = None
    hop: int | None = None
    nfft: int | None = None
    interpolate: bool | None = None
    band: tuple[float, float] | None = None
    off_tune: float | None = None
    seed: int | None = None


@dataclass(frozen=True)
class ActuatorConfig:
    """Actuator that moves the flywheel radius (section ``[actuator]``).

    The realised beta follows the command through a first-order lag with
    ``time_constant`` and, optionally, a rate limit ``beta_rate_max``.

    Attributes:
        time_constant: Time constant of the first-order actuator lag (s), > 0 and >= simulation.dt.
        beta_rate_max: Maximum rate of change of beta (1/s), > 0; default inf (no rate limit).
        beta0: Initial radius ratio beta at t = 0 (-), within [beta_min, beta_max]; None means the tuner's first command (fixed: its beta; ideal: the command for the forcing frequency at t = 0; stft: beta_max, the lowest frequency, held until the first window is full).
    """

    time_constant: float
    beta_rate_max: float = math.inf
    beta0: float | None = None


@dataclass(frozen=True, eq=False)
class ExcitationConfig:
    """External force on the primary (section ``[excitation]``); fields not used by ``kind`` are None.

    ``machine_startup``: rotating unbalance whose frequency ramps as
    ``f = ramp_rate t`` for ``t < t_acc`` and ``f = f_max`` afterwards.
    ``harmonic``: ``amplitude sin(2 pi frequency t)``. ``record``: a sampled
    force read from ``file`` when the configuration is loaded, linearly
    interpolated between samples; a record shorter than the run is allowed and
    the force is 0 after its last sample (the rest of the run is free vibration).

    Attributes:
        kind: Excitation type, one of 'machine_startup', 'harmonic', 'record' (-).
        unbalance_mass: Unbalanced rotating mass m of the machine (kg), > 0.
        eccentricity: Eccentricity r of the unbalanced mass (m), > 0.
        ramp_rate: Rate of the frequency run-up (Hz/s), > 0; ramp_rate * min(t_acc, t_end) <= 1 / (2 simulation.dt).
        f_max: Rotation frequency after the run-up (Hz), > 0; <= 1 / (2 simulation.dt) if reached (t_acc < t_end).
        t_acc: Duration of the run-up (s), > 0.
        tangential: Include the tangential force term -m r domega/dt cos(phi) (bool); default false.
        amplitude: Amplitude of the harmonic force (N), finite.
        frequency: Frequency of the harmonic force (Hz), 0 < frequency <= 1 / (2 simulation.dt).
        file: Absolute path of the force record (path): .npy or a one-column .csv/.txt, in N; may be shorter than the run (force 0 after the last sample).
        sample_rate: Sample rate of the force record (Hz), > 0.
        samples: Force record samples (N), read-only float64 array loaded from file.
    """

    kind: str
    unbalance_mass: float | None = None
    eccentricity: float | None = None
    ramp_rate: float | None = None
    f_max: float | None = None
    t_acc: float | None = None
    tangential: bool | None = None
    amplitude: float | None = None
    frequency: float | None = None
    file: Path | None = None
    sample_rate: float | None = None
    samples: np.ndarray | None = field(default=None, repr=False)

    def _key(self) -> tuple:
        return tuple(getattr(self, f.name) for f in dataclasses.fields(self) if f.name != "samples")

    def __eq__(self, other: object) -> bool:
        if other.__class__ is not self.__class__:
            return NotImplemented
        assert isinstance(other, ExcitationConfig)
        if self._key() != other._key():
            return False
        if self.samples is None or other.samples is None:
            return self.samples is None and other.samples is None
        return bool(np.array_equal(self.samples, other.samples))

    def __hash__(self) -> int:
        return hash(self._key())


@dataclass(frozen=True)
class SimulationSettings:
    """Time integration (section ``[simulation]``).

    Attributes:
        t_end: Duration of the simulated run (s), > 0; an integer multiple of dt (to within 1e-9 relative).
        dt: Integrator time step (s), 0 < dt <= t_end, at most 10**9 steps per run; must divide t_end and 1 / tuner.sample_rate.
    """

    t_end: float
    dt: float


@dataclass(frozen=True)
class Config:
    """A complete, validated run description. Build it with `load_config` or `config_from_dict`.

    Attributes:
        primary: Primary structure (section [primary]).
        absorber: Absorber (section [absorber]).
        tuner: Tuning law (section [tuner]); None if absent (allowed unless absorber.kind = 'sartmd').
        actuator: Actuator (section [actuator]); None if absent (allowed unless absorber.kind = 'sartmd').
        excitation: External force (section [excitation]).
        simulation: Time integration (section [simulation]).
    """

    primary: PrimaryConfig
    absorber: AbsorberConfig
    tuner: TunerConfig | None
    actuator: ActuatorConfig | None
    excitation: ExcitationConfig
    simulation: SimulationSettings

    @property
    def steps_per_sample(self) -> int | None:
        """Integrator steps per controller sample (-); 1 if the tuner samples every step, None without tuner."""
        if self.tuner is None:
            return None
        if self.tuner.sample_rate is None:
            return 1
        return int(round(1.0 / (self.tuner.sample_rate * self.simulation.dt)))


_SECTION_CLASSES: Mapping[str, type] = types.MappingProxyType({
    "primary": PrimaryConfig,
    "absorber": AbsorberConfig,
    "tuner": TunerConfig,
    "actuator": ActuatorConfig,
    "excitation": ExcitationConfig,
    "simulation": SimulationSettings,
})
_SECTIONS = tuple(_SECTION_CLASSES)
# Keys a document may set, per section (every dataclass field except derived ones).
_DERIVED_FIELDS: Mapping[str, tuple[str, ...]] = types.MappingProxyType({"excitation": ("samples",)})
_KEYS: Mapping[str, tuple[str, ...]] = types.MappingProxyType({
    name: tuple(f.name for f in dataclasses.fields(cls) if f.name not in _DERIVED_FIELDS.get(name, ()))
    for name, cls in _SECTION_CLASSES.items()
})


def _parse_attributes(cls: type) -> dict[str, str]:
    doc = inspect.cleandoc(cls.__doc__ or "")
    out: dict[str, str] = {}
    in_attrs = False
    for line in doc.splitlines():
        if line.strip() == "Attributes:":
            in_attrs = True
            continue
        if in_attrs:
            if not line.strip():
                break
            m = re.match(r"^\s+(\w+): (.*\S)\s*$", line)
            if m:
                out[m.group(1)] = m.group(2)
    return out


def _build_field_docs() -> Mapping[str, str]:
    docs: dict[str, str] = {}
    for section, cls in _SECTION_CLASSES.items():
        for name, text in _parse_attributes(cls).items():
            docs[f"{section}.{name}"] = text
    return types.MappingProxyType(docs)


#: Read-only mapping from dotted field name (e.g. ``"absorber.gear_ratio"``) to its
#: one-line documentation with SI unit, parsed from the class docstrings.
FIELD_DOCS: Mapping[str, str] = _build_field_docs()


# --------------------------------------------------------------------------- reading helpers


class _Section:
    """Typed, checked access to one table of the document."""

    def __init__(self, name: str, table: Mapping[str, Any]) -> None:
        self.name = name
        self.table = table

    def f(self, key: str) -> str:
        return f"{self.name}.{key}"

    def has(self, key: str) -> bool:
        return key in self.table

    def error(self, key: str, message: str) -> ConfigError:
        return ConfigError(self.f(key), message)

    def _get(self, key: str, required: bool) -> Any:
        if key not in self.table:
            if required:
                raise self.error(key, f"missing required key '{key}' in [{self.name}]")
            return None
        value = self.table[key]
        if value is None:
            if required:
                raise self.error(key, f"missing required key '{key}' in [{self.name}] (got None)")
        return value

    def number(self, key: str, *, required: bool = True, allow_inf: bool = False) -> float | None:
        value = self._get(key, required)
        if value is None:
            return None
        if not isinstance(value, numbers.Real) or isinstance(value, (bool, np.bool_)):
            raise self.error(key, f"must be a number (got {_describe(value)})")
        try:
            x = float(value)
        except (TypeError, ValueError, OverflowError, ArithmeticError):
            raise self.error(key, f"number out of range (got {_safe_repr(value)})") from None
        what = "a finite number or inf" if allow_inf else "a finite number"
        if math.isnan(x):
            raise self.error(key, f"must be {what} (got nan)")
        if math.isinf(x) and not (allow_inf and x > 0):
            raise self.error(key, f"must be {what} (got {x})")
        return x

    def integer(self, key: str, *, required: bool = True) -> int | None:
        value = self._get(key, required)
        if value is None:
            return None
        if isinstance(value, (bool, np.bool_)) or not isinstance(value, numbers.Real):
            raise self.error(key, f"must be an integer (got {_describe(value)})")
        if isinstance(value, numbers.Integral):
            n = int(value)
        else:
            try:
                x = float(value)
            except (TypeError, ValueError, OverflowError, ArithmeticError):
                raise self.error(key, f"must be an integer (got {_safe_repr(value)})") from None
            if not math.isfinite(x) or not x.is_integer():
                raise self.error(key, f"must be an integer (got {_num(x) if math.isfinite(x) else x})")
            n = int(x)
        if abs(n) > _INT_MAX:
            raise self.error(key, f"integer out of range (got {_safe_repr(n)}; |value| must be <= {_INT_MAX})")
        return n

    def boolean(self, key: str, *, required: bool = False) -> bool | None:
        value = self._get(key, required)
        if value is None:
            return None
        if not isinstance(value, (bool, np.bool_)):
            raise self.error(key, f"must be a boolean true/false (got {_describe(value)})")
        return bool(value)

    def choice(self, key: str, allowed: tuple[str, ...], *, required: bool = True) -> str | None:
        value = self._get(key, required)
        if value is None:
            return None
        if not isinstance(value, str):
            raise self.error(key, f"must be a string, one of {_choices(allowed)} (got {_describe(value)})")
        if value not in allowed:
            raise self.error(
                key,
                f"unknown value {_safe_repr(value)} (expected one of {_choices(allowed)})"
                + _did_you_mean(value, allowed),
            )
        return value

    def pair(self, key: str, *, required: bool = True) -> tuple[float, float] | None:
        value = self._get(key, required)
        if value is None:
            return None
        if isinstance(value, np.ndarray):
            value = value.tolist() if value.ndim == 1 else value
        if not isinstance(value, (list, tuple)):
            raise self.error(key, f"must be an array of 2 numbers [low, high] (got {_describe(value)})")
        if len(value) != 2:
            raise self.error(key, f"must be an array of 2 numbers [low, high] (got length {len(value)})")
        out = []
        for i, item in enumerate(value):
            if not isinstance(item, numbers.Real) or isinstance(item, (bool, np.bool_)):
                raise self.error(key, f"element {i} must be a number (got {_describe(item)})")
            try:
                x = float(item)
            except (TypeError, ValueError, OverflowError, ArithmeticError):
                raise self.error(key, f"element {i} is out of range (got {_safe_repr(item)})") from None
            if not math.isfinite(x):
                raise self.error(key, f"element {i} must be a finite number (got {x})")
            out.append(x)
        return (out[0], out[1])

    def path(self, key: str, base_dir: Path | None, *, required: bool = True) -> Path | None:
        value = self._get(key, required)
        if value is None:
            return None
        if not isinstance(value, (str, os.PathLike)):
            raise self.error(key, f"must be a string path (got {_describe(value)})")
        try:
            p = Path(value)
            text = str(p)
        except (TypeError, ValueError):
            raise self.error(key, f"invalid path {_safe_repr(value)}") from None
        if not str(value).strip() or "\x00" in text:
            raise self.error(key, f"invalid path {_safe_repr(value)}")
        try:
            if not p.is_absolute():
                p = (base_dir if base_dir is not None else Path.cwd()) / p
            p = Path(os.path.abspath(p))
        except (OSError, ValueError, TypeError) as exc:
            raise self.error(key, f"invalid path {_safe_repr(value)} ({exc})") from None
        return p

    def forbid(self, keys: tuple[str, ...], reason: str) -> None:
        for key in keys:
            if key in self.table:
                raise self.error(key, reason)


def _require(cond: bool, fld: str, message: str) -> None:
    if not cond:
        raise ConfigError(fld, message)


def _check_keys(name: str, table: Mapping[str, Any]) -> None:
    known = _KEYS[name]
    for key in table:
        if not isinstance(key, str):
            raise ConfigError(name, f"keys in [{name}] must be strings (got {_describe(key)})")
        if key not in known:
            hint = _did_you_mean(key, known)
            if not hint:
                hint = f" (known keys: {', '.join(known)})"
            raise ConfigError(f"{name}.{_key_text(key)}", f"unknown key {_safe_repr(key)} in [{name}]{hint}")


def _damping(s: _Section) -> tuple[float | None, float | None]:
    zeta = s.number("damping_ratio", required=False)
    c = s.number("damping", required=False)
    if zeta is None and c is None:
        raise s.error("damping_ratio", f"missing: give damping_ratio (-) or damping (N s/m) in [{s.name}]")
    if zeta is not None:
        _require(0.0 <= zeta < 1.0, s.f("damping_ratio"), f"must satisfy 0 <= damping_ratio < 1 (got {_num(zeta)})")
    if c is not None:
        _require(c >= 0.0, s.f("damping"), f"must be >= 0 (got {_num(c)})")
    return zeta, c


def _positive(s: _Section, key: str, *, required: bool = True, allow_inf: bool = False) -> float | None:
    x = s.number(key, required=required, allow_inf=allow_inf)
    if x is not None:
        _require(x > 0.0, s.f(key), f"must be > 0 (got {_num(x)})")
    return x


# --------------------------------------------------------------------------- sections


def _parse_primary(s: _Section) -> PrimaryConfig:
    mass = _positive(s, "mass")
    stiffness = _positive(s, "stiffness")
    zeta, c = _damping(s)
    assert mass is not None and stiffness is not None
    return PrimaryConfig(mass=mass, stiffness=stiffness, damping_ratio=zeta, damping=c)


_SARTMD_ONLY = ("gear_ratio", "r1", "beta_min", "beta_max", "coupling", "m1", "m2", "m_case")


def _parse_absorber(s: _Section) -> AbsorberConfig:
    kind = s.choice("kind", _ABSORBER_KINDS)
    assert kind is not None
    if kind == "none":
        return AbsorberConfig(kind="none")
    if kind == "tmd":
        s.forbid(_SARTMD_ONLY, "only for kind = 'sartmd' (absorber.kind is 'tmd')")
        mass = _positive(s, "mass")
        stiffness = _positive(s, "stiffness")
        zeta, c = _damping(s)
        return AbsorberConfig(kind="tmd", mass=mass, stiffness=stiffness, damping_ratio=zeta, damping=c)

    # sartmd
    m1 = _positive(s, "m1", required=False)
    m2 = _positive(s, "m2", required=False)
    if (m1 is None) != (m2 is None):
        given, other = ("m1", "m2") if m1 is not None else ("m2", "m1")
        raise s.error(other, f"must be given together with absorber.{given} (or give neither and only mass)")
    mass = _positive(s, "mass", required=m1 is None)
    if m1 is not None and m2 is not None:
        total = m1 + m2
        if mass is None:
            mass = total
        else:
            _require(
                abs(mass - total) <= _REL_TOL * max(mass, total),
                s.f("mass"),
                f"must equal absorber.m1 + absorber.m2 = {_num(total)} kg or be omitted (got {_num(mass)})",
            )
    else:
        assert mass is not None
        m1 = m2 = 0.5 * mass
    stiffness = _positive(s, "stiffness")
    zeta, c = _damping(s)
    r_g = s.number("gear_ratio")
    assert r_g is not None
    _require(
        r_g != 0.0,
        s.f("gear_ratio"),
        "must be nonzero (got 0); negative values are allowed (planetary configuration B, only r_g**2 enters)",
    )
    r1 = _positive(s, "r1")
    beta_min = _positive(s, "beta_min")
    beta_max = _positive(s, "beta_max")
    assert beta_min is not None and beta_max is not None
    _require(
        beta_min < beta_max,
        s.f("beta_min"),
        f"must be < absorber.beta_max (got {_num(beta_min)} >= {_num(beta_max)})",
    )
    coupling = s.choice("coupling", _COUPLINGS, required=False) or "inertial"
    m_case = s.number("m_case", required=False)
    if m_case is None:
        m_case = 0.0
    _require(m_case >= 0.0, s.f("m_case"), f"must be >= 0 (got {_num(m_case)})")
    return AbsorberConfig(
        kind="sartmd",
        mass=mass,
        stiffness=stiffness,
        damping_ratio=zeta,
        damping=c,
        gear_ratio=r_g,
        r1=r1,
        beta_min=beta_min,
        beta_max=beta_max,
        coupling=coupling,
        m1=m1,
        m2=m2,
        m_case=m_case,
    )


_TUNER_APPLIES: Mapping[str, tuple[str, ...]] = types.MappingProxyType({
    "beta": ("fixed",),
    "signal": ("stft",),
    "sample_rate": ("stft", "ideal"),
    "window": ("stft",),
    "hop": ("stft",),
    "nfft": ("stft",),
    "interpolate": ("stft",),
    "band": ("stft",),
    "off_tune": ("stft", "ideal"),
    "seed": ("stft", "ideal"),
})


def _parse_tuner(s: _Section) -> TunerConfig:
    kind = s.choice("kind", _TUNER_KINDS)
    assert kind is not None
    for key, kinds in _TUNER_APPLIES.items():
        if kind not in kinds and s.has(key):
            which = f"= '{kinds[0]}'" if len(kinds) == 1 else f"in ({_choices(kinds)})"
            raise s.error(key, f"only for kind {which} (tuner.kind is '{kind}')")
    if kind == "fixed":
        beta = _positive(s, "beta")
        return TunerConfig(kind="fixed", beta=beta)

    sample_rate = _positive(s, "sample_rate", required=kind == "stft")
    off_tune = s.number("off_tune", required=False)
    if off_tune is None:
        off_tune = 0.0
    _require(0.0 <= off_tune < 1.0, s.f("off_tune"), f"must satisfy 0 <= off_tune < 1 (got {_num(off_tune)})")
    seed = s.integer("seed", required=False)
    if seed is None:
        seed = 0
    _require(seed >= 0, s.f("seed"), f"must be >= 0 (got {seed})")
    if kind == "ideal":
        return TunerConfig(kind="ideal", sample_rate=sample_rate, off_tune=off_tune, seed=seed)

    assert sample_rate is not None
    signal = s.choice("signal", _SIGNALS)
    window = s.integer("window")
    assert window is not None
    _require(window >= 8, s.f("window"), f"must be an integer >= 8 (got {window})")
    hop = s.integer("hop")
    assert hop is not None
    _require(hop >= 1, s.f("hop"), f"must be an integer >= 1 (got {hop})")
    nfft = s.integer("nfft", required=False)
    if nfft is None:
        nfft = window
    _require(nfft >= window, s.f("nfft"), f"must be >= tuner.window = {window} (got {nfft})")
    interpolate = s.boolean("interpolate")
    if interpolate is None:
        interpolate = True
    band = s.pair("band")
    assert band is not None
    f_lo, f_hi = band
    _require(f_lo >= 0.0, s.f("band"), f"f_lo must be >= 0 Hz (got {_num(f_lo)})")
    _require(f_lo < f_hi, s.f("band"), f"must satisfy f_lo < f_hi (got [{_num(f_lo)}, {_num(f_hi)}])")
    nyquist = 0.5 * sample_rate
    _require(
        f_hi <= nyquist,
        s.f("band"),
        f"f_hi = {_num(f_hi)} Hz exceeds the Nyquist frequency tuner.sample_rate / 2 = {_num(nyquist)} Hz",
    )
    k_lo = _bin_index(f_lo * nfft / sample_rate, round_up=True)
    k_hi = _bin_index(f_hi * nfft / sample_rate, round_up=False)
    _require(
        k_lo <= k_hi,
        s.f("band"),
        f"[{_num(f_lo)}, {_num(f_hi)}] Hz contains no DFT bin (bin spacing sample_rate / nfft = "
        f"{_num(sample_rate / nfft)} Hz)",
    )
    return TunerConfig(
        kind="stft",
        signal=signal,
        sample_rate=sample_rate,
        window=window,
        hop=hop,
        nfft=nfft,
        interpolate=interpolate,
        band=(f_lo, f_hi),
        off_tune=off_tune,
        seed=seed,
    )


def _bin_index(x: float, round_up: bool) -> int:
    """Ceil/floor of ``x`` snapping within 1e-9 of an integer (as runtime.stft.band_bins)."""
    k = round(x)
    if abs(x - k) <= 1e-9 * max(1.0, abs(x)):
        return int(k)
    return int(math.ceil(x) if round_up else math.floor(x))


def _parse_actuator(s: _Section) -> ActuatorConfig:
    tau = _positive(s, "time_constant")
    rate = _positive(s, "beta_rate_max", required=False, allow_inf=True)
    beta0 = _positive(s, "beta0", required=False)
    assert tau is not None
    return ActuatorConfig(time_constant=tau, beta_rate_max=math.inf if rate is None else rate, beta0=beta0)


_EXCITATION_APPLIES: Mapping[str, str] = types.MappingProxyType({
    "unbalance_mass": "machine_startup",
    "eccentricity": "machine_startup",
    "ramp_rate": "machine_startup",
    "f_max": "machine_startup",
    "t_acc": "machine_startup",
    "tangential": "machine_startup",
    "amplitude": "harmonic",
    "frequency": "harmonic",
    "file": "record",
    "sample_rate": "record",
})


def _parse_excitation(s: _Section, base_dir: Path | None) -> ExcitationConfig:
    kind = s.choice("kind", _EXCITATION_KINDS)
    assert kind is not None
    for key, owner in _EXCITATION_APPLIES.items():
        if owner != kind and s.has(key):
            raise s.error(key, f"only for kind = '{owner}' (excitation.kind is '{kind}')")
    if kind == "machine_startup":
        return ExcitationConfig(
            kind=kind,
            unbalance_mass=_positive(s, "unbalance_mass"),
            eccentricity=_positive(s, "eccentricity"),
            ramp_rate=_positive(s, "ramp_rate"),
            f_max=_positive(s, "f_max"),
            t_acc=_positive(s, "t_acc"),
            tangential=bool(s.boolean("tangential")),
        )
    if kind == "harmonic":
        return ExcitationConfig(kind=kind, amplitude=s.number("amplitude"), frequency=_positive(s, "frequency"))
    path = s.path("file", base_dir)
    assert path is not None
    sample_rate = _positive(s, "sample_rate")
    samples = _load_record(s.f("file"), path)
    return ExcitationConfig(kind=kind, file=path, sample_rate=sample_rate, samples=samples)


def _load_record(fld: str, path: Path) -> np.ndarray:
    """Load a force record as a read-only 1-D float64 array, or raise ConfigError on ``fld``."""
    try:
        exists, is_file = path.exists(), path.is_file()
    except (OSError, ValueError) as exc:
        raise ConfigError(fld, f"cannot access record file {_safe_repr(str(path), 200)} ({exc})") from None
    _require(exists, fld, f"record file not found: {str(path)!r}")
    _require(is_file, fld, f"record path is not a regular file: {str(path)!r}")
    suffix = path.suffix.lower()
    _require(
        suffix in _RECORD_SUFFIXES,
        fld,
        f"unsupported record format {suffix or '(no suffix)'!r} (expected one of {', '.join(_RECORD_SUFFIXES)})",
    )
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # e.g. numpy's "Empty input file" warning
            if suffix == ".npy":
                raw = np.load(path, allow_pickle=False)
            else:
                raw = np.loadtxt(path, delimiter="," if suffix == ".csv" else None, comments="#", ndmin=2, dtype=float)
    except Exception as exc:  # third-party parsers raise many types; all mean "cannot load"
        raise ConfigError(fld, f"cannot load record {str(path)!r}: {type(exc).__name__}: {exc}") from None
    if not isinstance(raw, np.ndarray):
        raise ConfigError(fld, f"record {str(path)!r} does not hold a single array")
    _require(
        raw.dtype.kind in "iuf",
        fld,
        f"record must hold real numbers (got dtype {raw.dtype})",
    )
    if raw.ndim == 2 and raw.shape[1] == 1:
        raw = raw[:, 0]
    _require(raw.ndim == 1, fld, f"record must be 1-D or a single column (got shape {raw.shape})")
    _require(raw.shape[0] >= 2, fld, f"record must have at least 2 samples (got {raw.shape[0]})")
    samples = np.array(raw, dtype=np.float64, copy=True)
    bad = np.flatnonzero(~np.isfinite(samples))
    if bad.size:
        i = int(bad[0])
        raise ConfigError(
            fld, f"record contains a non-finite value ({samples[i]}) at index {i} ({bad.size} bad sample(s))"
        )
    samples.setflags(write=False)
    return samples


def _parse_simulation(s: _Section) -> SimulationSettings:
    t_end = _positive(s, "t_end")
    dt = _positive(s, "dt")
    assert t_end is not None and dt is not None
    _require(dt <= t_end, s.f("dt"), f"must be <= simulation.t_end = {_num(t_end)} s (got {_num(dt)})")
    steps = t_end / dt
    _require(
        steps <= _MAX_STEPS,
        s.f("dt"),
        f"too small: t_end / dt = {steps:.6g} steps, more than the {_MAX_STEPS} steps a run may have (got {_num(dt)})",
    )
    return SimulationSettings(t_end=t_end, dt=dt)


# --------------------------------------------------------------------------- cross-section checks


def _cross_checks(cfg: Config) -> None:
    ab, tu, ac, ex, sim = cfg.absorber, cfg.tuner, cfg.actuator, cfg.excitation, cfg.simulation
    dt = sim.dt
    in_range = ab.kind == "sartmd"
    if tu is not None:
        if tu.kind == "fixed" and in_range:
            assert tu.beta is not None and ab.beta_min is not None and ab.beta_max is not None
            _require(
                ab.beta_min <= tu.beta <= ab.beta_max,
                "tuner.beta",
                f"must lie in [absorber.beta_min, absorber.beta_max] = [{_num(ab.beta_min)}, {_num(ab.beta_max)}] "
                f"(got {_num(tu.beta)})",
            )
        if tu.kind == "ideal":
            _require(
                ex.kind != "record",
                "tuner.kind",
                "'ideal' needs the true excitation frequency, which is unknown for excitation.kind = 'record'",
            )
        if tu.kind == "stft" and tu.signal == "absorber_stroke":
            _require(ab.kind != "none", "tuner.signal", "'absorber_stroke' needs an absorber (absorber.kind is 'none')")
        if tu.sample_rate is not None:
            fs = tu.sample_rate
            _require(
                fs * dt <= 1.0 + _REL_TOL,
                "simulation.dt",
                f"dt = {_num(dt)} s exceeds the controller sample period 1 / tuner.sample_rate = {_num(1.0 / fs)} s "
                "(the controller samples on integrator steps)",
            )
            ratio = (1.0 / fs) / dt
            _require(
                abs(ratio - round(ratio)) <= _REL_TOL * max(1.0, ratio),
                "simulation.dt",
                f"the controller sample period 1 / tuner.sample_rate = {_num(1.0 / fs)} s is not an integer multiple "
                f"of dt = {_num(dt)} s (ratio {_num(ratio)}); sampling instants must fall on integrator steps",
            )
            if tu.window is not None:
                length = tu.window / fs
                _require(
                    length <= sim.t_end,
                    "tuner.window",
                    f"window of {tu.window} samples lasts {_num(length)} s, longer than the run "
                    f"simulation.t_end = {_num(sim.t_end)} s",
                )
    if ac is not None:
        _require(
            ac.time_constant >= dt,
            "actuator.time_constant",
            f"must be >= simulation.dt = {_num(dt)} s so the integrator resolves the lag (got {_num(ac.time_constant)})",
        )
        if ac.beta0 is not None and in_range:
            assert ab.beta_min is not None and ab.beta_max is not None
            _require(
                ab.beta_min <= ac.beta0 <= ab.beta_max,
                "actuator.beta0",
                f"must lie in [absorber.beta_min, absorber.beta_max] = [{_num(ab.beta_min)}, {_num(ab.beta_max)}] "
                f"(got {_num(ac.beta0)})",
            )
    _check_time_grid(cfg)
    _check_derived(cfg)


def _check_time_grid(cfg: Config) -> None:
    """The run ends on a step, and every forcing frequency is resolved by the step grid."""
    sim, ex = cfg.simulation, cfg.excitation
    dt, t_end = sim.dt, sim.t_end
    ratio = t_end / dt  # >= 1 and <= _MAX_STEPS (checked in _parse_simulation)
    n = round(ratio)
    _require(
        abs(ratio - n) <= _REL_TOL * ratio,
        "simulation.t_end",
        f"must be an integer multiple of simulation.dt = {_num(dt)} s (t_end / dt = {_num(ratio)}); "
        f"the run would end at t = {_num(n * dt)} s instead",
    )
    nyquist = 0.5 / dt
    reached: list[tuple[str, float, str]] = []
    if ex.kind == "harmonic":
        assert ex.frequency is not None
        reached.append(("excitation.frequency", ex.frequency, "the harmonic frequency"))
    elif ex.kind == "machine_startup":
        assert ex.ramp_rate is not None and ex.t_acc is not None and ex.f_max is not None
        f_ramp = ex.ramp_rate * min(ex.t_acc, t_end)
        reached.append(("excitation.ramp_rate", f_ramp, "the run-up reaches ramp_rate * min(t_acc, t_end) ="))
        if ex.t_acc < t_end:
            reached.append(("excitation.f_max", ex.f_max, "f_max"))
    for fld, f, what in reached:
        _require(
            f <= nyquist,
            fld,
            f"{what} {_num(f)} Hz exceeds the Nyquist frequency 1 / (2 simulation.dt) = {_num(nyquist)} Hz "
            "of the integrator's step grid (the sampled force would alias); reduce simulation.dt",
        )


def _finite(compute: Any) -> float:
    """``compute()`` as a float, inf if it overflows (Python's float ``**`` raises instead)."""
    try:
        return float(compute())
    except (OverflowError, ZeroDivisionError):
        return math.inf


def _check_derived(cfg: Config) -> None:
    """Quantities the runtime squares or divides by must be finite (else ZeroDivision/overflow/NaN)."""
    pr, ab = cfg.primary, cfg.absorber
    _require(
        math.isfinite(_finite(lambda: pr.stiffness / pr.mass)),
        "primary.stiffness",
        f"primary.stiffness / primary.mass = {_num(pr.stiffness)} / {_num(pr.mass)} overflows",
    )
    _require(
        math.isfinite(_finite(lambda: pr.c)),
        "primary.damping_ratio",
        "the damping coefficient 2 zeta sqrt(K M) is not finite (K M overflows); give primary.damping",
    )
    if ab.kind == "none":
        return
    if ab.kind == "sartmd":
        assert ab.r1 is not None and ab.m2 is not None and ab.gear_ratio is not None
        assert ab.beta_min is not None and ab.beta_max is not None
        rg2 = _finite(lambda: ab.m2 * ab.gear_ratio**2)
        _require(math.isfinite(rg2), "absorber.gear_ratio", f"m2 r_g**2 overflows (r_g = {_num(ab.gear_ratio)})")
        _require(
            math.isfinite(_finite(lambda: rg2 / ab.r1**2)),
            "absorber.r1",
            f"m2 r_g**2 / r1**2 is not a finite number (r1 = {_num(ab.r1)} m)",
        )
    m_lo = _finite(lambda: ab.mean_mass_eff(ab.beta_min if ab.kind == "sartmd" else 0.0))
    m_hi = _finite(lambda: ab.mean_mass_eff(ab.beta_max if ab.kind == "sartmd" else 0.0))
    what = "the effective mass Mbar(beta_max)" if ab.kind == "sartmd" else "absorber.mass"
    _require(math.isfinite(m_hi), "absorber.gear_ratio" if ab.kind == "sartmd" else "absorber.mass",
             f"{what} overflows")
    assert ab.stiffness is not None
    _require(
        math.isfinite(_finite(lambda: ab.stiffness / m_lo)),
        "absorber.stiffness",
        f"absorber.stiffness / effective mass = {_num(ab.stiffness)} / {_num(m_lo)} overflows",
    )
    _require(
        math.isfinite(_finite(lambda: ab.c)),
        "absorber.damping_ratio",
        "the damping coefficient 2 zeta sqrt(k Mbar_ref) is not finite; give absorber.damping",
    )
    _require(
        m_hi <= _MAX_MASS_RATIO * pr.mass,
        "absorber.mass",
        f"{what} = {_num(m_hi)} kg is more than {_MAX_MASS_RATIO:.0e} times primary.mass = {_num(pr.mass)} kg "
        "(the mass matrix's determinant would be lost to rounding)",
    )


# --------------------------------------------------------------------------- public API


def config_from_dict(d: Mapping[str, Any], base_dir: Path | None = None) -> Config:
    """Validate a nested mapping (as produced by ``tomllib``) and build a `Config`.

    Args:
        d: Mapping from section name to a mapping of keys (see the class docstrings).
        base_dir: Directory against which a relative ``excitation.file`` is resolved;
            None means the current working directory.

    Raises:
        ConfigError: For every invalid input; no other exception escapes.
    """
    try:
        return _config_from_dict(d, base_dir)
    except ConfigError:
        raise
    except Exception as exc:  # safety net: the contract is "only ConfigError"
        raise ConfigError("<internal>", f"unexpected {type(exc).__name__} while validating: {exc}") from exc


def _config_from_dict(d: Mapping[str, Any], base_dir: Path | None) -> Config:
    if not isinstance(d, Mapping):
        raise ConfigError("<config>", f"configuration must be a table/mapping (got {_describe(d)})")
    if base_dir is not None:
        if not isinstance(base_dir, (str, os.PathLike)):
            raise ConfigError("<base_dir>", f"must be a path (got {_describe(base_dir)})")
        base_dir = Path(base_dir)
    for name in d:
        if not isinstance(name, str):
            raise ConfigError("<config>", f"section names must be strings (got {_describe(name)})")
        if name not in _SECTIONS:
            hint = _did_you_mean(name, _SECTIONS, quote="[")
            if not hint:
                hint = f" (known sections: {', '.join(_SECTIONS)})"
            raise ConfigError(_key_text(name), f"unknown section [{_key_text(name)}]{hint}")
    tables: dict[str, _Section | None] = {}
    for name in _SECTIONS:
        if name not in d or d[name] is None:
            tables[name] = None
            continue
        table = d[name]
        if not isinstance(table, Mapping):
            raise ConfigError(name, f"[{name}] must be a table (got {_describe(table)})")
        _check_keys(name, table)
        tables[name] = _Section(name, table)

    def need(name: str, why: str = "") -> _Section:
        sec = tables[name]
        if sec is None:
            raise ConfigError(name, f"missing required section [{name}]{why}")
        return sec

    primary = _parse_primary(need("primary"))
    absorber = _parse_absorber(need("absorber"))
    why = " (required for absorber.kind = 'sartmd')"
    tuner_sec = need("tuner", why) if absorber.kind == "sartmd" else tables["tuner"]
    tuner = _parse_tuner(tuner_sec) if tuner_sec is not None else None
    actuator_sec = need("actuator", why) if absorber.kind == "sartmd" else tables["actuator"]
    actuator = _parse_actuator(actuator_sec) if actuator_sec is not None else None
    excitation = _parse_excitation(need("excitation"), base_dir)
    simulation = _parse_simulation(need("simulation"))
    cfg = Config(
        primary=primary,
        absorber=absorber,
        tuner=tuner,
        actuator=actuator,
        excitation=excitation,
        simulation=simulation,
    )
    _cross_checks(cfg)
    return cfg


def load_config(path: str | os.PathLike[str]) -> Config:
    """Read and validate a TOML configuration file.

    A relative ``excitation.file`` is resolved against the directory of ``path``.

    Raises:
        ConfigError: If the file cannot be read (field = the path), is not valid
            TOML (field = the path; the message keeps tomllib's line/column), or
            fails validation (field = the dotted key).
    """
    if not isinstance(path, (str, os.PathLike)):
        raise ConfigError("<file>", f"config path must be a string or path (got {_describe(path)})")
    try:
        p = Path(path)
        where = str(p)
    except (TypeError, ValueError) as exc:
        raise ConfigError("<file>", f"invalid config path {_safe_repr(path)} ({exc})") from None
    try:
        with open(p, "rb") as fh:
            doc = tomllib.load(fh)
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(where, f"invalid TOML: {exc}") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(where, f"invalid TOML: file is not UTF-8 ({exc})") from None
    except (OSError, ValueError) as exc:
        reason = exc.strerror if isinstance(exc, OSError) and exc.strerror else str(exc)
        raise ConfigError(where, f"cannot read config file: {reason}") from None
    try:
        base = Path(os.path.abspath(p)).parent
    except (OSError, ValueError):
        base = None
    return config_from_dict(doc, base_dir=base)


def _section_to_dict(obj: Any, skip: tuple[str, ...] = ()) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for f in dataclasses.fields(obj):
        if f.name in skip:
            continue
        value = getattr(obj, f.name)
        if value is None:
            continue
        if isinstance(value, tuple):
            value = list(value)
        elif isinstance(value, Path):
            value = str(value)
        out[f.name] = value
    return out


def config_to_dict(cfg: Config) -> dict[str, Any]:
    """Plain nested dict (floats, ints, strs, bools, lists) that `config_from_dict` maps back to ``cfg``.

    Fields that are None are omitted, as are values equal to what would be
    derived anyway (``m1``/``m2`` when they are the default split ``mass / 2``;
    ``nfft`` when equal to ``window``), so that overriding ``absorber.mass`` or
    ``tuner.window`` re-derives them. The record's ``samples`` are not included
    (they are reloaded from ``excitation.file``, an absolute path).
    """
    if not isinstance(cfg, Config):
        raise TypeError(f"config_to_dict expects a Config, got {type(cfg).__name__}")
    out: dict[str, Any] = {}
    ab = cfg.absorber
    skip_ab: tuple[str, ...] = ()
    if ab.kind == "sartmd" and ab.mass is not None and ab.m1 == ab.m2 == 0.5 * ab.mass:
        skip_ab = ("m1", "m2")
    tu_skip: tuple[str, ...] = ()
    if cfg.tuner is not None and cfg.tuner.nfft is not None and cfg.tuner.nfft == cfg.tuner.window:
        tu_skip = ("nfft",)
    out["primary"] = _section_to_dict(cfg.primary)
    out["absorber"] = _section_to_dict(ab, skip_ab)
    if cfg.tuner is not None:
        out["tuner"] = _section_to_dict(cfg.tuner, tu_skip)
    if cfg.actuator is not None:
        out["actuator"] = _section_to_dict(cfg.actuator)
    out["excitation"] = _section_to_dict(cfg.excitation, ("samples",))
    out["simulation"] = _section_to_dict(cfg.simulation)
    return out


def with_overrides(
    cfg: Config, overrides: Mapping[str, Any], *, base_dir: Path | None = None
) -> Config:
    """Return a re-validated copy of ``cfg`` with dotted keys replaced.

    ``overrides`` maps ``"section.key"`` to a new value (e.g.
    ``{"absorber.gear_ratio": 3.0, "tuner.seed": 7}``); the value None deletes
    the key (reverting to its default). A bare section name maps to a whole new
    table (a mapping) or None to drop the section. When ``absorber.m1`` or
    ``absorber.m2`` is overridden without ``absorber.mass``, the mass is
    re-derived as m1 + m2. A relative ``excitation.file`` is resolved against
    ``base_dir`` (default: current directory).

    Raises:
        ConfigError: If a name is not a settable field (with a did-you-mean
            hint) or the result fails validation.
    """
    if not isinstance(overrides, Mapping):
        raise ConfigError("<overrides>", f"overrides must be a mapping (got {_describe(overrides)})")
    d = config_to_dict(cfg)
    parsed: list[tuple[str, str | None, Any]] = []
    all_names = [f"{s}.{k}" for s, keys in _KEYS.items() for k in keys]
    for name, value in overrides.items():
        if not isinstance(name, str):
            raise ConfigError("<overrides>", f"override names must be strings (got {_describe(name)})")
        section, dot, key = name.partition(".")
        if section not in _SECTIONS:
            raise ConfigError(name, f"not a configuration field{_did_you_mean(name, all_names + list(_SECTIONS))}")
        if not dot:
            if value is not None and not isinstance(value, Mapping):
                raise ConfigError(name, f"a section override must be a table or None (got {_describe(value)})")
            parsed.append((section, None, value))
            continue
        if key not in _KEYS[section]:
            hint = _did_you_mean(name, all_names)
            if key in _DERIVED_FIELDS.get(section, ()):
                hint = f" (derived field, not settable){hint}"
            raise ConfigError(name, f"not a configuration field{hint}")
        parsed.append((section, key, value))
    touched = {(s, k) for s, k, _ in parsed}
    if (("absorber", "m1") in touched or ("absorber", "m2") in touched) and ("absorber", "mass") not in touched:
        d.get("absorber", {}).pop("mass", None)
    for section, key, value in parsed:
        if key is None:
            if value is None:
                d.pop(section, None)
            else:
                d[section] = dict(value)
            continue
        table = d.setdefault(section, {})
        if value is None:
            table.pop(key, None)
        else:
            table[key] = value
    return config_from_dict(d, base_dir=base_dir)


def check_time_step(cfg: Config, omega_max: float, limit: float = 2.0) -> None:
    """Hook for the integrator-stability check of ``simulation.dt``.

    The caller (who knows the equations of motion) passes, for the run ``cfg``, the
    largest modal circular frequency ``omega_max`` (rad/s) over the beta range. Raises
    `ConfigError` on ``"simulation.dt"`` if ``omega_max * dt > limit``. The
    default ``limit = 2.0`` keeps a margin below RK4's real-axis stability limit
    of 2.785 (`RK4_REAL_AXIS_LIMIT`).

    Raises:
        ValueError: If ``omega_max`` is not finite and >= 0 or ``limit`` is not > 0.
        ConfigError: If the step is too large.
    """
    omega = float(omega_max)
    lim = float(limit)
    if not (math.isfinite(omega) and omega >= 0.0):
        raise ValueError(f"omega_max must be a finite number >= 0 rad/s (got {omega_max!r})")
    if not (math.isfinite(lim) and lim > 0.0):
        raise ValueError(f"limit must be a finite number > 0 (got {limit!r})")
    dt = cfg.simulation.dt
    if omega * dt > lim:
        raise ConfigError(
            "simulation.dt",
            f"dt = {_num(dt)} s is too large for the stiffest mode omega_max = {_num(omega)} rad/s: "
            f"omega_max * dt = {_num(omega * dt)} > {_num(lim)}; need dt <= {_num(lim / omega)} s "
            f"(RK4's real-axis stability limit is omega*dt = {RK4_REAL_AXIS_LIMIT})",
        )


def paper_case_dict() -> dict[str, Any]:
    """A fresh dict describing the paper's case (primary 25 Hz, SARTMD, STFT tuner, machine start-up).

    Table 2 gives the structure, the device and the excitation. The paper does not give the tuner's
    sample rate, window, hop or band, nor the actuator's lag and rate limit: the values here are the
    toolkit's choices (a 0.128 s window updated every 10 ms; a 20 ms lag), stated as such by
    ``sartmd reproduce``, which also shows how the result depends on the window.
    """
    return {
        "primary": {"mass": 100.0, "stiffness": 2467.42e3, "damping_ratio": 0.05},
        "absorber": {
            "kind": "sartmd",
            "mass": 1.54,
            "stiffness": 123370.0,
            "damping_ratio": 0.005,
            "gear_ratio": 4.0,
            "r1": 0.1,
            "beta_min": 0.3,
            "beta_max": 0.7,
            "coupling": "inertial",
        },
        "tuner": {
            "kind": "stft",
            "signal": "excitation",
            "sample_rate": 1000.0,
            "window": 128,
            "hop": 10,
            "nfft": 256,
            "band": [5.0, 45.0],
            "interpolate": True,
        },
        "actuator": {"time_constant": 0.02, "beta_rate_max": 5.0},
        "excitation": {
            "kind": "machine_startup",
            "unbalance_mass": 0.1,
            "eccentricity": 0.2,
            "ramp_rate": 12.5,
            "f_max": 25.0,
            "t_acc": 2.0,
        },
        "simulation": {"t_end": 4.0, "dt": 2e-4},
    }
