"""The pendulum TMD of variable length L(t), from its energies only.

Checked against independent forms (never hard-coded results):

- the small-angle frequency √(g/L): the derived law, the linear analysis on a stiff host against
  the generalized eigenproblem of the hand-written mass and stiffness matrices, and a free decay
  simulated with the full equations;
- the power balance with L(t) moving: the actuator's work equals the energy change plus what the
  dashpots dissipate (and the force P brings), within the quadrature's bound;
- the full nonlinear equations at a large amplitude, L(t) moving, against scipy's DOP853 on the
  hand-written equations of a pendulum of variable length on a sprung host (a small-angle model
  is far off there);
- every tuner through simulate, the batch and a sweep; bad inputs one line naming the field.
"""

from __future__ import annotations

import dataclasses
import json
import math

import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

from sartmd_sym import generated
from sartmd_sym.cli import main
from sartmd_sym.config import ConfigError, config_from_dict
from sartmd_sym.runtime import linear
from sartmd_sym.runtime.simulate import input_vector, prepare, run_plan, simulate
from helpers import assert_config_error

G = 9.80665
MP, KP = 100.0, 3.0e4  # host: f_1 = 2.76 Hz
M, L0, LMIN, LMAX = 5.0, 0.033, 0.02, 0.06  # the pendulum spans 2.0 to 3.5 Hz
PEND = {"kind": "pendulum", "mass": M, "length_min": LMIN, "length_max": LMAX, "length": L0, "damping_ratio": 0.05}
BASE = {"primary": {"mass": MP, "stiffness": KP, "damping_ratio": 0.02},
        "excitation": {"kind": "harmonic", "amplitude": 20.0, "frequency": 2.75},
        "simulation": {"t_end": 2.0, "dt": 5e-4}}
ACT = {"order": 2, "bandwidth": 100.0}  # the pendulum's host feels L'': the second-order follower


def cfg_of(absorber=None, tuner=None, actuator=None, **sections):
    ab = {k: v for k, v in {**PEND, **(absorber or {})}.items() if v is not None}  # None: key left out
    d = {**BASE, "absorber": ab, "tuner": tuner or {"kind": "ideal"},
         "actuator": actuator or ACT, **sections}
    return config_from_dict(d)


# --------------------------------------------------------------------------- small-angle frequency

def test_frame_device_matrices_are_the_linearization_of_sin_theta():
    """What a frame assembles the pendulum with (and reads its stiffest mode from):
    K = diag(0, m g L), M = [[m, m L], [m L, m L²]] about θ = 0 — the slope of sin θ, not sin 1."""
    from sartmd_sym.runtime import frame as fr
    from sartmd_sym.runtime.simulate import frozen_inputs

    ell = 0.04
    plan = prepare(cfg_of({"damping": 0.0, "damping_ratio": None}, {"kind": "fixed", "value": ell},
                          {**ACT, "initial": ell}))
    mod = getattr(generated, plan.model)
    p = plan.p[: len(mod.PARAMS)].copy()
    Md, Cd, Kd, _ = fr.device_matrices(mod, p, frozen_inputs(mod, p, ell))
    th = mod.COORDS.index("theta_p")
    assert Kd[th, th] == pytest.approx(M * G * ell, rel=1e-9)
    assert Md[th, th] == pytest.approx(M * ell**2, rel=1e-14) and Cd[th, th] == 0.0  # undamped pivot



def test_tuning_law_is_the_small_angle_pendulum():
    cfg = cfg_of()
    ab = cfg.absorber
    for ell in (LMIN, L0, LMAX):
        assert ab.natural_frequency(ell) == pytest.approx(math.sqrt(G / ell), rel=1e-14)
        assert ab.effective_mass(ell) == pytest.approx(M * ell**2, rel=1e-14)  # kg·m², m L²
    law = generated.registry.LAWS["pendulum"]
    assert law["tunable_for_frequency"](7.0, dict(ab.params)) == pytest.approx(G / 49.0, rel=1e-14)
    # damping_ratio at the nominal length: c_theta = 2 zeta m L0² sqrt(g/L0) (N m s/rad)
    assert ab.c == pytest.approx(2 * 0.05 * M * L0**2 * math.sqrt(G / L0), rel=1e-14)
    assert ab.tunable_mid == L0 and linear.default_tunable(cfg) == L0


