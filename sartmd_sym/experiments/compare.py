"""Every device at the same physical mass on the configured structure and excitation.

Each device is built at the physical mass M (``--mass``, default the configured absorber's
``absorber.mass``) from a template (below), passive ones at their H∞ or H2 optimum from
`sartmd_sym.experiments.optimize`, semi-active ones with the configured tuner (the ideal tuner if
the configuration has none) and their damping ratio at the passive optimum for their own μ. The
optimum is the one the excitation suggests (`passive_objective`): under a ground motion the
optimisation's input is the ground's acceleration (``excitation = "base"``), else a force on the
host; a record or a random process (Kanai–Tajimi) is broadband, so H2, a single or swept
frequency H∞ (``objective`` overrides the choice of norm). Each
is simulated on the configured excitation; the row holds its performance indices against the
uncontrolled run and its peak stroke. A device that cannot be built for the case is a row with
its reason, never silently dropped.

Templates (stated in each row's ``note``):

- ``tmd``: mass M;
- ``tmdi``: mass M and inertance b = M (an inertance ratio of 1), inerter to the ground;
- ``vs_tmd``: mass M, stiffness range [M (ω_lo)², M (ω_hi)²] spanning the configured tuner band
  (the excitation's frequency ÷/× 1.5 when there is none), the configured actuator's time
  constant and no rate limit (a configured rate limit is in another device's unit);
- ``pendulum``: bob mass M, length range [g/ω_hi², g/ω_lo²] spanning the same band (the
  length ω = √(g/L) needs), nominal length at the band's geometric middle, the configured
  tuner, the actuator's time constant only;
- ``sartmd``: the configured SARTMD with its total mass set to M (a SARTMD needs a design,
  ``sartmd design``, so it is compared only when the configuration holds one).

Buildability (`buildable`), checked before a device is run; a device that fails it is a row with
``status = "not built"`` and the reason:

- the pendulum is modelled as a point mass on a massless arm; a real bob of mass m is at least a
  steel sphere of radius r = (3 m / (4 π ρ))^(1/3), ρ = `STEEL_DENSITY`, whose own rotational
  inertia (2/5) m r² adds (2/5)(r/L)² to m L². The model (and the tuning law ω = √(g/L)) holds
  to `POINT_MASS_ERROR` = 0.4 % only for L ≥ 10 r: a pendulum whose shortest needed length
  g/ω_hi² is below `MIN_LENGTH_PER_RADIUS` × r is not built (at 25 Hz, L = g/ω² ≈ 0.4 mm);
- every device: the values its template needs are finite and positive (else the reason is the
  configuration error naming the field), and its run finishes.

The stroke is reported in the device's own coordinate, ``stroke_max`` with ``stroke_unit``: a
length in m (the table prints cm), the pendulum's angle in rad.
"""

from __future__ import annotations

import math

from sartmd_sym.config import Config, ConfigError, DeviceConfig, actuator_for, config_to_dict, config_from_dict
from sartmd_sym.experiments import optimize as opt
from sartmd_sym.runtime.simulate import (SimulationError, coordinate_unit, performance_indices, prepare,
                                         simulate, uncontrolled)

__all__ = ["compare", "designs", "format_table", "buildable", "passive_objective", "STEEL_DENSITY",
           "MIN_LENGTH_PER_RADIUS"]

#: Density of the densest common bob material, steel (kg/m³): the smallest bob of a given mass.
STEEL_DENSITY = 7850.0
#: Shortest arm per bob radius for the point-mass pendulum model (-): (2/5)(1/10)² = 0.4 % inertia error.
MIN_LENGTH_PER_RADIUS = 10.0
POINT_MASS_ERROR = 0.4 * MIN_LENGTH_PER_RADIUS**-2
#: Standard gravity (m/s²), the pendulum's ``gravity`` default.
_G = 9.80665


def buildable(absorber: dict) -> tuple[bool, str]:
    """Whether the device ``absorber`` (an ``[absorber]`` table) can be built as modelled, and why
    not (the rule: the module docstring). Devices without a geometric rule are buildable."""
    if absorber.get("kind") == "pendulum":
        m, l_min = float(absorber["mass"]), float(absorber["length_min"])
        r = (3.0 * m / (4.0 * math.pi * STEEL_DENSITY)) ** (1.0 / 3.0)
        if l_min < MIN_LENGTH_PER_RADIUS * r:
            g = float(absorber.get("gravity", _G))
            f_hi = math.sqrt(g / l_min) / (2 * math.pi)
            return False, (f"pendulum: tuning to {f_hi:.3g} Hz needs L = g/omega^2 = {1e3 * l_min:.3g} mm, "
                           f"shorter than {MIN_LENGTH_PER_RADIUS:g} x the radius {1e3 * r:.3g} mm of a steel bob "
                           f"of {m:g} kg (a point-mass pendulum needs L >= {1e3 * MIN_LENGTH_PER_RADIUS * r:.3g} mm, "
                           f"i.e. f <= {math.sqrt(g / (MIN_LENGTH_PER_RADIUS * r)) / (2 * math.pi):.3g} Hz)")
    return True, ""


