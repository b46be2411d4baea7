"""Semi-active designs optimized on the time-domain case, through the batch path.

``optimize_time_domain(cfg, vary, ...)`` minimises a performance index of the configured run
(``pi_d_max`` = max |x| with the device over max |x| without, eqs 34-39, or any other
``pi_<k>``, k in ``simulate.PI_KEYS``) over the dotted configuration fields ``vary`` with
``scipy.optimize.differential_evolution(vectorized=True)``: each generation is one call of
`sartmd_sym.batch.simulate_batch` over the whole population (one row per design, compiled, rows
in parallel), so the tuner, the actuator's lag and limits and the full equations are in every
evaluation.

Bounds (their source is stated in the result's ``bounds_source``):

- ``bounds={"absorber.gear_ratio": (2, 6), ...}`` (CLI ``--bounds KEY=LO:HI,...``) wins;
- else [½ v, 1.5 v] around the base configuration's value v, intersected with the field's own
  declared bounds (the field table, ``config.all_fields``); a field whose base value is 0 or
  absent needs explicit bounds.

Mass budget: the device's physical mass (`physical_mass`: ``absorber.mass`` plus
``absorber.m_case`` when the device has one, kg) of every *evaluated* design is at most
``mass_budget``. A candidate over the budget, or one the configuration layer refuses (β_min ≥
β_max, a time step beyond the stability limit, ...), is not simulated: it scores ``inf`` and is
counted in ``rejected``. The base design is the first member of the initial population
(``x0``) and differential evolution keeps its best member, so the optimum is never worse than
the starting design when that design is within the bounds and the budget.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from sartmd_sym.config import Config, ConfigError, DeviceConfig, all_fields, config_to_dict, with_overrides
from sartmd_sym.features.optimize import TunedDesign
from sartmd_sym.runtime.simulate import PI_KEYS

__all__ = ["TimeDomainOptimum", "OBJECTIVES", "optimize_time_domain", "physical_mass", "default_bounds"]

OBJECTIVES = tuple(f"pi_{k}" for k in PI_KEYS)
#: Relative half-width of the default bounds around the base value (-).
DEFAULT_SPAN = 0.5


@dataclass(frozen=True)
class TimeDomainOptimum(TunedDesign):
    """The best design found (JSON: the passive optimum's keys plus the varied values).

    ``frequency_ratio`` and ``damping_ratio`` are those of the optimum at its nominal tunable
    value (ω_d/ω_1 and c/(2 M̄ ω_d), as for ``optimize``); ``evaluated_masses`` the physical mass
    (kg) of every design simulated; ``start_value`` the objective of the base design.
    """

    start_value: float
    varied: dict
    bounds: dict
    bounds_source: dict
    mass_budget: float | None
    evaluations: int
    rejected: int
    generations: int
    evaluated_masses: tuple = field(repr=False, default=())

    def as_json(self) -> dict:
        out = asdict(self)
        out["evaluated_masses"] = list(self.evaluated_masses)
        out["max_evaluated_mass"] = max(self.evaluated_masses, default=math.nan)
        return out


def physical_mass(cfg: Config) -> float:
    """The device's physical mass (kg): ``absorber.mass`` (+ ``absorber.m_case`` if it has one)."""
    ab = cfg.absorber
    if not isinstance(ab, DeviceConfig):
        return 0.0
    return float(ab.values.get("mass") or 0.0) + float(ab.values.get("m_case") or 0.0)


def _field_of(key: str):
    section, _, name = key.partition(".")
    for fld, _ in all_fields():
        if fld.section == section and (fld.name == name or name in fld.aliases):
            return fld
    raise ConfigError(key, "not a configuration field (--vary names dotted fields, e.g. absorber.gear_ratio)")


def _base_value(cfg: Config, key: str) -> float | None:
    section, _, name = key.partition(".")
    value = config_to_dict(cfg).get(section, {}).get(name)
    return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def default_bounds(cfg: Config, key: str) -> tuple[float, float]:
    """[½ v, 1.5 v] around the base value v of ``key``, within the field's declared bounds."""
    fld = _field_of(key)
    if fld.type != "float":
        raise ConfigError(key, f"only float fields can be varied (a {fld.type})")
    v = _base_value(cfg, key)
    if v is None or v == 0.0:
        raise ConfigError(key, "has no nonzero base value to take default bounds around; give --bounds")
    lo, hi = sorted((v * (1 - DEFAULT_SPAN), v * (1 + DEFAULT_SPAN)))
    if fld.lo is not None:
        lo = max(lo, fld.lo if not fld.lo_open else fld.lo + 1e-12 * max(1.0, abs(v)))
    if fld.hi is not None:
        hi = min(hi, fld.hi if not fld.hi_open else fld.hi - 1e-12 * max(1.0, abs(v)))
    return lo, hi


def optimize_time_domain(cfg: Config, vary, *, objective: str = "pi_d_max", bounds: dict | None = None,
                         mass_budget: float | None = None, maxiter: int = 20, popsize: int = 8,
                         seed: int = 0) -> TimeDomainOptimum:
    """Minimise ``objective`` over the fields ``vary`` (see the module docstring).

    Parameters
    ----------
    cfg : Config
        The time-domain case and the starting design (a device with its tuner and actuator).
    vary : sequence of str
        Dotted float fields (``"absorber.gear_ratio"``, ``"absorber.beta_min"``, ...).
    objective : str
        ``"pi_d_max"`` (default) or another ``pi_<k>`` (-).
    bounds : dict, optional
        ``{key: (lo, hi)}`` in the field's unit; missing keys get `default_bounds`.
    mass_budget : float, optional
        Largest physical mass (kg) of a design that is simulated.
    maxiter, popsize, seed : int
        ``differential_evolution``'s generations, population multiplier (popsize × len(vary)
        members) and seed.
    """
    import pandas as pd
    import scipy.optimize

    from sartmd_sym.batch import BatchError, simulate_batch
    from sartmd_sym.features.optimize import _omega1

    if objective not in OBJECTIVES:
        raise ConfigError("--objective", f"must be one of {', '.join(map(repr, OBJECTIVES))} (got {objective!r})")
    if not isinstance(cfg.absorber, DeviceConfig):
        raise ConfigError("absorber.kind", "optimize needs a device (absorber.kind is 'none')")
    vary = tuple(vary)
    if not vary:
        raise ConfigError("--vary", "name at least one field to vary")
    if len(set(vary)) != len(vary):
        raise ConfigError("--vary", f"names a field twice ({', '.join(vary)})")
    if mass_budget is not None and not (math.isfinite(mass_budget) and mass_budget > 0):
        raise ConfigError("--mass-budget", f"must be > 0 kg (got {mass_budget!r})")
    for key in (bounds or {}):
        if key not in vary:
            raise ConfigError("--bounds", f"{key} is not one of the varied fields ({', '.join(vary)})")
    box, source = [], {}
    for key in vary:
        if bounds and key in bounds:
            lo, hi = map(float, bounds[key])
            _field_of(key)
            if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
                raise ConfigError("--bounds", f"{key}: needs finite lo < hi (got {lo!r}, {hi!r})")
            source[key] = "given"
        else:
            lo, hi = default_bounds(cfg, key)
            source[key] = f"base value x [{1 - DEFAULT_SPAN:g}, {1 + DEFAULT_SPAN:g}] within the field's bounds"
        box.append((lo, hi))
    column = f"pi.{objective[3:]}"
    evaluated: list[float] = []
    counts = {"evaluations": 0, "rejected": 0}
    refusals: list[Exception] = []  # the last reason a design could not be run

    def scores(x: np.ndarray) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        x = x[:, None] if x.ndim == 1 else x  # (len(vary), S): one column per design
        n = x.shape[1]
        out = np.full(n, math.inf)
        rows, masses, idx = [], [], []
        for j in range(n):
            over = dict(zip(vary, map(float, x[:, j])))
            try:
                row_cfg = with_overrides(cfg, over)
            except ConfigError as err:
                counts["rejected"] += 1
                refusals[:] = [err]
                continue
            mass = physical_mass(row_cfg)
            if mass_budget is not None and mass > mass_budget:
                counts["rejected"] += 1
                refusals[:] = [ConfigError("--mass-budget", f"a design of {mass:.6g} kg is over the budget "
                                                            f"of {mass_budget:g} kg")]
                continue
            rows.append(over)
            masses.append(mass)
            idx.append(j)
        while rows:
            try:
                table = simulate_batch(pd.DataFrame(rows), cfg, progress=False)
            except BatchError as err:  # a row refused when prepared (the time-step check): drop it
                k = int(err.row)
                counts["rejected"] += 1
                refusals[:] = [err]
                del rows[k], masses[k], idx[k]
                continue
            vals = table[column].to_numpy(dtype=float)
            out[idx] = np.where(np.isfinite(vals), vals, math.inf)
            evaluated.extend(masses)
            counts["evaluations"] += len(rows)
            break
        return out

    x0 = np.array([_base_value(cfg, k) for k in vary], dtype=float)
    inside = all(v is not None and lo <= v <= hi for v, (lo, hi) in zip(x0, box))
    start = float(scores(x0.reshape(-1, 1))[0]) if inside else math.inf
    res = scipy.optimize.differential_evolution(
        scores, box, maxiter=maxiter, popsize=popsize, seed=seed, vectorized=True, polish=False,
        x0=x0 if inside else None, updating="deferred", tol=0.0)
    best_x = dict(zip(vary, map(float, res.x)))
    value = float(res.fun)
    if inside and start <= value:  # the start is the best seen (DE keeps it; ties by identity)
        best_x, value = dict(zip(vary, map(float, x0))), start
    if not math.isfinite(value):  # no design ran: say why rather than report an infinite optimum
        why = refusals[0] if refusals else None
        fld = getattr(why, "field", None) or "--vary"
        raise ConfigError(fld, "no design within the bounds and the mass budget could be simulated"
                               + (f" (last refusal: {why})" if why is not None else ""))
    best = with_overrides(cfg, best_x)
    ab = best.absorber
    mid = ab.tunable_mid if ab.tunable_mid is not None else 0.0
    w_d = ab.natural_frequency(mid)
    from sartmd_sym.features.optimize import inertia_ratio, resource_fields
    from sartmd_sym.runtime.linear import default_tunable

    return TimeDomainOptimum(
        device=ab.kind, objective=objective, excitation=cfg.excitation.kind,
        inertia_ratio=inertia_ratio(best), frequency_ratio=w_d / _omega1(best),
        damping_ratio=ab.c / (2.0 * ab.effective_mass(mid) * w_d), value=value,
        **resource_fields(best, default_tunable(best)), start_value=start,
        varied=best_x, bounds={k: list(b) for k, b in zip(vary, box)}, bounds_source=source,
        mass_budget=mass_budget, evaluations=counts["evaluations"], rejected=counts["rejected"],
        generations=int(res.nit), evaluated_masses=tuple(evaluated))