def test_linear_analysis_against_the_hand_matrices():
    """Modes of the linearized coupled model = the generalized eigenproblem of M = [[M_p + m, m L],
    [m L, m L²]], K = diag(K_p, m g L) (undamped); on a stiff host the pendulum's is √(g/L)."""
    undamped = {"primary": {"mass": MP, "stiffness": KP, "damping_ratio": 0.0}}
    cfg = cfg_of({"damping": 0.0, "damping_ratio": None}, **undamped)
    ell = 0.04
    got = sorted(md.frequency_hz for md in linear.modes(linear.state_space(cfg, ell)))
    mass = np.array([[MP + M, M * ell], [M * ell, M * ell**2]])
    stiff = np.diag([KP, M * G * ell])
    want = sorted(np.sqrt(scipy.linalg.eigh(stiff, mass, eigvals_only=True)) / (2 * math.pi))
    assert got == pytest.approx(want, rel=1e-9)
    stiff_host = cfg_of({"damping": 0.0, "damping_ratio": None},
                        primary={"mass": MP, "stiffness": 1e8, "damping_ratio": 0.0})
    low = min(md.frequency_hz for md in linear.modes(linear.state_space(stiff_host, ell)))
    assert low * 2 * math.pi == pytest.approx(math.sqrt(G / ell), rel=1e-5)


def test_linearized_pendulum_is_a_tmd_of_its_bob_and_den_hartog_holds():
    """About θ = 0 with y = L θ the pendulum on a host is exactly a TMD of mass m, stiffness
    m g/L and damping c_θ/L² (FRFs equal to 1e-9); so its H∞ optimum on an undamped primary is
    the TMD's: μ = m/M_p, f = 1/(1 + μ) (Den Hartog) to 3 significant figures, peak ≥ √(1 + 2/μ)."""
    from sartmd_sym.features import optimize as opt

    ell, c_th = 0.04, 0.03
    cfg = cfg_of({"damping": c_th, "damping_ratio": None})
    tmd = config_from_dict({**BASE, "absorber": {"kind": "tmd", "mass": M, "stiffness": M * G / ell,
                                                 "damping": c_th / ell**2}})
    freqs = np.linspace(0.5, 6.0, 400)
    got = linear.frf(linear.state_space(cfg, ell), freqs)["x"]
    want = linear.frf(linear.state_space(tmd), freqs)["x"]
    assert np.max(np.abs(got / want - 1.0)) < 1e-9
    undamped = cfg_of(primary={"mass": MP, "stiffness": KP, "damping_ratio": 0.0})
    best = opt.optimize(undamped, "hinf")
    mu = M / MP
    assert best.mass_ratio == pytest.approx(mu, rel=1e-12)
    assert f"{best.frequency_ratio:.3g}" == f"{1 / (1 + mu):.3g}"
    assert best.value >= math.sqrt(1 + 2 / mu)
    assert best.tunable_value == pytest.approx(G / (best.frequency_ratio ** 2 * KP / MP), rel=1e-12)  # L = g/ω_d²


def _free_run(cfg, theta0, stride=1):
    plan = prepare(cfg, stride)
    x0 = np.zeros_like(plan.x0)
    x0[1] = theta0
    return plan, run_plan(dataclasses.replace(plan, x0=x0))


def _period(t, y):
    """Mean period from the upward zero crossings (linear interpolation)."""
    i = np.nonzero((y[:-1] < 0) & (y[1:] >= 0))[0]
    tc = t[i] - y[i] * (t[i + 1] - t[i]) / (y[i + 1] - y[i])
    return float(np.mean(np.diff(tc)))


FREE = {"excitation": {"kind": "harmonic", "amplitude": 0.0, "frequency": 2.75},
        "primary": {"mass": MP, "stiffness": 1e8, "damping_ratio": 0.0}}


def test_free_decay_at_a_small_angle_swings_at_sqrt_g_over_l():
    cfg = cfg_of({"damping": 0.0, "damping_ratio": None}, {"kind": "fixed", "value": 0.04},
                 {**ACT, "initial": 0.04}, **FREE, simulation={"t_end": 2.0, "dt": 1e-4})
    _, res = _free_run(cfg, 1e-3)
    period = _period(res.history["t"], res.history["theta_p"])
    assert 2 * math.pi / period == pytest.approx(math.sqrt(G / 0.04), rel=1e-4)
    assert np.ptp(res.history["length"]) == 0.0


# --------------------------------------------------------------------------- nonlinear, L(t) moving