def passive_objective(cfg: Config, objective: str | None = None) -> tuple[str, str]:
    """(objective, excitation) of the passive optima for ``cfg``'s excitation: ``"base"`` for a
    ground motion, else ``"force"``; ``objective`` if given, else ``"h2"`` for a broadband
    excitation (a record, Kanai–Tajimi) and ``"hinf"`` otherwise."""
    from sartmd_sym.schema import ExcitationKind

    kind = ExcitationKind.from_toml(cfg.excitation.kind)
    if objective is None:
        objective = "h2" if kind.is_broadband else "hinf"
    return objective, ("base" if kind.is_base else "force")


def _band_hz(cfg: Config) -> tuple[float, float]:
    tu = cfg.tuner
    if tu is not None and getattr(tu, "band", None):
        lo, hi = tu.band
        if lo > 0:
            return float(lo), float(hi)
    ex = cfg.excitation
    f = getattr(ex, "frequency", None) or getattr(ex, "f_max", None) or math.sqrt(
        cfg.primary.stiffness / cfg.primary.mass) / (2 * math.pi)
    return f / 1.5, f * 1.5


def _templates(cfg: Config, mass: float) -> dict:
    base = config_to_dict(cfg)
    lo, hi = _band_hz(cfg)
    tuner = base.get("tuner") or {"kind": "ideal"}
    actuator = base.get("actuator") or {"time_constant": 0.01}
    # a rate limit and an initial value are in the configured device's tunable unit: another
    # device keeps the follower only (its time constant or bandwidth, no rate limit), as a
    # second-order follower where the device's equations of motion see the tunable's
    # acceleration (the pendulum: config.actuator_for)
    other_actuator = {kind: actuator_for(kind, actuator) for kind in ("vs_tmd", "pendulum")}
    if tuner.get("kind") == "fixed":
        tuner = {"kind": "ideal"}
    w = lambda f: (2 * math.pi * f) ** 2  # noqa: E731
    out = {
        "tmd": ({"kind": "tmd", "mass": mass, "stiffness": mass * w(lo), "damping_ratio": 0.1}, None,
                "mass M, passive at its optimum"),
        "tmdi": ({"kind": "tmdi", "mass": mass, "inertance": mass, "reference": "ground",
                  "stiffness": mass * w(lo), "damping_ratio": 0.1}, None,
                 "mass M, inertance b = M to the ground, passive at its optimum"),
        "vs_tmd": ({"kind": "vs_tmd", "mass": mass, "stiffness_min": mass * w(lo),
                    "stiffness_max": mass * w(hi), "damping_ratio": 0.1}, (tuner, other_actuator["vs_tmd"]),
                   f"mass M, k_v in [M (2 pi {lo:.3g} Hz)^2, M (2 pi {hi:.3g} Hz)^2], tuner {tuner['kind']}, "
                   "actuator time constant only (no rate limit)"),
    }
    g = _G
    out["pendulum"] = ({"kind": "pendulum", "mass": mass, "length_min": g / w(hi), "length_max": g / w(lo),
                        "length": g / w(math.sqrt(lo * hi)), "damping_ratio": 0.1}, (tuner, other_actuator["pendulum"]),
                       f"bob mass M, L in [g/(2 pi {hi:.3g} Hz)^2, g/(2 pi {lo:.3g} Hz)^2], tuner {tuner['kind']}, "
                       "actuator follower only (no rate limit; second order: L'' drives the host)")
    if cfg.absorber.kind == "sartmd":
        ab = dict(base["absorber"])
        ab.pop("m1", None), ab.pop("m2", None)
        ab["mass"] = mass
        out["sartmd"] = (ab, (tuner, actuator), f"the configured SARTMD at total mass M, tuner {tuner['kind']}")
    return out


