"""The lane kernel: designs of one model integrated side by side in SIMD lanes.

The batch's rows are taken ``GROUP`` = 4 ``LANES`` at a time (``LANES`` = the CPU's float64 SIMD
lanes: 8 with AVX-512, 4 with AVX2, 2 otherwise), a *lane group*, and one loop advances the whole
group: the
extended state, the RK4 stages, the model's inputs and parameters are structure-of-arrays
``(entry, lane)`` arrays, and every stage is a loop over the lanes whose body is the generated
right-hand side (``dispatch.rhs_out``, inlined) on lane ``l``'s column — straight-line code that
LLVM's loop vectorizer turns into packed instructions, one lane per vector element
(`vector_report` counts them in the assembly). ``numba.prange`` runs the lane groups in parallel.

Each lane keeps its own tuner (any kind of ``sartmd_sym/tuners/``, its state built once per
distinct tuner in the group, with its own off-tuning draws; when every lane of a group runs the
same tuner with the same parameters on the excitation, the group makes that one update and each
lane applies its own draw and tuning law), actuator state (lag, rate, force
and power limits) and statistics (peaks, interpolated peaks, RMS, the actuator's budget, blow-up
information). The actuator's force (the generated ``actuator_force_lanes``), its limits and
budget, and the statistics of a group whose lanes are all alive are loops over the lanes written
as selects, so they vectorize too; the interpolated (Hermite) peaks of a coordinate run only in
the steps where some lane's bound (`statistics.hermite_bound`) says its peak might raise the running
maximum — skipping the others changes no result. The tuner updates and a group with a blown-up
lane run lane by lane and call the very functions the scalar loop calls.

Equal to the scalar kernel: every lane performs the floating-point operations of
``integrator._loop`` in the same order (no fast-math, so no contraction into FMAs and no
reassociation), so the statistics and the run information are bit-identical to the scalar
kernel's; `tests/test_lanes.py` checks it on a batch mixing tuners and varied parameters. The
one difference: this kernel uses NumPy's error model, so a zero divisor gives inf/NaN (reported
as a blow-up) where the scalar loop would raise ZeroDivisionError. A lane that blows up stops
accumulating at the step its state became non-finite, as the scalar loop stops there.

Scope: batch runs without histories, every row of a call with the same model, time step, number
of steps and excitation, an external force on the SDOF host (`supports`); `batch` falls back to
the scalar kernel otherwise: ground motion (the model's ``x_g_dot_dot`` input, absolute
accelerations) and shear frames (``integrator._frame_rhs``) run one design per thread.
"""

from __future__ import annotations

import math
import re

import numba
import numpy as np
from numba import literally, njit

from sartmd_sym.constants import NO_LIMIT
from sartmd_sym.generated import dispatch
from sartmd_sym.runtime import excitation as exc
from sartmd_sym.runtime import integrator as core
from sartmd_sym.runtime import actuator, rk4, statistics, tuners
from sartmd_sym.runtime.unowned import keep_alive, view_unowned


def _float64_lanes() -> int:
    """float64 elements per SIMD register of this CPU (8 with AVX-512F, 4 with AVX, else 2)."""
    import llvmlite.binding as llvm

    features = llvm.get_host_cpu_features()
    if features.get("avx512f"):
        return 8
    if features.get("avx"):
        return 4
    return 2


#: float64 lanes of a SIMD register of this CPU
LANES = _float64_lanes()
#: designs per lane group: four registers' worth. LLVM vectorizes a lane loop of trip count L as
#: a vector body of VF x IC iterations (VF = LANES, IC its interleave factor) plus a scalar
#: remainder, so with L = LANES the vector body never ran (measured: 0.83 ms CPU per paper-case
#: simulation at 8 designs a group, 0.59 at 16, 0.49 at 32, 0.44 at 64, bit-identical results)
GROUP = 4 * LANES


