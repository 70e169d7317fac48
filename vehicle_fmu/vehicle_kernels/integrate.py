"""Advance a vehicle over one exchange interval with classical Runge-Kutta substeps.

The contact elements make the system piecewise smooth (lift-off) and the Hertz
contact of a wheelset is stiff (~200 Hz); explicit RK4 with substeps bounded by
the fastest linearised rate keeps amplitude and phase errors far below 1e-3 over a
run while the cost per substep stays a handful of small matrix products.
"""

from __future__ import annotations

import math
from typing import Callable, Tuple

import numpy as np

from .model import VehicleModel, accelerations

#: |lambda_max| * h_sub for the RK4 substeps (stability limit 2.78; 0.15 keeps the
#: per-step amplitude error of the fastest mode ~1e-7).
RK4_SAFETY = 0.15

Surface = Callable[[float], Tuple[np.ndarray, np.ndarray]]


def substep_count(h: float, fastest_rate: float, max_substep: float) -> int:
    """Number of equal RK4 substeps for an interval of ``h`` seconds."""
    h_max = max_substep if fastest_rate <= 0 else min(max_substep, RK4_SAFETY / fastest_rate)
    return max(1, int(math.ceil(h / h_max - 1e-9)))


def advance(model: VehicleModel, x: np.ndarray, xd: np.ndarray, h: float, n_sub: int,
            surface: Surface) -> Tuple[np.ndarray, np.ndarray]:
    """State after ``h`` seconds.

    Parameters
    ----------
    x, xd : ndarray, shape (n,)
        Displacements (m, rad) and velocities at the start of the interval.
    h : float
        Interval, s.
    n_sub : int
        Number of RK4 substeps.
    surface : callable
        ``surface(tau) -> (r, rd)``: track height (m) and its rate (m/s) under every
        contact at ``tau`` seconds into the interval.

    Returns
    -------
    x, xd : ndarray, shape (n,)
    """
    if model.n_dofs == 0 or h <= 0.0:
        return x.copy(), xd.copy()
    dt = h / n_sub

    def f(tau, x, xd):
        r, rd = surface(tau)
        return accelerations(model, x, xd, r, rd)[0]

    for i in range(n_sub):
        tau = i * dt
        a1 = f(tau, x, xd)
        x2, v2 = x + 0.5 * dt * xd, xd + 0.5 * dt * a1
        a2 = f(tau + 0.5 * dt, x2, v2)
        x3, v3 = x + 0.5 * dt * v2, xd + 0.5 * dt * a2
        a3 = f(tau + 0.5 * dt, x3, v3)
        x4, v4 = x + dt * v3, xd + dt * a3
        a4 = f(tau + dt, x4, v4)
        x = x + dt / 6.0 * (xd + 2 * v2 + 2 * v3 + v4)
        xd = xd + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
    return x, xd
