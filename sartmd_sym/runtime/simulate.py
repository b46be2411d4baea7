"""Config → compiled run → results: the Python side of a simulation (no SymPy).

``prepare(cfg)`` turns a validated :class:`~sartmd_sym.config.Config` into the flat arrays the
compiled loop takes (a :class:`Plan`); ``simulate(cfg)`` runs it and returns a :class:`Result`.
The uncontrolled reference of a config is the same run with ``absorber.kind = "none"``.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

from sartmd_sym import generated
from sartmd_sym.config import Config, ConfigError, check_time_step
from sartmd_sym.runtime import excitation as exc
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime import stft

#: RK4's stability limit on the negative real axis, |λ| dt (the region reaches 2.83 on the
#: imaginary axis); a run whose stiffest mode exceeds it is refused before it starts.
RK4_STABILITY_LIMIT = 2.785

EXCITATION_KINDS = {"machine_startup": exc.STARTUP, "harmonic": exc.HARMONIC, "record": exc.RECORD}
TUNER_KINDS = {"fixed": core.TUNER_FIXED, "stft": core.TUNER_STFT, "ideal": core.TUNER_IDEAL}
SIGNALS = {"primary_displacement": core.SIGNAL_PRIMARY, "excitation": core.SIGNAL_EXCITATION,
           "absorber_stroke": core.SIGNAL_STROKE}


class SimulationError(RuntimeError):
    """A run that could not finish (a non-finite state), with the time and state."""


def model_name(cfg: Config) -> str:
    """The generated model the configuration ``cfg`` runs on (``"sartmd_2dof_inertial"``...)."""
    kind = cfg.absorber.kind
    if kind == "none":
        return "primary_sdof"
    if kind == "tmd":
        return "tmd_2dof"
    return f"sartmd_2dof_{cfg.absorber.coupling or 'inertial'}"


def model_params(cfg: Config, module) -> np.ndarray:
    """The parameter vector of ``cfg`` in the generated ``module``'s PARAMS order (SI units)."""
    pr, ab = cfg.primary, cfg.absorber
    values = {"M_p": pr.mass, "K_p": pr.stiffness, "C_p": pr.c}
    if ab.kind == "tmd":
        values.update(m=ab.mass, k=ab.stiffness, c=ab.c)
    elif ab.kind == "sartmd":
        values.update(M1=ab.m1, M2=ab.m2, M_case=ab.m_case or 0.0, R1=ab.r1, r_g=ab.gear_ratio,
                      K=ab.stiffness, C=ab.c)
    return np.array([float(values[name]) for name in module.PARAMS])


def effective_mass_coefficients(module, p: np.ndarray, r1: float) -> tuple[float, float]:
    """(a, b) in kg with M̄(β) = a + b β², read off the generated ``module.effective_mass`` at
    parameters ``p`` with R2 = β ``r1`` (m); the quadratic form is checked at a third point, so a
    model for which it does not hold is refused."""
    x = np.zeros(len(module.STATES))

    def mbar(beta):
        return module.effective_mass(0.0, x, np.array([0.0, beta * r1, 0.0]), p)

    a = mbar(0.0)
    b = mbar(1.0) - a
    if not math.isclose(mbar(0.5), a + 0.25 * b, rel_tol=1e-12):
        raise ValueError(f"{module.MODEL}: M̄(β) is not of the form a + b β²; the tuning law needs it")
    return a, b


def state_matrix(module, p: np.ndarray, u: np.ndarray) -> np.ndarray:
    """A (2n × 2n) of the generated ``module`` at parameters ``p`` and inputs ``u`` (P = 0,
    Ṙ2 = 0, so the equations are linear in the state x).

    Column j is ``rhs`` at the unit state e_j: the equations are linear in the state at fixed
    radius, and ``sartmd_sym.runtime.linear.state_space`` checks that they are.
    """
    eye = np.eye(len(module.STATES))
    return np.column_stack([module.rhs(0.0, np.ascontiguousarray(col), u, p) for col in eye])


def stiffest_mode(module, p: np.ndarray, radii) -> float:
    """Largest |λ| (rad/s) of the generated ``module``'s state matrix at parameters ``p``, over
    the flywheel ``radii`` R2 (m) given, with Ṙ2 = 0."""
    worst = 0.0
    for r2 in radii:
        A = state_matrix(module, p, np.array([0.0, r2, 0.0])[: len(module.INPUTS)])
        worst = max(worst, float(np.max(np.abs(np.linalg.eigvals(A)))))
    return worst