def _hand_rhs(p, l_of):
    """The hand-written equations of a point mass m on an arm of length L(t) hung from a host
    M_p on K_p, C_p, a pivot torque −c θ̇ (independent of the derivation):

        (M_p + m) ẍ + m (L̈ sin θ + 2 L̇ θ̇ cos θ + L θ̈ cos θ − L θ̇² sin θ) + C_p ẋ + K_p x = 0
        m L² θ̈ + 2 m L L̇ θ̇ + m L ẍ cos θ + m g L sin θ + c θ̇ = 0
    """
    Mp, Kp, Cp, m, g, c = p

    def rhs(t, z):
        x, th, xd, thd = z
        ell, elld, elldd = l_of(t)
        s, co = math.sin(th), math.cos(th)
        A = np.array([[Mp + m, m * ell * co], [m * ell * co, m * ell**2]])
        b = np.array([-Cp * xd - Kp * x - m * (elldd * s + 2 * elld * thd * co - ell * thd**2 * s),
                      -2 * m * ell * elld * thd - m * g * ell * s - c * thd])
        xdd, thdd = np.linalg.solve(A, b)
        return [xd, thd, xdd, thdd]

    return rhs


def _follower(w, l_cmd, l_start):
    """L(t), L̇, L̈ of the critically damped second-order follower of natural frequency ``w``
    from rest at ``l_start`` towards ``l_cmd``: L = L_cmd + (L_0 − L_cmd)(1 + ωt) e^(−ωt)."""

    def l_of(tt):
        d, e = l_start - l_cmd, math.exp(-w * tt)
        return l_cmd + d * (1 + w * tt) * e, -d * w * w * tt * e, -d * w * w * (1 - w * tt) * e

    return l_of


def test_full_sin_theta_at_a_large_amplitude_with_l_moving_matches_dop853():
    """θ0 = 1.2 rad, L from 0.06 m to 0.03 m through the second-order follower (fixed tuner:
    L(t), L̇ and L̈ in closed form, `_follower`): RK4 of the generated equations against DOP853
    (rtol 1e-11) of the hand-written ones; the small-angle model is far off."""
    w, l_cmd, l_start = 2.0 / 0.3, 0.03, 0.06
    cfg = cfg_of({"damping": 0.002, "damping_ratio": None}, {"kind": "fixed", "value": l_cmd},
                 {"order": 2, "bandwidth": w, "initial": l_start},
                 excitation={"kind": "harmonic", "amplitude": 0.0, "frequency": 2.75},
                 simulation={"t_end": 1.5, "dt": 1e-4})
    plan, res = _free_run(cfg, 1.2, stride=10)
    h = res.history
    t = h["t"]

    l_of = _follower(w, l_cmd, l_start)
    p = [MP, KP, cfg.primary.c, M, G, 0.002]
    sol = scipy.integrate.solve_ivp(_hand_rhs(p, l_of), (0, t[-1]), [0, 1.2, 0, 0], method="DOP853",
                                    t_eval=t, rtol=1e-11, atol=1e-13)
    assert np.max(np.abs(h["length"] - [l_of(tt)[0] for tt in t])) < 1e-9
    assert np.max(np.abs(h["theta_p"] - sol.y[1])) < 1e-6 * np.max(np.abs(sol.y[1]))
    assert np.max(np.abs(h["x"] - sol.y[0])) < 1e-5 * np.max(np.abs(sol.y[0]))

    def small(tt, z):  # sin θ → θ, cos θ → 1, θ̇² terms dropped: the linearized model
        x, th, xd, thd = z
        ell, elld, elldd = l_of(tt)
        A = np.array([[MP + M, M * ell], [M * ell, M * ell**2]])
        b = np.array([-p[2] * xd - KP * x - M * (elldd * th + 2 * elld * thd),
                      -2 * M * ell * elld * thd - M * G * ell * th - 0.002 * thd])
        return [xd, thd, *np.linalg.solve(A, b)]

    lin = scipy.integrate.solve_ivp(small, (0, t[-1]), [0, 1.2, 0, 0], method="DOP853", t_eval=t, rtol=1e-10)
    assert np.max(np.abs(h["theta_p"] - lin.y[1])) > 0.3  # rad: not a small-angle model


