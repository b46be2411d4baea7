"""Every device at the same physical mass on the configured structure and excitation.

Each device is built at the physical mass M (``--mass``, default the configured absorber's
``absorber.mass``) from a template (below), passive ones at their H∞ (or H2) optimum from
`sartmd_sym.experiments.optimize`, semi-active ones with the configured tuner (the ideal tuner if
the configuration has none) and their damping ratio at the passive optimum for their own μ. Each
is simulated on the configured excitation; the row holds its performance indices against the
uncontrolled run and its peak stroke. A device that cannot be built for the case is a row with
its reason, never silently dropped.

Templates (stated in each row's ``note``):

- ``tmd``: mass M;
- ``tmdi``: mass M and inertance b = M (an inertance ratio of 1), inerter to the ground;
- ``vs_tmd``: mass M, stiffness range [M (ω_lo)², M (ω_hi)²] spanning the configured tuner band
  (the excitation's frequency ÷/× 1.5 when there is none), the configured actuator's time
  constant and no rate limit (a configured rate limit is in another device's unit);
- ``sartmd``: the configured SARTMD with its total mass set to M (a SARTMD needs a design,
  ``sartmd design``, so it is compared only when the configuration holds one).
"""

from __future__ import annotations

import math

from sartmd_sym.config import Config, ConfigError, DeviceConfig, config_to_dict, config_from_dict
from sartmd_sym.experiments import optimize as opt
from sartmd_sym.runtime.simulate import SimulationError, performance_indices, simulate, uncontrolled

__all__ = ["compare", "format_table"]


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
    # device keeps the time constant only (no rate limit)
    other_actuator = {"time_constant": actuator["time_constant"]}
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
                    "stiffness_max": mass * w(hi), "damping_ratio": 0.1}, (tuner, other_actuator),
                   f"mass M, k_v in [M (2 pi {lo:.3g} Hz)^2, M (2 pi {hi:.3g} Hz)^2], tuner {tuner['kind']}, "
                   "actuator time constant only (no rate limit)"),
    }
    if cfg.absorber.kind == "sartmd":
        ab = dict(base["absorber"])
        ab.pop("m1", None), ab.pop("m2", None)
        ab["mass"] = mass
        out["sartmd"] = (ab, (tuner, actuator), f"the configured SARTMD at total mass M, tuner {tuner['kind']}")
    return out


def compare(cfg: Config, mass: float | None = None, objective: str = "hinf") -> list[dict]:
    """One row per device of the registry (see the module docstring)."""
    from sartmd_sym.generated import registry

    if mass is None:
        if not isinstance(cfg.absorber, DeviceConfig) or cfg.absorber.values.get("mass") is None:
            raise ConfigError("--mass", "give --mass (the configuration has no absorber.mass)")
        mass = float(cfg.absorber.values["mass"])
    if not (math.isfinite(mass) and mass > 0):
        raise ConfigError("--mass", f"must be > 0 kg (got {mass!r})")
    ref = simulate(uncontrolled(cfg), record=False)
    base = config_to_dict(cfg)
    templates = _templates(cfg, mass)
    rows = []
    for kind in registry.DEVICES:
        row = {"device": kind, "mass": mass}
        if kind not in templates:
            rows.append({**row, "status": "not built", "reason": f"{kind}: no template at this mass "
                         "(a SARTMD needs a design: give a configuration with one)"})
            continue
        ab, semi, note = templates[kind]
        d = {**base, "absorber": ab}
        d.pop("tuner", None), d.pop("actuator", None)
        try:
            passive = config_from_dict({**d, "tuner": {"kind": "fixed", "value": _mid(ab, registry.DEVICES[kind])},
                                        "actuator": {"time_constant": 0.01}} if registry.DEVICES[kind].tunable else d)
            best = opt.optimize(passive, objective)
            if semi is None:
                run_cfg, _ = opt.realize(passive, best.frequency_ratio, best.damping_ratio)
            else:
                ab = {**ab, "damping_ratio": best.damping_ratio}
                run_cfg = config_from_dict({**d, "absorber": ab, "tuner": semi[0], "actuator": semi[1]})
            res = simulate(run_cfg, record=False)
        except (ConfigError, SimulationError, ValueError) as err:
            rows.append({**row, "status": "not built", "reason": " ".join(str(err).split())})
            continue
        stroke = res.stats.get(f"{registry.MODELS[res.model]['COORDS'][registry.MODELS[res.model]['STROKE']]}_max")
        rows.append({**row, "status": "ok", "note": note, "mass_ratio": best.mass_ratio,
                     "frequency_ratio": best.frequency_ratio, "damping_ratio": best.damping_ratio,
                     "semi_active": semi is not None, "pi": performance_indices(res, ref),
                     "stroke_max_m": stroke})
    return rows


def _mid(ab: dict, spec) -> float:
    lo, hi = spec.tunable.range_keys
    return 0.5 * (ab[lo] + ab[hi])


def format_table(rows: list[dict]) -> str:
    """The rows as a plain-text table (PIs of eqs 34-39, stroke in cm)."""
    keys = ("d_max", "d_rms", "a_max", "a_rms")
    head = f"{'device':<8} {'mu':>7} {'f':>7} {'zeta':>7} " + " ".join(f"{k:>7}" for k in keys) + f" {'stroke cm':>9}"
    lines = [head]
    for r in rows:
        if r["status"] != "ok":
            lines.append(f"{r['device']:<8} not built: {r['reason']}")
            continue
        pis = " ".join(f"{r['pi'].get(k, math.nan):7.3f}" for k in keys)
        lines.append(f"{r['device']:<8} {r['mass_ratio']:7.4f} {r['frequency_ratio']:7.4f} "
                     f"{r['damping_ratio']:7.4f} {pis} {100 * r['stroke_max_m']:9.4f}")
    return "\n".join(lines)