def supports(CP: np.ndarray, E: np.ndarray, REC: np.ndarray, n_rec: np.ndarray, hist_rows: int) -> bool:
    """True when the lane kernel can run these packed rows (else use the scalar kernel): no
    histories, one model, one dt, one number of steps, one excitation (kind, parameters and
    record), one actuator order (the second-order follower's rate is a state: one more row of
    the extended state), a force on an SDOF host (the lanes have neither the ground's input nor
    a frame)."""
    if hist_rows or CP.shape[0] == 0:
        return False
    if (CP["floors"] != 0).any() or (CP["base"] != 0).any():
        return False  # shear frames (integrator._frame_rhs) and ground motion: the scalar loop's
    first = CP[0]
    for name in ("model", "n", "n_inputs", "force_input", "has_tunable", "tunable_input",
                 "tunable_rate_input", "tunable_accel_input", "n_steps", "exc", "order"):
        if (CP[name] != first[name]).any():
            return False
    if (CP["dt"] != first["dt"]).any():
        return False
    if (E != E[0]).any() or (n_rec != n_rec[0]).any() or (REC != REC[0]).any():
        return False
    return True


def run(model_id: int, X0, P, CP, E, REC, n_rec, n_win, NOISE, n_noise, n_stats: int):
    """Run the packed rows (as ``batch._Packed``) in lane groups; returns (STATS, INFO), one row
    per packed row. The caller checks `supports` first."""
    rows = X0.shape[0]
    groups = -(-rows // GROUP)
    padded = groups * GROUP
    take = np.minimum(np.arange(padded), rows - 1)  # the last group: repeat the last design

    def lanes(a):  # (rows, k) -> (groups, k, GROUP): a lane group's column per design
        return np.ascontiguousarray(a[take].reshape(groups, GROUP, -1).transpose(0, 2, 1))

    stats = np.zeros((groups, n_stats, GROUP))
    info = np.zeros((groups, core.N_INFO, GROUP))
    cps = np.ascontiguousarray(CP[take])
    noise = np.ascontiguousarray(NOISE[take])
    args = (lanes(X0), lanes(P), cps, np.ascontiguousarray(E[0]),
            np.ascontiguousarray(REC[0, :n_rec[0]]), np.ascontiguousarray(n_win[take]),
            noise, np.ascontiguousarray(n_noise[take]), stats, info)
    core.for_model(_groups_args, model_id, args)(model_id, args)
    out_stats = stats.transpose(0, 2, 1).reshape(padded, n_stats)[:rows]
    out_info = info.transpose(0, 2, 1).reshape(padded, core.N_INFO)[:rows]
    return np.ascontiguousarray(out_stats), np.ascontiguousarray(out_info)


@njit(cache=True, nogil=True)
def _groups_args(model_id, args):  # pragma: no cover - compiled
    model_id = literally(model_id)
    X0, P, CP, e, rec, n_win, NOISE, n_noise, STATS, INFO = args
    _groups(model_id, X0, P, CP, e, rec, n_win, NOISE, n_noise, STATS, INFO)


@njit(parallel=True, cache=True, nogil=True)
def _groups(model_id, X0, P, CP, e, rec, n_win, NOISE, n_noise, STATS, INFO):  # pragma: no cover
    """The lane groups in parallel (arrays passed one by one: see batch._rows)."""
    model_id = literally(model_id)
    G = X0.shape[2]
    for g in numba.prange(X0.shape[0]):
        _group(model_id, X0[g], P[g], CP[g * G:(g + 1) * G], e, rec,
               n_win[g * G:(g + 1) * G],
               NOISE[g * G:(g + 1) * G], n_noise[g * G:(g + 1) * G], STATS[g],
               INFO[g])


@njit(cache=True, error_model="numpy")
def _group(model_id, x0, p, cps, e, rec, n_win, noises, n_noise, stats, info):  # pragma: no cover
    """``integrator._loop`` for the ``GROUP`` designs of one group, lane ``l`` in column ``l`` of
    ``x0`` (2n, L), ``p`` (n_p, L), ``stats`` (6n, L), ``info`` (N_INFO, L); ``cps`` their control
    records (a lane's tuner reads its own: its kind's entries), ``n_win`` the lengths of their
    ``win`` arrays (unused: a tuner's window is its control entry), ``noises`` their padded off-tuning draws (``n_noise`` each)."""
    model_id = literally(model_id)
    L = x0.shape[1]  # GROUP, as a run-time trip count: LLVM's loop vectorizer takes the lane loops
    c0 = cps[0]
    n = c0.n
    n2 = 2 * n
    n3 = 3 * n
    dt = c0.dt
    n_steps = c0.n_steps
    exc_kind = c0.exc
    has_tunable = c0.has_tunable > 0
    second = has_tunable and c0.order == 2  # the second-order follower: z = [x, s, ṡ]
    m = n2 + 2 if second else n2 + 1
    ti, ri, ai, fi = c0.tunable_input, c0.tunable_rate_input, c0.tunable_accel_input, c0.force_input
    n_in = max(c0.n_inputs, 1)

    # per-lane parameters of the actuator and the tuner
    tau = np.empty(L)
    bw = np.empty(L)
    rate = np.empty(L)
    scale = np.empty(L)
    fmax = np.empty(L)
    pmax = np.empty(L)
    cmd = np.empty(L)
    limits = np.zeros(L, np.bool_)
    any_limits = False
    for l in range(L):
        cp = cps[l]
        tau[l], rate[l], scale[l] = cp.tau, cp.rate, cp.scale
        bw[l] = cp.bandwidth
        fmax[l], pmax[l] = cp.force_max, cp.power_max
        cmd[l] = tuners.initial_command(cp.tuner, cp.s_fixed, cp.s0)
        limits[l] = cp.force_max < NO_LIMIT or cp.power_max < NO_LIMIT
        any_limits = any_limits or limits[l]

    Z = np.empty((m, L))
    for j in range(n2):
        for l in range(L):
            Z[j, l] = x0[j, l]
    for l in range(L):
        Z[n2, l] = cps[l].s0
        if second:
            Z[n2 + 1, l] = 0.0  # the tunable starts at rest (integrator._loop)
    K1, K2, K3, K4, ZT = (np.empty((m, L)), np.empty((m, L)), np.empty((m, L)), np.empty((m, L)),
                          np.empty((m, L)))
    U = np.zeros((n_in, L))
    FA = np.empty(L)  # the lanes' actuator forces
    SD = np.empty(L)  # the lanes' actuator rates in a stage
    SA = np.empty(L)  # and accelerations (the second-order follower)
    PT = np.ascontiguousarray(p.T)  # each lane's parameters as a row (the scalar calls take them)
    prev = np.zeros((n3, L))
    prev2 = np.zeros((n3, L))
    alive = np.ones(L, np.bool_)
    n_alive = L
    CHK = np.zeros(L)
    peaks0 = cps[0].peaks > 0
    uniform_peaks = True
    for l in range(L):
        uniform_peaks = uniform_peaks and (cps[l].peaks > 0) == peaks0
    n_upd = np.zeros(L, np.int64)
    f_d = np.full(L, math.nan)
    # the RK4 stages pass these through ``_stage`` (inlined): views that own nothing, so each
    # copy costs a null test, not a pair of atomic reference counts (``unowned.view_unowned``);
    # ``own`` holds the arrays until the end
    own = (tau, rate, scale, fmax, pmax, cmd, limits, Z, K1, K2, K3, K4, ZT, U, FA, SD, SA, bw)
    tau, rate, scale, fmax, pmax, cmd = (view_unowned(tau), view_unowned(rate), view_unowned(scale),
                                         view_unowned(fmax), view_unowned(pmax), view_unowned(cmd))
    limits, Z, ZT, U = view_unowned(limits), view_unowned(Z), view_unowned(ZT), view_unowned(U)
    K1, K2, K3, K4 = view_unowned(K1), view_unowned(K2), view_unowned(K3), view_unowned(K4)
    FA, SD, p = view_unowned(FA), view_unowned(SD), view_unowned(p)
    SA, bw = view_unowned(SA), view_unowned(bw)

    # the tuners' states, lane by lane (each kind's ``size`` and ``init``). A kind's state
    # depends on its control entries only: built once per distinct tuner in the group
    # (``src[l]``: the lane whose state lane l copies), not once per lane
    nx = np.empty(L, np.int64)
    nk = np.empty(L, np.int64)
    for l in range(L):
        nx[l], nk[l] = tuners.size(cps[l].tuner, cps[l])
        nx[l], nk[l] = max(nx[l], 1), max(nk[l], 1)
    TX = np.zeros((L, np.max(nx)))
    TK = np.zeros((L, np.max(nk)), np.int64)
    for l in range(L):
        cp = cps[l]
        src = l
        for k in range(l):
            if tuners.same(cp.tuner, cps[k], cp):
                src = k
                break
        if src == l:
            tuners.init(cp.tuner, cp, TX[l, :nx[l]], TK[l, :nk[l]])
        else:
            TX[l, :nx[l]] = TX[src, :nx[l]]
            TK[l, :nk[l]] = TK[src, :nk[l]]
    # one update for the whole group when every lane runs the same tuner on the excitation
    tuning = False
    shared = has_tunable and tuners.updates(c0.tuner) and c0.signal_coord < 0
    for l in range(L):
        tuning = tuning or (has_tunable and tuners.updates(cps[l].tuner))
        shared = shared and tuners.same(c0.tuner, c0, cps[l])

    for j in range(stats.shape[0]):
        for l in range(L):
            stats[j, l] = 0.0
    for l in range(L):
        info[0, l] = core.SOURCE_STAMP
        info[1, l] = -1.0
        info[3, l] = math.nan
        info[4, l] = 0.0
        for j in range(core.INFO_BUDGET, info.shape[0]):
            info[j, l] = 0.0

    h2 = 0.5 * dt
    f0 = exc.force(0.0, exc_kind, e, rec)
    for step in range(n_steps + 1):
        t = step * dt
        # sampled-data tuners (as integrator._loop)
        if shared and step % c0.sample_every == 0:
            # every lane runs the same tuner on the excitation: one update for the group (lane
            # 0's state), each lane its own off-tuning draw and tuning law
            f = tuners.update(c0.tuner, c0, TX[0, :nx[0]], TK[0, :nk[0]], f0, t, exc_kind, e)
            if f == f:
                for l in range(L):
                    if not alive[l]:
                        continue
                    f_d[l] = f
                    f_p, cmd[l] = tuners.retune(model_id, f, noises[l, :n_noise[l]], n_upd[l], PT[l],
                                                cps[l])
                    n_upd[l] += 1
        elif tuning and not shared:
            for l in range(L):
                cp = cps[l]
                if not tuners.updates(cp.tuner) or step % cp.sample_every != 0 or not alive[l]:
                    continue
                s = Z[cp.signal_coord, l] if cp.signal_coord >= 0 else f0
                f = tuners.update(cp.tuner, cp, TX[l, :nx[l]], TK[l, :nk[l]], s, t, exc_kind, e)
                if f == f:
                    f_d[l] = f
                    f_p, cmd[l] = tuners.retune(model_id, f, noises[l, :n_noise[l]], n_upd[l], PT[l], cp)
                    n_upd[l] += 1

        _stage(model_id, t, Z, f0, cmd, p, U, K1, tau, rate, scale, limits, any_limits, fmax, pmax,
               FA, SD, SA, bw, second, n2, ti, ri, ai, fi, has_tunable)
        # statistics at t: every lane alive and one peak mode -> loops over the lanes that
        # vectorize (branch-free selects, the same comparisons as integrator._loop); else lane
        # by lane
        fast = n_alive == L and uniform_peaks
        if fast:
            for l in range(L):
                CHK[l] = 0.0
            for j in range(m):  # x * 0 is NaN exactly when x is not finite
                for l in range(L):
                    CHK[l] += Z[j, l] * 0.0 + K1[j, l] * 0.0
            for l in range(L):
                if CHK[l] != CHK[l]:
                    fast = False
        if fast:
            hermite = peaks0 and step >= 1
            parabola = peaks0 and step >= 2
            for c in range(n):
                j = 3 * c
                need_q = 0  # lanes whose Hermite peak of q (of q̇) might exceed their running peak
                need_v = 0
                for l in range(L):
                    r0, r1, r2 = Z[c, l], Z[n + c, l], K1[n + c, l]
                    s0, s1, s2 = stats[j, l], stats[j + 1, l], stats[j + 2, l]
                    s0 = statistics.peak(s0, abs(r0))
                    s1 = statistics.peak(s1, abs(r1))
                    s2 = statistics.peak(s2, abs(r2))
                    stats[n3 + j, l] = statistics.squares(stats[n3 + j, l], r0)
                    stats[n3 + j + 1, l] = statistics.squares(stats[n3 + j + 1, l], r1)
                    stats[n3 + j + 2, l] = statistics.squares(stats[n3 + j + 2, l], r2)
                    if hermite:
                        bound = statistics.hermite_bound(prev[j, l], prev[j + 1, l] * dt, r0, r1 * dt)
                        need_q += 1 if bound > s0 else 0
                        bound = statistics.hermite_bound(prev[j + 1, l], prev[j + 2, l] * dt, r1,
                                                         r2 * dt)
                        need_v += 1 if bound > s1 else 0
                    if parabola:
                        s2 = statistics.peak(s2, statistics.parabola_peak(prev2[j + 2, l], prev[j + 2, l], r2))
                    stats[j, l], stats[j + 1, l], stats[j + 2, l] = s0, s1, s2
                # the Hermite peaks, only when some lane's might count (`statistics.hermite_bound`): the
                # maxima are those of integrator._loop (max is order-free on finite values)
                if need_q > 0:
                    for l in range(L):
                        a = statistics.hermite_peak(prev[j, l], prev[j + 1, l] * dt, Z[c, l],
                                                    Z[n + c, l] * dt)
                        stats[j, l] = statistics.peak(stats[j, l], a)
                if need_v > 0:
                    for l in range(L):
                        a = statistics.hermite_peak(prev[j + 1, l], prev[j + 2, l] * dt, Z[n + c, l],
                                                    K1[n + c, l] * dt)
                        stats[j + 1, l] = statistics.peak(stats[j + 1, l], a)
                if peaks0:
                    for l in range(L):
                        prev2[j + 2, l] = prev[j + 2, l]
                        prev[j, l], prev[j + 1, l], prev[j + 2, l] = Z[c, l], Z[n + c, l], K1[n + c, l]
        if not fast:  # lane by lane: a lane whose state is no longer finite stops here
            for l in range(L):
                if not alive[l]:
                    continue
                if not statistics.finite_state(Z[:, l], K1[:, l], m):
                    alive[l] = False
                    n_alive -= 1
                    info[1, l] = step
                    info[3, l] = t
                    info[4, l] = core.INFO_STATE
                    continue
                peaks = cps[l].peaks > 0
                for c in range(n):
                    for k in range(3):
                        r = Z[c, l] if k == 0 else (Z[n + c, l] if k == 1 else K1[n + c, l])
                        j = 3 * c + k
                        stats[j, l] = statistics.peak(stats[j, l], abs(r))
                        stats[n3 + j, l] = statistics.squares(stats[n3 + j, l], r)
                    if peaks and step >= 1:
                        j = 3 * c
                        a = statistics.hermite_peak(prev[j, l], prev[j + 1, l] * dt, Z[c, l],
                                                    Z[n + c, l] * dt)
                        stats[j, l] = statistics.peak(stats[j, l], a)
                        a = statistics.hermite_peak(prev[j + 1, l], prev[j + 2, l] * dt, Z[n + c, l],
                                                    K1[n + c, l] * dt)
                        stats[j + 1, l] = statistics.peak(stats[j + 1, l], a)
                        if step >= 2:
                            a = statistics.parabola_peak(prev2[j + 2, l], prev[j + 2, l], K1[n + c, l])
                            stats[j + 2, l] = statistics.peak(stats[j + 2, l], a)
                if peaks:
                    for c in range(n):
                        j = 3 * c
                        prev2[j + 2, l] = prev[j + 2, l]
                        prev[j, l], prev[j + 1, l], prev[j + 2, l] = Z[c, l], Z[n + c, l], K1[n + c, l]
        if has_tunable and step < n_steps:  # U holds the inputs at (t, z) from the k1 stage
            # the actuator's budget of the live lanes, every lane at once (selects)
            dispatch.actuator_force_lanes(model_id, t, Z, U, p, FA)
            b = core.INFO_BUDGET
            for l in range(L):
                live = alive[l]
                f_act = FA[l]
                p_act = f_act * (U[ri, l] if ri >= 0 else K1[n2, l] * scale[l])
                v0, v1, v2, v3 = actuator.budget_step(info[b, l], info[b + 1, l], info[b + 2, l],
                                                      info[b + 3, l], f_act, p_act, dt)
                info[b, l] = v0 if live else info[b, l]
                info[b + 1, l] = v1 if live else info[b + 1, l]
                info[b + 2, l] = v2 if live else info[b + 2, l]
                info[b + 3, l] = v3 if live else info[b + 3, l]
            if any_limits and second:
                for l in range(L):
                    slow = K1[n2 + 1, l] != actuator.follower_accel(Z[n2, l], Z[n2 + 1, l], cmd[l],
                                                                    bw[l], rate[l])
                    v = info[b + 4, l] + dt
                    info[b + 4, l] = v if alive[l] & limits[l] & slow else info[b + 4, l]
            elif any_limits:
                for l in range(L):
                    slow = abs(K1[n2, l]) < abs(actuator.lag_unlimited_rate(cmd[l], Z[n2, l], tau[l],
                                                                            rate[l]))
                    v = info[b + 4, l] + dt
                    info[b + 4, l] = v if alive[l] & limits[l] & slow else info[b + 4, l]
        if step == n_steps:
            break
        fh = exc.force(t + h2, exc_kind, e, rec)
        f1 = exc.force(t + dt, exc_kind, e, rec)
        for j in range(m):
            for l in range(L):
                ZT[j, l] = rk4.stage_state(Z[j, l], h2, K1[j, l])
        _stage(model_id, t + h2, ZT, fh, cmd, p, U, K2, tau, rate, scale, limits, any_limits, fmax,
               pmax, FA, SD, SA, bw, second, n2, ti, ri, ai, fi, has_tunable)
        for j in range(m):
            for l in range(L):
                ZT[j, l] = rk4.stage_state(Z[j, l], h2, K2[j, l])
        _stage(model_id, t + h2, ZT, fh, cmd, p, U, K3, tau, rate, scale, limits, any_limits, fmax,
               pmax, FA, SD, SA, bw, second, n2, ti, ri, ai, fi, has_tunable)
        for j in range(m):
            for l in range(L):
                ZT[j, l] = rk4.stage_state(Z[j, l], dt, K3[j, l])
        _stage(model_id, t + dt, ZT, f1, cmd, p, U, K4, tau, rate, scale, limits, any_limits, fmax,
               pmax, FA, SD, SA, bw, second, n2, ti, ri, ai, fi, has_tunable)
        f0 = f1
        for j in range(m):
            for l in range(L):
                Z[j, l] = rk4.combine(Z[j, l], dt, K1[j, l], K2[j, l], K3[j, l], K4[j, l])

    n_samples = n_steps + 1
    for l in range(L):
        statistics.finish(stats[:, l], n, c0.floors, n_samples)
        if info[1, l] < 0 and statistics.overflowed(stats[:, l]):
            info[1, l] = n_steps
            info[3, l] = n_steps * dt
            info[4, l] = core.INFO_STATISTICS
        info[2, l] = n_upd[l]
    keep_alive(own)


@njit(cache=True, inline="always", error_model="numpy")
def _stage(model_id, t, Z, force, cmd, p, U, K, tau, rate, scale, limits, any_limits, fmax, pmax,
           FA, SD, SA, bw, second, n2, ti, ri, ai, fi, has_tunable):  # pragma: no cover - compiled
    """dz/dt of every lane (``integrator._deriv``): the actuator's rate and the model's inputs,
    then the generated right-hand side on each lane's column — the loop LLVM vectorizes. With
    ``second`` the actuator is the second-order follower (``integrator._deriv_follower``, the
    same operations in the same order): its rate ṡ is row n2 + 1 of Z, its acceleration ``SA``."""
    L = Z.shape[1]
    if second:
        for l in range(L):
            v = Z[n2 + 1, l]
            sddot = actuator.follower_accel(Z[n2, l], v, cmd[l], bw[l], rate[l])
            U[ti, l] = Z[n2, l] * scale[l]
            if ri >= 0:
                U[ri, l] = v * scale[l]
            if ai >= 0:
                U[ai, l] = sddot * scale[l]
            SA[l] = sddot
        if any_limits:  # the limits cap the velocity demand (integrator._limited_rate), as selects
            dispatch.actuator_force_lanes(model_id, t, Z, U, p, FA)
            for l in range(L):
                demand = actuator.follower_demand(Z[n2, l], cmd[l], bw[l], rate[l])
                limited = actuator.limited(FA[l], demand, scale[l], fmax[l], pmax[l])
                changed = limits[l] & (limited != demand)
                sddot = 2.0 * bw[l] * (limited - Z[n2 + 1, l])
                SA[l] = sddot if changed else SA[l]
                if ai >= 0:
                    U[ai, l] = sddot * scale[l] if changed else U[ai, l]
        for l in range(L):
            SD[l] = Z[n2 + 1, l]
    elif has_tunable:
        for l in range(L):
            sdot, sddot = actuator.lag_rate(cmd[l], Z[n2, l], tau[l], rate[l])
            U[ti, l] = Z[n2, l] * scale[l]
            if ai >= 0:
                U[ai, l] = sddot * scale[l]
            SD[l] = sdot
        if any_limits:  # force/power limits (integrator._limited_rate) as selects, every lane
            dispatch.actuator_force_lanes(model_id, t, Z, U, p, FA)
            for l in range(L):
                sdot = SD[l]
                limited = actuator.limited(FA[l], sdot, scale[l], fmax[l], pmax[l])
                limited = limited if limits[l] else sdot
                if ai >= 0:
                    U[ai, l] = 0.0 if limits[l] & (limited != sdot) else U[ai, l]
                SD[l] = limited
        if ri >= 0:
            for l in range(L):
                U[ri, l] = SD[l] * scale[l]
    else:
        for l in range(L):
            SD[l] = 0.0
    if fi >= 0:
        for l in range(L):
            U[fi, l] = force
    dispatch.rhs_lanes(model_id, t, Z, U, p, K)  # the generated lane loop (vectorized)
    for l in range(L):
        K[n2, l] = SD[l]
    if second:
        for l in range(L):
            K[n2 + 1, l] = SA[l]


# --------------------------------------------------------------------------- vectorization report

_PACKED = re.compile(r"^\s*(v(?:fmadd|fmsub|fnmadd|fnmsub)\w*pd|vmulpd|vaddpd|vsubpd|vdivpd)\s+"
                     r"[^\n]*?\b(zmm|ymm|xmm)\d+", re.M)


def vector_report(model_id: int, args: tuple) -> dict:
    """Packed float64 instructions in the compiled lane group of ``model_id`` for these argument
    types: counts by kind and register width (zmm 512, ymm 256, xmm 128 bit), from Numba's
    ``inspect_asm`` of ``_group`` (compiled afresh: Numba cannot inspect cached code)."""
    fresh = njit(error_model="numpy")(_group.py_func)
    sig = (numba.types.literal(model_id),) + tuple(numba.typeof(a) for a in args)
    fresh.compile(sig)
    asm = fresh.inspect_asm(sig)
    counts: dict[str, int] = {}
    for op, reg in _PACKED.findall(asm):
        kind = "fma" if op.startswith("vf") else op[1:4]
        counts[f"{kind}/{reg}"] = counts.get(f"{kind}/{reg}", 0) + 1
    return counts


def recompile() -> None:
    """Drop the cached lane kernels (built from older sources, see integrator.recompile_stale)."""
    _group.recompile()
    _groups.recompile()
    _groups_args.recompile()