def test_power_balance_closes_with_l_moving():
    """E(t) − E(0) = ∫ (P_ext + P_diss + P_act) dt along a forced run whose L(t) moves smoothly
    over the whole range (the fixed tuner's second-order follower, `_follower`): the actuator's
    work is the energy change minus the dissipation and the force's work; with P_act left out the
    balance is far off."""
    w = 2.0 / 0.4
    cfg = cfg_of({"damping_ratio": 0.05}, {"kind": "fixed", "value": LMIN}, {"order": 2, "bandwidth": w, "initial": LMAX},
                 simulation={"t_end": 2.0, "dt": 2e-4})
    plan = prepare(cfg)
    h = run_plan(plan).history
    mod = getattr(generated, plan.model)
    p = plan.p
    X = np.column_stack([h["x"], h["theta_p"], h["x_dot"], h["theta_p_dot"]])
    t, ell, force = h["t"], h["length"], h["P"]
    l_of = _follower(w, LMIN, LMAX)
    assert np.max(np.abs(ell - [l_of(tt)[0] for tt in t])) < 1e-9
    elld = np.array([l_of(tt)[1] for tt in t])
    elldd = np.array([l_of(tt)[2] for tt in t])
    n = len(t)
    E, Pc, Pa, Fv = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    for k in range(n):
        u = input_vector(mod, P=force[k], L=ell[k], L_dot=elld[k], L_dot_dot=elldd[k])
        E[k] = mod.kinetic_energy(t[k], X[k], u, p) + mod.potential_energy(t[k], X[k], u, p)
        Pc[k] = mod.power_external(t[k], X[k], u, p) + mod.power_dissipation(t[k], X[k], u, p)
        Pa[k] = mod.power_actuator(t[k], X[k], u, p)
        Fv[k] = mod.actuator_force(t[k], X[k], u, p) * elld[k]
    dt = t[1] - t[0]
    assert np.max(np.abs(Fv - Pa)) <= 1e-9 * np.max(np.abs(Pa))  # P_act = F L̇
    assert np.max(np.abs(Pa - h["P_act"])) <= 1e-7 * np.max(np.abs(Pa))  # the loop's own budget
    cum = lambda y: np.concatenate([[0.0], np.cumsum(0.5 * dt * (y[:-1] + y[1:]))])  # noqa: E731
    work = cum(Pc + Pa)
    P = Pc + Pa
    bound = dt / 12.0 * np.sum(np.abs(P[2:] - 2 * P[1:-1] + P[:-2]))
    resid = np.max(np.abs(E - E[0] - work))
    assert np.ptp(ell) > 0.9 * (LMAX - LMIN)  # L really moves over the range
    assert resid <= bound and resid <= 1e-5 * np.max(np.abs(cum(Pa)))
    assert np.max(np.abs(E - E[0] - cum(Pc))) > 100 * max(resid, bound)


# --------------------------------------------------------------------------- L'' consistent

#: A 1000 kg / 0.8 Hz host, a 50 kg bob whose L the ideal tuner moves at 5 Hz
#: through a machine start-up (40 command steps, L over most of its range); the second-order
#: follower at the bandwidth 2/tau of the issue's tau = 0.05 s lag. The host is undamped so that
#: the momentum's rate P − K x has a continuous derivative (the quadrature below is then
#: fourth-order); the pivot's dashpot stays (internal to the horizontal momentum).
I19_MP, I19_M, I19_TAU = 1000.0, 50.0, 0.05
I19_KP = I19_MP * (2 * math.pi * 0.8) ** 2


def _i19(dt, old=False):
    """Plan and run of that case at step ``dt``; ``old``: the loop's first-order lag (τ =
    0.05 s, what the configuration now refuses for the pendulum) put into the plan by hand."""
    cfg = config_from_dict({
        "primary": {"mass": I19_MP, "stiffness": I19_KP, "damping_ratio": 0.0},
        "absorber": {"kind": "pendulum", "mass": I19_M, "length_min": 0.25, "length_max": 0.7,
                     "damping_ratio": 0.05},
        "tuner": {"kind": "ideal", "sample_rate": 5.0},
        "actuator": {"order": 2, "bandwidth": 2.0 / I19_TAU},
        "excitation": {"kind": "machine_startup", "unbalance_mass": 1.0, "eccentricity": 0.5,
                       "ramp_rate": 0.125, "f_max": 2.0, "t_acc": 16.0},
        "simulation": {"t_end": 8.0, "dt": dt}})
    plan = prepare(cfg)
    if old:
        cp = plan.cp.copy()
        cp["order"], cp["tau"] = 1, I19_TAU
        plan = dataclasses.replace(plan, cp=cp)
    return plan, run_plan(plan)