@dataclass(frozen=True)
class Plan:
    """Everything the compiled loop needs for one run (see ``integrator.simulate_core``).

    Attributes
    ----------
    model : str
        Generated model name.
    x0 : ndarray, float64[2n]
        Initial state (m, m/s).
    p : ndarray, float64[n_p]
        Model parameters (SI, module PARAMS order).
    cp : ndarray, float64[CP_SIZE]
        Control parameters.
    e : ndarray, float64[9]
        Excitation parameters.
    rec : ndarray
        Excitation record samples (N).
    win : ndarray
        STFT window (empty unless the tuner is stft).
    noise : ndarray
        Off-tuning draws, off_tune × U(−1, 1), one per tuner update.
    n_steps, stride : int
        Integrator steps, and steps between history rows.
    """

    model: str
    x0: np.ndarray
    p: np.ndarray
    cp: np.ndarray
    e: np.ndarray
    rec: np.ndarray
    win: np.ndarray
    noise: np.ndarray
    n_steps: int
    stride: int


def prepare(cfg: Config, stride: int = 1) -> Plan:
    """Validate what needs the equations (the time step) and build the run's arrays.

    Parameters
    ----------
    cfg : Config
        A validated configuration.
    stride : int
        Integrator steps between recorded history rows (>= 1).

    Raises
    ------
    ConfigError
        ``simulation.dt`` beyond RK4's stability limit for the design's stiffest mode, or a
        tuner band without a DFT bin.
    """
    name = model_name(cfg)
    module = getattr(generated, name)
    p = model_params(cfg, module)
    sim, ab = cfg.simulation, cfg.absorber
    n_steps = int(round(sim.t_end / sim.dt))
    cp = np.zeros(core.CP_SIZE)
    cp[core.CP_MODEL] = generated.MODEL_IDS[name]
    cp[core.CP_N] = len(module.STATES) // 2
    cp[core.CP_DT] = sim.dt
    cp[core.CP_NSTEPS] = n_steps
    cp[core.CP_STRIDE] = stride
    cp[core.CP_SAMPLE_EVERY] = 1
    cp[core.CP_HOP] = 1
    cp[core.CP_BETA0] = 0.0
    ex = cfg.excitation
    kind = EXCITATION_KINDS[ex.kind]
    e = exc.pack_excitation(
        kind, unbalance_mass=ex.unbalance_mass or 0.0, eccentricity=ex.eccentricity or 0.0,
        ramp_rate=ex.ramp_rate or 0.0, f_max=ex.f_max or 0.0, t_acc=ex.t_acc or 0.0,
        tangential=bool(ex.tangential), amplitude=ex.amplitude or 0.0,
        frequency=ex.frequency or 0.0, record_sample_rate=ex.sample_rate or 0.0)
    cp[core.CP_EXC] = kind
    win = np.zeros(0)
    noise = np.zeros(0)
    radii = [0.0]
    if ab.kind == "sartmd":
        a, b = effective_mass_coefficients(module, p, ab.r1)
        tuner, act = cfg.tuner, cfg.actuator
        cp[core.CP_HAS_BETA] = 1.0
        cp[core.CP_R1] = ab.r1
        cp[core.CP_MBAR_A], cp[core.CP_MBAR_B] = a, b
        cp[core.CP_K], cp[core.CP_C] = ab.stiffness, ab.c
        cp[core.CP_BETA_LO], cp[core.CP_BETA_HI] = ab.beta_min, ab.beta_max
        cp[core.CP_TAU] = act.time_constant
        cp[core.CP_RATE] = act.beta_rate_max if math.isfinite(act.beta_rate_max) else 1e300
        cp[core.CP_TUNER] = TUNER_KINDS[tuner.kind]
        cp[core.CP_SAMPLE_EVERY] = cfg.steps_per_sample or 1
        if tuner.kind == "fixed":
            cp[core.CP_BETA_FIXED] = tuner.beta
            beta0 = tuner.beta
        elif tuner.kind == "ideal":
            f0 = exc.frequency_hz(0.0, kind, e)
            beta0 = float(core._beta_for_frequency(f0 if f0 == f0 and f0 > 0 else 0.0, cp))
        else:
            beta0 = ab.beta_max  # no estimate before the first window fills: lowest frequency
        if act.beta0 is not None:
            beta0 = act.beta0
        cp[core.CP_BETA0] = beta0
        if tuner.kind == "stft":
            window = tuner.window
            nfft = tuner.nfft or window
            win = stft.hamming(window)
            try:
                k_lo, k_hi = stft.band_bins(tuner.sample_rate, nfft, *tuner.band)
            except ValueError as err:
                raise ConfigError("tuner.band", str(err)) from None
            cp[core.CP_SIGNAL] = SIGNALS[tuner.signal]
            cp[core.CP_HOP] = tuner.hop
            cp[core.CP_NFFT], cp[core.CP_KLO], cp[core.CP_KHI] = nfft, k_lo, k_hi
            cp[core.CP_INTERP] = 1.0 if tuner.interpolate in (None, True) else 0.0
        if tuner.kind != "fixed" and tuner.off_tune:
            n_updates = n_steps // int(cp[core.CP_SAMPLE_EVERY]) + 2
            rng = np.random.default_rng(tuner.seed or 0)
            noise = tuner.off_tune * rng.uniform(-1.0, 1.0, n_updates)
        radii = [ab.beta_min * ab.r1, ab.beta_max * ab.r1]
    check_time_step(cfg, stiffest_mode(module, p, radii), RK4_STABILITY_LIMIT)

    rec = np.ascontiguousarray(ex.samples, dtype=float) if ex.samples is not None else np.zeros(0)
    x0 = np.zeros(len(module.STATES))
    return Plan(name, x0, p, cp, e, rec, win, noise, n_steps, stride)