def designs(cfg: Config, mass: float | None = None, objective: str | None = None) -> dict:
    """Every device of the registry built at the physical mass ``mass`` (the module docstring):
    ``{kind: row}``, a row with ``status`` ("ok" with the device's run ``config`` and its
    ``note``, ``mass_ratio``, ``frequency_ratio``, ``damping_ratio``, ``semi_active``,
    ``objective``, ``excitation``; or "not built" with the ``reason``). ``objective``: None for
    the one the excitation suggests (`passive_objective`). Nothing is simulated but the time-step
    check."""
    from sartmd_sym.generated import registry

    if mass is None:
        if not isinstance(cfg.absorber, DeviceConfig) or cfg.absorber.values.get("mass") is None:
            raise ConfigError("--mass", "give --mass (the configuration has no absorber.mass)")
        mass = float(cfg.absorber.values["mass"])
    if not (math.isfinite(mass) and mass > 0):
        raise ConfigError("--mass", f"must be > 0 kg (got {mass!r})")
    objective, excitation = passive_objective(cfg, objective)
    base = config_to_dict(cfg)
    templates = _templates(cfg, mass)
    out = {}
    for kind in registry.DEVICES:
        row = {"device": kind, "mass": mass}
        if kind not in templates:
            out[kind] = {**row, "status": "not built", "reason": f"{kind}: no template at this mass "
                         "(a SARTMD needs a design: give a configuration with one)"}
            continue
        ab, semi, note = templates[kind]
        ok, why = buildable(ab)
        if not ok:
            out[kind] = {**row, "status": "not built", "reason": why}
            continue
        d = {**base, "absorber": ab}
        d.pop("tuner", None), d.pop("actuator", None)
        try:
            passive = config_from_dict({**d, "tuner": {"kind": "fixed", "value": _mid(ab, registry.DEVICES[kind])},
                                        "actuator": actuator_for(kind, {"time_constant": 0.01})}
                                       if registry.DEVICES[kind].tunable else d)
            best = opt.optimize(passive, objective, excitation)
            if semi is None:
                run_cfg, _ = opt.realize(passive, best.frequency_ratio, best.damping_ratio)
            else:
                ab = {**ab, "damping_ratio": best.damping_ratio}
                run_cfg = config_from_dict({**d, "absorber": ab, "tuner": semi[0], "actuator": semi[1]})
            prepare(run_cfg)  # the time-step check
        except (ConfigError, ValueError) as err:
            out[kind] = {**row, "status": "not built", "reason": " ".join(str(err).split())}
            continue
        out[kind] = {**row, "status": "ok", "config": run_cfg, "note": note, "mass_ratio": best.mass_ratio,
                     "frequency_ratio": best.frequency_ratio, "damping_ratio": best.damping_ratio,
                     "semi_active": semi is not None, "objective": objective, "excitation": excitation}
    return out


def compare(cfg: Config, mass: float | None = None, objective: str | None = None) -> list[dict]:
    """One row per device of the registry (see the module docstring), each built by `designs`
    and simulated on the configured excitation (JSON-ready: no ``config``)."""
    from sartmd_sym.generated import registry

    built = designs(cfg, mass, objective)
    ref = simulate(uncontrolled(cfg), record=False)
    rows = []
    for kind, row in built.items():
        row = dict(row)
        run_cfg = row.pop("config", None)
        if row["status"] == "ok":
            try:
                res = simulate(run_cfg, record=False)
            except SimulationError as err:
                rows.append({"device": kind, "mass": row["mass"], "status": "not built",
                             "reason": " ".join(str(err).split())})
                continue
            info = registry.MODELS[res.model]
            row.update(pi=performance_indices(res, ref), stroke_max=res.stats.get(f"{info['COORDS'][info['STROKE']]}_max"),
                       stroke_unit=coordinate_unit(res.model, info["STROKE"]))
        rows.append(row)
    return rows


def _mid(ab: dict, spec) -> float:
    lo, hi = spec.tunable.range_keys
    return 0.5 * (ab[lo] + ab[hi])


def format_table(rows: list[dict]) -> str:
    """The rows as a plain-text table (PIs of eqs 34-39, stroke in cm, or rad for an angle)."""
    keys = ("d_max", "d_rms", "a_max", "a_rms")
    head = f"{'device':<8} {'mu':>7} {'f':>7} {'zeta':>7} " + " ".join(f"{k:>7}" for k in keys) + f" {'stroke':>13}"
    lines = [head]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"{r['device']:<8} not built: {r['reason']}")
            continue
        pis = " ".join(f"{r['pi'].get(k, math.nan):7.3f}" for k in keys)
        stroke = (f"{100 * r['stroke_max']:9.4f} cm " if r["stroke_unit"] == "m"
                  else f"{r['stroke_max']:9.4f} {r['stroke_unit']}")
        lines.append(f"{r['device']:<8} {r['mass_ratio']:7.4f} {r['frequency_ratio']:7.4f} "
                     f"{r['damping_ratio']:7.4f} {pis} {stroke}")
    return "\n".join(lines)