def _l_rate(h):
    """L̇ at the samples: the loop's actuator power over its force (P_act = F L̇)."""
    return h["P_act"] / h["F_act"]


def _momentum_error(plan, res):
    """max over t of |p(t) − p(0) − ∫₀ᵗ (P − K_p x − C_p ẋ) dt| (N·s) and max |p|, with the
    horizontal momentum p = (M_p + m) ẋ + m d/dt(L sin θ) of host and bob (x relative to a fixed
    ground, the bob at x + L sin θ: derivations/devices/pendulum.py). C_p = 0 here; the integral
    is the trapezoid with the end correction dt²/12 (f'(0) − f'(t)), f' = Ṗ − K_p ẋ continuous
    (fourth-order: the force's smoothness within each step, commands change on steps only)."""
    from sartmd_sym.runtime import excitation as exc

    h = res.history
    t, x, th, xd, thd, ell = h["t"], h["x"], h["theta_p"], h["x_dot"], h["theta_p_dot"], h["length"]
    assert plan.p[2] == 0.0  # C_p
    p = (I19_MP + I19_M) * xd + I19_M * (_l_rate(h) * np.sin(th) + ell * np.cos(th) * thd)
    f = h["P"] - I19_KP * x
    dt = t[1] - t[0]
    kind, eps = int(plan.cp["exc"]), 1e-6
    pdot = np.array([(exc.force(tt + eps, kind, plan.e, plan.rec) - exc.force(tt - eps, kind, plan.e, plan.rec))
                     / (2 * eps) for tt in t])
    fdot = pdot - I19_KP * xd
    impulse = np.concatenate([[0.0], np.cumsum(0.5 * dt * (f[:-1] + f[1:]))]) + dt**2 / 12 * (fdot[0] - fdot)
    return float(np.max(np.abs(p - p[0] - impulse))), float(np.max(np.abs(p)))


def test_momentum_balance_closes_to_integrator_accuracy_with_l_moving():
    """The total horizontal momentum of host and bob changes only by the impulse of the
    external force, spring and dashpot, p(t) − p(0) = ∫ (P − K_p x − C_p ẋ) dt, along a run whose
    tuner moves L 40 times. With the second-order follower the residual is RK4's: it falls as dt⁴
    (measured 2.5e-7, 1.5e-8, 9.0e-10 N·s at dt = 4, 2, 1 ms, |p| up to 15 N·s). The old
    first-order lag fed L̈ = −L̇/τ while L̇ jumped at every command: its residual is the missing
    impulses m Σ ΔL̇ sin θ, 0.29 N·s whatever dt — eight orders of magnitude above."""
    errs = {}
    for dt in (4e-3, 2e-3, 1e-3):
        plan, res = _i19(dt)
        assert res.tuner_updates == 40 and np.ptp(res.history["length"]) > 0.4  # L really moves
        errs[dt], p_max = _momentum_error(plan, res)
    assert errs[1e-3] < 1e-11 * p_max / 1e-3  # at integrator accuracy: ~1e-10 of |p| at 1 ms
    for coarse, fine in ((4e-3, 2e-3), (2e-3, 1e-3)):
        assert 12.0 < errs[coarse] / errs[fine] < 22.0  # fourth order: 2^4 = 16
    old_err, _ = _momentum_error(*_i19(1e-3, old=True))
    assert old_err > 1e6 * errs[1e-3] and old_err > 1e-3 * p_max  # the old scheme fails


def _fed_accel(plan, res):
    """The L̈ the loop fed to the equations at each sample, read back from its actuator force
    (the generated F is affine in L̈: F = F(L̈ = 0) + m L̈ at the same state and accelerations)."""
    mod = getattr(generated, plan.model)
    h = res.history
    X = np.column_stack([h["x"], h["theta_p"], h["x_dot"], h["theta_p_dot"]])
    A = np.column_stack([h["x_ddot"], h["theta_p_ddot"]])
    ell, elld = h["length"], _l_rate(h)
    out = np.empty(len(ell))
    for k in range(len(ell)):
        f0, f1 = (mod.actuator_force_at(h["t"][k], X[k], input_vector(mod, P=h["P"][k], L=ell[k], L_dot=elld[k],
                                                                       L_dot_dot=a), plan.p, A[k]) for a in (0.0, 1.0))
        out[k] = (h["F_act"][k] - f0) / (f1 - f0)
    return out


