"""Advance a vehicle over one exchange interval with classical Runge-Kutta substeps.

The contact elements make the system piecewise smooth (lift-off) and the Hertz
contact of a wheelset is stiff (~200 Hz); explicit RK4 with substeps bounded by
the fastest linearised rate keeps amplitude and phase errors far below 1e-3 over a
run while the cost per substep stays a handful of small matrix products.
"""

from __future__ import annotations

import math

import numpy as np

from ..model import VehicleModel, accelerations

#: |lambda_max| * h_sub for the RK4 substeps (stability limit 2.78; 0.15 keeps the
#: per-step amplitude error of the fastest mode ~1e-7).
RK4_SAFETY = 0.15

def substep_count(h: float, fastest_rate: float, max_substep: float) -> int:
    """Number of equal RK4 substeps for an interval of ``h`` seconds."""
    h_max = max_substep if fastest_rate <= 0 else min(max_substep, RK4_SAFETY / fastest_rate)
    return max(1, int(math.ceil(h / h_max - 1e-9)))


def stage_times(h: float, n_sub: int) -> np.ndarray:
    """Times into the interval at which RK4 samples the surface: every half substep, s."""
    return np.arange(2 * n_sub + 1) * (h / (2 * n_sub))


def advance(model: VehicleModel, x: np.ndarray, xd: np.ndarray, h: float, n_sub: int,
            r: np.ndarray, rd: np.ndarray, acc: np.ndarray | None = None, impulse: bool = False,
            work_rate: np.ndarray | None = None):
    """State after ``h`` seconds.

    Parameters
    ----------
    x, xd : ndarray, shape (n,)
        Displacements (m, rad) and velocities at the start of the interval.
    h : float
        Interval, s.
    n_sub : int
        Number of RK4 substeps.
    r, rd : ndarray, shape (2 n_sub + 1, n_contacts)
        Track height (m) and its rate (m/s) under every contact at
        :func:`stage_times` (``h / (2 n_sub)`` apart).
    acc : ndarray, shape (n_sub,), optional
        The vehicle's longitudinal acceleration in each substep, m/s^2, taken at its
        middle (load transfer; default 0): piecewise constant, so a vehicle that stops
        at the end of a substep brakes through all of it.
    impulse : bool
        Also return the contact forces' impulse over the interval, N s, shape
        (n_contacts,): the RK4 weights applied to the stage forces, as to the
        accelerations (the implicit contacts of :mod:`.implicit` need it).
    work_rate : ndarray, shape (2 n_sub + 1, n_contacts), optional
        With ``impulse``: a surface rate (m/s) at the stage times; also return the contact
        forces' work on it, J, shape (n_contacts,), RK4-weighted like the impulse.

    Returns
    -------
    x, xd : ndarray, shape (n,)
    J : ndarray, shape (n_contacts,)
        Only with ``impulse``.
    W : ndarray, shape (n_contacts,)
        Only with ``impulse`` and ``work_rate``.
    """
    if model.n_dofs == 0 or h <= 0.0:
        zero = np.zeros(model.n_contacts)
        if not impulse:
            return x.copy(), xd.copy()
        return (x.copy(), xd.copy(), zero) if work_rate is None else (x.copy(), xd.copy(), zero, zero.copy())
    dt = h / n_sub

    def f(j, x, xd, a):
        return accelerations(model, x, xd, r[j], rd[j], a)

    J = np.zeros(model.n_contacts) if impulse else None
    W = np.zeros(model.n_contacts) if impulse and work_rate is not None else None
    for i in range(n_sub):
        j = 2 * i
        a = 0.0 if acc is None else float(acc[i])
        a1, F1 = f(j, x, xd, a)
        x2, v2 = x + 0.5 * dt * xd, xd + 0.5 * dt * a1
        a2, F2 = f(j + 1, x2, v2, a)
        x3, v3 = x + 0.5 * dt * v2, xd + 0.5 * dt * a2
        a3, F3 = f(j + 1, x3, v3, a)
        x4, v4 = x + dt * v3, xd + dt * a3
        a4, F4 = f(j + 2, x4, v4, a)
        x = x + dt / 6.0 * (xd + 2 * v2 + 2 * v3 + v4)
        xd = xd + dt / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4)
        if impulse:
            J = J + dt / 6.0 * (F1 + 2 * F2 + 2 * F3 + F4)
        if W is not None:
            W = W + dt / 6.0 * (F1 * work_rate[j] + 2 * (F2 + F3) * work_rate[j + 1] + F4 * work_rate[j + 2])
    if not impulse:
        return x, xd
    return (x, xd, J) if W is None else (x, xd, J, W)