@dataclass(frozen=True)
class Result:
    """One run's outcome.

    Attributes
    ----------
    model : str
        Generated model used.
    stats : dict[str, float]
        ``<r>_max`` and ``<r>_rms`` for r in x, x_dot, x_ddot (primary) and u, u_dot, u_ddot
        (absorber stroke), SI units (m, m/s, m/s²).
    history : dict[str, ndarray] or None
        Channels ``integrator.CHANNELS`` (units ``CHANNEL_UNITS``) when recorded.
    tuner_updates : int
        Number of tuning-law updates made.
    final_state : ndarray
        Extended state at t_end: [x (2n), β].
    """

    model: str
    stats: dict
    history: dict | None
    tuner_updates: int
    final_state: np.ndarray

    def summary(self) -> dict:
        """``{"primary": S, "absorber": S}`` in the paper's units (cm, cm/s, cm/s²)."""
        def block(prefix):
            names = (("x", prefix), ("v", prefix + "_dot"), ("a", prefix + "_ddot"))
            out = {}
            for short, key in names:
                unit = {"x": "cm", "v": "cm_s", "a": "cm_s2"}[short]
                out[f"{short}_max_{unit}"] = 100.0 * self.stats[f"{key}_max"]
                out[f"{short}_rms_{unit}"] = 100.0 * self.stats[f"{key}_rms"]
            return out

        return {"primary": block("x"), "absorber": block("u")}


def run_plan(plan: Plan, record: bool = True) -> Result:
    """Run a prepared ``plan`` in compiled code; ``record`` keeps histories (every
    ``plan.stride`` steps).

    Raises
    ------
    SimulationError
        The state became non-finite (the message gives the time and the state).
    """
    rows = plan.n_steps // plan.stride + 1 if record else 0
    hist = np.full((rows, core.N_CHANNELS), np.nan)
    stats = np.zeros(core.N_STATS)
    info = np.zeros(core.N_INFO)
    if core.is_stale():  # a Numba cache compiled from older sources: rebuild before running
        core.recompile_stale()
    z = core.simulate_core(plan.x0, plan.p, plan.cp, plan.e, plan.rec, plan.win, plan.noise,
                           hist, stats, info)
    if int(info[0]) != core.SOURCE_STAMP:  # the loop itself was built from older sources
        core.recompile_stale()
        z = core.simulate_core(plan.x0, plan.p, plan.cp, plan.e, plan.rec, plan.win, plan.noise,
                               hist, stats, info)
    if info[1] >= 0:
        raise SimulationError(
            f"non-finite state at t = {info[3]:.6g} s (step {int(info[1])}): "
            f"state = {np.array2string(z, precision=4)}")
    keys = [f"{r}_max" for r in core.RESPONSES] + [f"{r}_rms" for r in core.RESPONSES]
    history = None
    if record:
        history = {name: hist[:, j].copy() for j, name in enumerate(core.CHANNELS)}
    return Result(plan.model, dict(zip(keys, map(float, stats))), history, int(info[2]), z)


def simulate(cfg: Config, record: bool = True, stride: int = 1) -> Result:
    """Simulate the configuration ``cfg``; ``record`` keeps histories every ``stride`` steps.

    Raises ``ConfigError`` (a time step beyond the stability limit) and ``SimulationError``
    (a non-finite state), as :func:`prepare` and :func:`run_plan`.
    """
    return run_plan(prepare(cfg, stride), record)


def uncontrolled(cfg: Config) -> Config:
    """The same run as ``cfg`` without the absorber (the reference of the PIs)."""
    return dataclasses.replace(cfg, absorber=type(cfg.absorber)(kind="none"), tuner=None,
                               actuator=None)


PI_KEYS = ("d_max", "v_max", "a_max", "d_rms", "v_rms", "a_rms")


def performance_indices(controlled: Result, reference: Result) -> dict:
    """Eqs 34-39: max and RMS of the primary's x, ẋ, ẍ in the ``controlled`` run over those of
    the uncontrolled ``reference`` run (dimensionless).

    An index whose uncontrolled response is exactly zero (no excitation) is undefined: NaN.
    """
    pairs = zip(PI_KEYS, ("x_max", "x_dot_max", "x_ddot_max", "x_rms", "x_dot_rms", "x_ddot_rms"))
    return {k: controlled.stats[s] / reference.stats[s] if reference.stats[s] != 0.0 else math.nan
            for k, s in pairs}