def test_fed_l_ddot_integrates_to_the_l_dot_integrated():
    """The mean of the L̈ the equations see equals (L̇(T) − L̇(0))/T. The samples hold L̈ just after
    each command (it jumps by ω² Δcmd there, finite): each step's integral takes the follower's
    own one-sided values, L̈(t_k⁻) from the previous command (read back as cmd = L + 2 (L̈/2ω + L̇)/ω)
    and L⃛ = −ω² L̇ − 2ω L̈ for the end correction, so it is fourth-order (measured difference
    4.8e-5, 2.8e-6, 1.6e-7 m/s² at dt = 4, 2, 1 ms). The old lag's fed −L̇/τ averages +1.11 m/s²
    against a true −0.029 m/s²."""
    w = 2.0 / I19_TAU
    diffs = {}
    for dt in (4e-3, 2e-3, 1e-3):
        plan, res = _i19(dt)
        h = res.history
        t, ell, elld, a = h["t"], h["length"], _l_rate(h), _fed_accel(plan, res)
        cmd = ell + 2.0 * (a / (2 * w) + elld) / w
        left = 2 * w * (0.5 * w * (cmd[:-1] - ell[1:]) - elld[1:])  # L̈(t_k⁻)
        jerk_r, jerk_l = -w * w * elld[:-1] - 2 * w * a[:-1], -w * w * elld[1:] - 2 * w * left
        integral = np.sum(0.5 * dt * (a[:-1] + left) + dt**2 / 12 * (jerk_r - jerk_l))
        diffs[dt] = abs(integral - (elld[-1] - elld[0]))
        assert np.mean(np.abs(a)) > 1.0  # m/s²: L̈ is not small
    assert diffs[1e-3] < 1e-5 and diffs[4e-3] / diffs[1e-3] > 100.0
    plan, res = _i19(1e-3, old=True)
    h = res.history
    a, elld = _fed_accel(plan, res), _l_rate(h)
    assert np.allclose(a, -elld / I19_TAU, rtol=1e-9, atol=1e-9)  # the old loop's smooth part only
    T = h["t"][-1]
    mean_fed = np.sum(0.5 * (h["t"][1] - h["t"][0]) * (a[:-1] + a[1:])) / T
    assert abs(mean_fed - (elld[-1] - elld[0]) / T) > 0.5  # m/s²: the impulses left out


