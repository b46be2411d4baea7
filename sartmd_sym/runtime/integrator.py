"""The compiled simulation loop: RK4 over a generated right-hand side, tuner and actuator in it.

Why classical RK4 at a fixed step: the tuner is a sampled-data controller whose command changes
only at sample instants, and the integrator's steps are aligned with those instants, so every
discontinuity falls on a step boundary and RK4 keeps its fourth order; a fixed step also makes
batch runs cost the same per row and gives bit-identical results for the same inputs. Step
adaptivity buys nothing here (the excitation is smooth and the response near-harmonic) and an
implicit method is unnecessary at the stiffness of these models (ω_max·dt ≪ 2.78 is checked
before a run starts).

State passed explicitly. The extended state is ``z = [x (2n), β]``: the radius ratio β is an ODE
state of the actuator

    β̇ = clip((β_cmd − β)/τ, −β̇_max, β̇_max),   R2 = β R1,   Ṙ2 = β̇ R1,

so β̇ entering the equations of motion is always consistent with β. β_cmd is held (zero-order
hold) between tuner updates and lies in [β_min, β_max], so β stays inside the range.

Dimensions: n coordinates, 2n states, N = n_steps steps, H history rows, C = N_CHANNELS.
"""

from __future__ import annotations

import hashlib
import math
import sys
from pathlib import Path

import numpy as np
from numba import literally, njit

from sartmd_sym import generated
from sartmd_sym.runtime import excitation as exc
from sartmd_sym.runtime import stft

# --- layout of the control-parameter vector ``cp`` (float64) -------------------------------------
CP_MODEL, CP_N, CP_DT, CP_NSTEPS, CP_STRIDE = 0, 1, 2, 3, 4
CP_HAS_BETA, CP_R1, CP_MBAR_A, CP_MBAR_B, CP_K, CP_C = 5, 6, 7, 8, 9, 10
CP_BETA_LO, CP_BETA_HI, CP_BETA0, CP_TAU, CP_RATE = 11, 12, 13, 14, 15
CP_TUNER, CP_BETA_FIXED, CP_SIGNAL, CP_SAMPLE_EVERY, CP_HOP = 16, 17, 18, 19, 20
CP_NFFT, CP_KLO, CP_KHI, CP_INTERP, CP_EXC = 21, 22, 23, 24, 25
CP_SIZE = 26

TUNER_FIXED, TUNER_STFT, TUNER_IDEAL = 0, 1, 2
SIGNAL_PRIMARY, SIGNAL_EXCITATION, SIGNAL_STROKE = 0, 1, 2

# --- history channels ----------------------------------------------------------------------------
CHANNELS = ("t", "x", "x_dot", "x_ddot", "u", "u_dot", "u_ddot", "beta", "f_d", "omega_p",
            "Mbar", "Cbar", "P")
CHANNEL_UNITS = ("s", "m", "m/s", "m/s^2", "m", "m/s", "m/s^2", "-", "Hz", "rad/s", "kg",
                 "N*s/m", "N")
N_CHANNELS = len(CHANNELS)
#: stats: max |.| of the 6 responses then their RMS; responses = x, ẋ, ẍ, u, u̇, ü
RESPONSES = ("x", "x_dot", "x_ddot", "u", "u_dot", "u_ddot")
N_STATS = 12
#: info: [stamp, blow-up step (-1 if none), tuner updates, time of blow-up]
N_INFO = 4


def _source_stamp() -> int:
    """48-bit digest of every source the compiled loop is built from (exact in a float64).

    Numba invalidates a cached function only when its own file changes, not when a callee's
    does; the loop therefore reports this digest, frozen into it at compile time, and a caller
    that sees another value recompiles (:func:`recompile_stale`).
    """
    digest = hashlib.sha256(str(generated.STAMP).encode())
    for module in (sys.modules[__name__], exc, stft):
        digest.update(Path(module.__file__).read_bytes())
    return int(digest.hexdigest()[:12], 16)


SOURCE_STAMP = _source_stamp()


@njit(cache=True)
def compiled_stamp():
    """The SOURCE_STAMP the cached code of this module was compiled with."""
    return SOURCE_STAMP


def is_stale() -> bool:
    """True when the Numba cache of this module predates its sources (check before running)."""
    return compiled_stamp() != SOURCE_STAMP


#: The models the runtime integrates (their ids are compile-time constants of the loop).
ID_PRIMARY = generated.MODEL_IDS["primary_sdof"]
ID_TMD = generated.MODEL_IDS["tmd_2dof"]
ID_RACK = generated.MODEL_IDS["sartmd_2dof_rack_on_primary"]
ID_INERTIAL = generated.MODEL_IDS["sartmd_2dof_inertial"]


