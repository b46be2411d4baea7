"""The actuator's laws, written once: the compiled kernels (``integrator._loop`` one design,
``lanes._group`` a lane group) call these on scalars (one design's, or lane ``l``'s values).

The tunable s follows its command through a first-order lag (``order`` 1) or a critically damped
second-order follower (``order`` 2), with a rate limit; force and power limits saturate the rate at
the load F on the tunable's input (N). Units: s in the tunable's unit, rates per second, F in N,
P in W; ``scale`` converts s to the model's input (input = s x scale).

Every function is a select form (no branch on data that LLVM cannot if-convert) so a loop over the
lanes that calls it vectorizes, and the single run performs the very same operations.
"""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def lag_rate(cmd, s, tau, rate):
    """(ṡ, s̈) of the first-order lag ṡ = clip((cmd − s)/τ, ±rate); s̈ = −ṡ/τ inside the rate
    limit (the command held between tuner updates), 0 at it."""
    sdot = (cmd - s) / tau
    sddot = -sdot / tau
    if sdot > rate:
        sdot = rate
        sddot = 0.0
    elif sdot < -rate:
        sdot = -rate
        sddot = 0.0
    return sdot, sddot


@njit(cache=True, inline="always")
def lag_unlimited_rate(cmd, s, tau, rate):
    """The rate the lag and the rate limit alone ask for (to time the force/power saturation)."""
    sdot = (cmd - s) / tau
    return min(max(sdot, -rate), rate)


@njit(cache=True, inline="always")
def follower_demand(s, cmd, w, rate):
    """The second-order follower's velocity demand clip(ω (cmd − s)/2, ±rate) (ω = ``w``, rad/s)."""
    demand = 0.5 * w * (cmd - s)
    demand = rate if demand > rate else demand
    return -rate if demand < -rate else demand


@njit(cache=True, inline="always")
def follower_accel(s, v, cmd, w, rate):
    """s̈ = 2ω (demand − ṡ) of the second-order follower at s, ṡ = ``v`` (rate limit alone)."""
    return 2.0 * w * (follower_demand(s, cmd, w, rate) - v)


@njit(cache=True, inline="always")
def limited(force, rate, scale, force_max, power_max):
    """The rate ``rate`` saturated by the force and power limits at the load ``force`` (N).

    Power: |rate|·scale·|F| ≤ P_max (the rate capped at ±P_max/(scale |F|)). Force: for
    |F| > F_max the drive stalls (0) where moving takes positive work, F·rate > 0; it may move
    with the load. F does not depend on the rate here."""
    work = abs(force) * scale
    cap = power_max / (work if work > 0.0 else 1.0)  # used only where the power limit holds
    powered = cap if rate > 0.0 else -cap
    out = powered if work * abs(rate) > power_max else rate
    return 0.0 if (abs(force) > force_max) & (force * rate > 0.0) else out


@njit(cache=True, inline="always")
def budget_step(peak_f, peak_p, energy, net, f_act, p_act, dt):
    """The actuator's budget after one sample: peak |F| (N), peak |P| (W), ∫|P| dt and ∫P dt (J)
    over the sample's step ``dt`` (s), F = ``f_act``, P = ``p_act``."""
    return (max(peak_f, abs(f_act)), max(peak_p, abs(p_act)), energy + abs(p_act) * dt,
            net + p_act * dt)