def test_first_order_lag_refused_where_l_ddot_enters_the_equations(tmp_path, capsys):
    """Detected from the derivation (the generated role TUNABLE_ACCEL_IN_EOM), not by name: only
    the pendulum on its host has the tunable's acceleration in M q'' = F (the SARTMD's R̈2 is in
    its actuator force only); its first-order lag is a one-line error naming actuator.order, exit
    2 from the CLI; other devices keep order 1 (their default)."""
    flags = {name: info["TUNABLE_ACCEL_IN_EOM"] for name, info in generated.registry.MODELS.items()}
    assert [k for k, v in flags.items() if v] == ["pendulum_2dof"]
    for act in ({"time_constant": 0.02}, {"order": 1, "time_constant": 0.02}):
        with pytest.raises(ConfigError) as info:
            cfg_of(actuator=act)
        assert info.value.field == "actuator.order" and "\n" not in str(info.value)
    for act, field in (({"order": 2}, "actuator.bandwidth"), ({"order": 2, "bandwidth": 100.0, "time_constant": 0.02},
                                                             "actuator.time_constant"),
                       ({"order": 2, "bandwidth": 1e4}, "actuator.bandwidth"), ({"order": 3, "bandwidth": 1.0},
                                                                               "actuator.order")):
        with pytest.raises(ConfigError) as info:
            cfg_of(actuator=act)
        assert info.value.field == field, act
    lines = "\n".join(f"{k} = {v!r}".replace("'", '"') for k, v in PEND.items())
    (tmp_path / "old.toml").write_text(
        "[primary]\nmass = 100.0\nstiffness = 3.0e4\ndamping_ratio = 0.02\n[absorber]\n" + lines
        + '\n[tuner]\nkind = "ideal"\n[actuator]\ntime_constant = 0.02\n[excitation]\nkind = "harmonic"\n'
        "amplitude = 20.0\nfrequency = 2.75\n[simulation]\nt_end = 1.0\ndt = 5e-4\n", encoding="utf-8")
    assert main(["simulate", str(tmp_path / "old.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "actuator.order" in err and "traceback" not in err.lower()


def test_second_order_follower_limits_and_the_lane_kernel():
    """Rate, force and power limits act on the follower's velocity demand: |L̇| <= rate_max holds
    with L̇ continuous, and the lane kernel equals simulate bit for bit on a batch mixing them."""
    import pandas as pd

    from sartmd_sym.batch import simulate_batch
    from sartmd_sym.runtime import lanes

    rate = 0.05
    cfg = cfg_of(actuator={**ACT, "rate_max": rate, "initial": LMAX}, tuner={"kind": "fixed", "value": LMIN})
    h = simulate(cfg).history
    elld = h["P_act"] / h["F_act"]
    assert np.max(np.abs(elld)) <= rate * (1 + 1e-12) and np.max(np.abs(elld)) > 0.99 * rate
    dt = h["t"][1] - h["t"][0]
    assert np.max(np.abs(np.diff(elld))) <= 1.01 * 2 * ACT["bandwidth"] * rate * dt  # |ΔL̇| <= max |L̈| dt: no jump
    n = 2 * lanes.GROUP
    rows = pd.DataFrame({"actuator.bandwidth": np.linspace(40.0, 200.0, n),
                         "actuator.rate_max": np.where(np.arange(n) % 3 == 0, 0.05, np.inf),
                         "actuator.power_max": np.where(np.arange(n) % 4 == 1, 0.02, np.inf),
                         "actuator.force_max": np.where(np.arange(n) % 5 == 2, 40.0, np.inf),
                         "absorber.mass": np.linspace(4.0, 6.0, n)})
    stft = cfg_of(tuner=STFT)
    got = simulate_batch(rows, stft, kernel="lanes")
    want = simulate_batch(rows, stft, kernel="scalar")
    pd.testing.assert_frame_equal(got, want, check_exact=True)
    assert got["primary.x_max_cm"].nunique() == n
    from sartmd_sym.config import with_overrides

    for i in (0, 1, 2, 3):  # each row is its own simulate
        single = simulate(with_overrides(stft, dict(rows.iloc[i])), record=False)
        assert got["absorber.x_max_rad"].iloc[i] == single.stats["theta_p_max"]
        assert got["primary.x_max_cm"].iloc[i] == 100.0 * single.stats["x_max"]


# --------------------------------------------------------------------------- tuners, batch, sweep

STFT = {"kind": "stft", "signal": "excitation", "sample_rate": 200.0, "window": 128, "hop": 10,
        "nfft": 512}


def test_every_tuner_through_simulate():
    f = BASE["excitation"]["frequency"]
    ideal = simulate(cfg_of(), record=True)
    assert ideal.final_state[-1] == pytest.approx(G / (2 * math.pi * f) ** 2, rel=1e-9)
    assert ideal.summary()["absorber"]["x_max_rad"] > 0 and "x_max_cm" not in ideal.summary()["absorber"]
    fixed = simulate(cfg_of(tuner={"kind": "fixed", "value": 0.05}), record=False)
    assert fixed.final_state[-1] == pytest.approx(0.05, rel=1e-9)
    stft = simulate(cfg_of(tuner=STFT, simulation={"t_end": 4.0, "dt": 5e-4}), record=False)
    assert stft.final_state[-1] == pytest.approx(G / (2 * math.pi * f) ** 2, rel=0.05)
    assert stft.tuner_updates > 10


def test_batch_and_sweep_run_the_pendulum(tmp_path):
    import pandas as pd

    from sartmd_sym.batch import BatchError, result_columns, simulate_batch
    from sartmd_sym.runtime.simulate import performance_indices, uncontrolled

    base = cfg_of()
    table = simulate_batch(pd.DataFrame({"absorber.mass": [M, 2 * M]}), base)
    assert "absorber.x_max_rad" in table.columns and list(table.columns)[1:] == result_columns(base)
    single = simulate(base, record=False)
    assert table["pi.d_max"].iloc[0] == performance_indices(single, simulate(uncontrolled(base), record=False))["d_max"]
    assert table["absorber.x_max_rad"].iloc[0] == single.stats["theta_p_max"]
    for tuner in ({"kind": "fixed", "value": 0.04}, STFT):  # every tuner through the batch
        other = cfg_of(tuner=tuner)
        row = simulate_batch(pd.DataFrame({"absorber.mass": [M]}), other)
        assert row["absorber.x_max_rad"].iloc[0] == simulate(other, record=False).stats["theta_p_max"]
    with pytest.raises(BatchError, match="absorber.kind"):  # one batch, one stroke unit
        simulate_batch(pd.DataFrame({"absorber.kind": ["tmd"], "absorber.stiffness": [1e4],
                                     "absorber.length_min": [None], "absorber.length_max": [None],
                                     "absorber.length": [None]}), base)
    lines = "\n".join(f"{k} = {v!r}".replace("'", '"') for k, v in PEND.items())
    (tmp_path / "base.toml").write_text(
        "[primary]\nmass = 100.0\nstiffness = 3.0e4\ndamping_ratio = 0.02\n[absorber]\n" + lines
        + "\n[tuner]\nkind = \"ideal\"\n[actuator]\norder = 2\nbandwidth = 100.0\n[excitation]\nkind = \"harmonic\"\n"
        "amplitude = 20.0\nfrequency = 2.75\n[simulation]\nt_end = 1.0\ndt = 5e-4\n", encoding="utf-8")
    (tmp_path / "sweep.toml").write_text('base = "base.toml"\n[axes]\n"absorber.mass" = [2.0, 5.0]\n', encoding="utf-8")
    assert main(["sweep", str(tmp_path / "sweep.toml"), "--out", str(tmp_path / "out")]) == 0
    out = tmp_path / "run.json"
    assert main(["simulate", str(tmp_path / "base.toml"), "--json", str(out), "--plot", str(tmp_path / "run.png")]) == 0
    data = json.loads(out.read_text())
    assert set(data["absorber"]) == {"x_max_rad", "x_rms_rad", "v_max_rad_s", "v_rms_rad_s", "a_max_rad_s2",
                                     "a_rms_rad_s2"}  # the stroke is an angle: rad, not cm
    assert (tmp_path / "run.png").stat().st_size > 0
    from sartmd_sym.runtime.integrator import channel_names, channel_units

    units = dict(zip(channel_names("pendulum_2dof"), channel_units("pendulum_2dof")))
    assert (units["theta_p"], units["theta_p_dot"], units["length"], units["m_eff"], units["c_eff"]) == \
        ("rad", "rad/s", "m", "kg*m^2", "N*m*s/rad")
    sart = dict(zip(channel_names("sartmd_2dof_inertial"), channel_units("sartmd_2dof_inertial")))
    assert (sart["u"], sart["beta"], sart["m_eff"], sart["c_eff"]) == ("m", "-", "kg", "N*s/m")


# --------------------------------------------------------------------------- bad input

BAD = [
    ({"length_min": 0.1, "length_max": 0.05, "length": None}, "absorber.length_min", "must be <"),
    ({"length_min": 0.0}, "absorber.length_min", "> 0"),
    ({"length_max": -1.0}, "absorber.length_max", "> 0"),
    ({"length": 0.5}, "absorber.length", "must lie in"),
    ({"length": -0.03}, "absorber.length", "> 0"),
    ({"mass": 0.0}, "absorber.mass", "> 0"),
    ({"damping": -1.0}, "absorber.damping", ">= 0"),
    ({"damping_ratio": 1.0}, "absorber.damping_ratio", "1"),
    ({"damping_ratio": None}, "absorber.damping_ratio", "missing"),
    ({"gravity": 0.0}, "absorber.gravity", "> 0"),
    ({"length_min": None}, "absorber.length_min", "missing"),
    ({"stiffness": 1e4}, "absorber.stiffness", "only for"),
]


@pytest.mark.parametrize("absorber, field, text", BAD)
def test_bad_input_names_the_field(absorber, field, text):
    assert_config_error(lambda: cfg_of(absorber), field, text)


def test_bad_input_from_the_cli_exits_2(tmp_path, capsys):
    (tmp_path / "bad.toml").write_text(
        '[primary]\nmass = 100.0\nstiffness = 3.0e4\ndamping_ratio = 0.02\n[absorber]\nkind = "pendulum"\n'
        'mass = 5.0\nlength_min = 0.3\nlength_max = 0.2\ndamping = 0.1\n[tuner]\nkind = "ideal"\n'
        '[actuator]\norder = 2\nbandwidth = 100.0\n[excitation]\nkind = "harmonic"\namplitude = 1.0\nfrequency = 1.0\n'
        '[simulation]\nt_end = 1.0\ndt = 1e-3\n', encoding="utf-8")
    assert main(["simulate", str(tmp_path / "bad.toml")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "absorber.length_min" in err and "traceback" not in err.lower()