@njit(cache=True, inline="always")
def _deriv(model_id, t, z, force, bcmd, p, cp, u, dz):
    """dz/dt of the extended state for the external force ``force`` (N) at time ``t``.

    Fills the inputs ``u`` = (P, R2, Ṙ2) as a side output. The generated right-hand side reads
    the first 2n entries of ``z`` and writes the first 2n of ``dz``.
    """
    n2 = 2 * int(cp[CP_N])
    beta = z[n2]
    bdot = 0.0
    if cp[CP_HAS_BETA] > 0.0:
        bdot = (bcmd - beta) / cp[CP_TAU]
        rate = cp[CP_RATE]
        if bdot > rate:
            bdot = rate
        elif bdot < -rate:
            bdot = -rate
    u[0] = force
    u[1] = beta * cp[CP_R1]
    u[2] = bdot * cp[CP_R1]
    generated.rhs_out(model_id, t, z, u, p, dz)
    dz[n2] = bdot


@njit(cache=True)
def _beta_for_frequency(f_hz, cp):
    """The tuning law (eqs 31-32, general form): β with K/M̄(β) = ω_p², M̄ clipped to the range."""
    omega = 2.0 * math.pi * f_hz
    a, b = cp[CP_MBAR_A], cp[CP_MBAR_B]
    lo, hi = cp[CP_BETA_LO], cp[CP_BETA_HI]
    mbar = cp[CP_K] / (omega * omega) if omega > 0.0 else math.inf
    m_lo, m_hi = a + b * lo * lo, a + b * hi * hi
    if mbar < m_lo:
        mbar = m_lo
    elif mbar > m_hi:
        mbar = m_hi
    beta = math.sqrt((mbar - a) / b)
    return min(max(beta, lo), hi)  # guard rounding at the ends


@njit(cache=True)
def simulate_core(x0, p, cp, e, rec, win, noise, hist, stats, info):
    """Run one simulation; write histories, running statistics and run information.

    The model, ``cp[CP_MODEL]``, is dispatched once here to a loop specialized for it (its id
    is a compile-time literal there, so the generated right-hand side is called directly).

    Parameters
    ----------
    x0 : float64[2n]      initial state (m, m/s)
    p : float64[n_p]      model parameters, in the generated module's PARAMS order
    cp : float64[CP_SIZE] control parameters (layout: the ``CP_*`` constants)
    e : float64[9]        excitation parameters (``excitation.pack_excitation``)
    rec : float64[R]      sampled excitation record (N), empty when unused
    win : float64[W]      STFT window; W is the tuner's window length (empty when unused)
    noise : float64[U]    off-tuning draws in [-1, 1], one per tuner update (off_tune folded in)
    hist : float64[H, C]  history rows every ``stride`` steps (H may be 0: no histories)
    stats : float64[12]   out: max |r| and RMS of x, ẋ, ẍ, u, u̇, ü over t = 0..t_end
    info : float64[4]     out: SOURCE_STAMP compiled in, blow-up step, tuner updates, blow-up time
    """
    mid = int(cp[CP_MODEL])
    if mid == ID_INERTIAL:
        return _simulate(ID_INERTIAL, x0, p, cp, e, rec, win, noise, hist, stats, info)
    if mid == ID_RACK:
        return _simulate(ID_RACK, x0, p, cp, e, rec, win, noise, hist, stats, info)
    if mid == ID_TMD:
        return _simulate(ID_TMD, x0, p, cp, e, rec, win, noise, hist, stats, info)
    if mid == ID_PRIMARY:
        return _simulate(ID_PRIMARY, x0, p, cp, e, rec, win, noise, hist, stats, info)
    raise ValueError("simulate_core: cp[CP_MODEL] is not a model the runtime integrates")


