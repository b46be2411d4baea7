"""Classical RK4's arithmetic, written once for both compiled kernels (one entry of the extended
state at a time: ``integrator._loop`` over the entries, ``lanes._group`` over entries and lanes)."""

from __future__ import annotations

from numba import njit


@njit(cache=True, inline="always")
def stage_state(z, h, k):
    """The state an RK4 stage is evaluated at: z + h k (h = dt/2 or dt)."""
    return z + h * k


@njit(cache=True, inline="always")
def combine(z, dt, k1, k2, k3, k4):
    """The state after a step dt: z + dt/6 (k1 + 2 k2 + 2 k3 + k4)."""
    return z + dt / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