@njit(cache=True)
def _simulate(model_id, x0, p, cp, e, rec, win, noise, hist, stats, info):
    """The loop of :func:`simulate_core` for one model (``model_id`` a literal)."""
    model_id = literally(model_id)
    n = int(cp[CP_N])
    n2 = 2 * n
    dt = cp[CP_DT]
    n_steps = int(cp[CP_NSTEPS])
    stride = int(cp[CP_STRIDE])
    has_beta = cp[CP_HAS_BETA] > 0.0
    tuner = int(cp[CP_TUNER])
    signal = int(cp[CP_SIGNAL])
    sample_every = int(cp[CP_SAMPLE_EVERY])
    hop = int(cp[CP_HOP])
    nfft, k_lo, k_hi = int(cp[CP_NFFT]), int(cp[CP_KLO]), int(cp[CP_KHI])
    interpolate = cp[CP_INTERP] > 0.0
    exc_kind = int(cp[CP_EXC])
    fs = 1.0 / (sample_every * dt)

    m = n2 + 1
    z = np.empty(m)
    z[:n2] = x0
    z[n2] = cp[CP_BETA0]
    k1, k2, k3, k4, zt = np.empty(m), np.empty(m), np.empty(m), np.empty(m), np.empty(m)
    u = np.zeros(3)
    buf = np.zeros(max(win.shape[0], 1))
    count = 0
    n_upd = 0
    bcmd = cp[CP_BETA_FIXED] if tuner == TUNER_FIXED else cp[CP_BETA0]
    f_d = math.nan
    omega_p = math.nan
    for i in range(N_STATS):
        stats[i] = 0.0
    info[0] = SOURCE_STAMP
    info[1] = -1.0
    info[3] = math.nan
    resp = np.zeros(6)
    h_rows = hist.shape[0]

    h2 = 0.5 * dt
    f0 = exc.force(0.0, exc_kind, e, rec)  # P at the start of the step; carried between steps
    for step in range(n_steps + 1):
        t = step * dt
        # sampled-data tuner (zero-order hold between updates)
        if has_beta and tuner != TUNER_FIXED and step % sample_every == 0:
            if tuner == TUNER_STFT:
                if signal == SIGNAL_PRIMARY:
                    s = z[0]
                elif signal == SIGNAL_STROKE:
                    s = z[1] if n == 2 else z[0]
                else:
                    s = f0
                count = stft.push(buf, count, s)
                if count >= buf.shape[0] and (count - buf.shape[0]) % hop == 0:
                    f = stft.dominant_frequency(buf, count, win, fs, nfft, k_lo, k_hi, interpolate)
                    if f == f:  # not NaN
                        f_d = f
                        f_p = f * (1.0 + noise[n_upd % noise.shape[0]]) if noise.shape[0] else f
                        omega_p = 2.0 * math.pi * f_p
                        bcmd = _beta_for_frequency(f_p, cp)
                        n_upd += 1
            else:  # ideal: the true forcing frequency at every sample instant
                f = exc.frequency_hz(t, exc_kind, e)
                if f == f and f > 0.0:
                    f_d = f
                    f_p = f * (1.0 + noise[n_upd % noise.shape[0]]) if noise.shape[0] else f
                    omega_p = 2.0 * math.pi * f_p
                    bcmd = _beta_for_frequency(f_p, cp)
                    n_upd += 1

        _deriv(model_id, t, z, f0, bcmd, p, cp, u, k1)
        # statistics at t (accelerations from k1: no extra evaluation)
        finite = True
        for j in range(m):
            if not math.isfinite(z[j]) or not math.isfinite(k1[j]):
                finite = False
        if not finite:
            info[1] = step
            info[3] = t
            break
        resp[0], resp[1], resp[2] = z[0], z[n], k1[n]
        if n == 2:
            resp[3], resp[4], resp[5] = z[1], z[3], k1[3]
        for j in range(6):
            a = abs(resp[j])
            if a > stats[j]:
                stats[j] = a
            stats[6 + j] += resp[j] * resp[j]
        if step % stride == 0 and step // stride < h_rows:
            r = step // stride
            beta = z[n2]
            mbar = cp[CP_MBAR_A] + cp[CP_MBAR_B] * beta * beta
            hist[r, 0] = t
            for j in range(6):
                hist[r, 1 + j] = resp[j]
            hist[r, 7] = beta if has_beta else math.nan
            hist[r, 8] = f_d
            hist[r, 9] = omega_p
            hist[r, 10] = mbar if has_beta else math.nan
            hist[r, 11] = cp[CP_C] + 2.0 * cp[CP_MBAR_B] * beta * k1[n2] if has_beta else math.nan
            hist[r, 12] = u[0]
        if step == n_steps:
            break
        # classical RK4 (the force at t + h/2 serves two stages, the one at t + h the next step)
        fh = exc.force(t + h2, exc_kind, e, rec)
        f1 = exc.force(t + dt, exc_kind, e, rec)
        for j in range(m):
            zt[j] = z[j] + h2 * k1[j]
        _deriv(model_id, t + h2, zt, fh, bcmd, p, cp, u, k2)
        for j in range(m):
            zt[j] = z[j] + h2 * k2[j]
        _deriv(model_id, t + h2, zt, fh, bcmd, p, cp, u, k3)
        for j in range(m):
            zt[j] = z[j] + dt * k3[j]
        _deriv(model_id, t + dt, zt, f1, bcmd, p, cp, u, k4)
        f0 = f1
        for j in range(m):
            z[j] += dt / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])

    n_samples = n_steps + 1
    for j in range(6):
        stats[6 + j] = math.sqrt(stats[6 + j] / n_samples)
    info[2] = n_upd
    return z


def recompile_stale() -> None:
    """Drop Numba caches compiled against older generated code, and recompile.

    Numba invalidates a cached function only when its own source file changes, not when a callee
    does; every compiled loop therefore reports the ``SOURCE_STAMP`` it was built with, and a
    caller seeing a different stamp calls this. Callees first: the specialized loops, then the
    dispatcher, then the stamp itself (each ``recompile`` flushes that function's cache).
    """
    _simulate.recompile()
    simulate_core.recompile()
    compiled_stamp.recompile()

