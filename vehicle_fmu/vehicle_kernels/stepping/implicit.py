"""Implicit contacts (``[coupling] contacts = "implicit"``; docs/interface.md, "Stiff contacts"): the vehicle solves
its contacts against the bridge's response over the coming exchange interval.

The Gauss-Seidel master steps the vehicle first and then gives the bridge the vehicle's
``Fz`` after the step, held over the interval (zero-order hold of the interval's mean
contact force: the impulse the bridge gets is the vehicle's). The bridge (built with
``compliance``) publishes at t_n, for the interval [t_n, t_n + h], its free prediction at
the end, ``uz_end`` and ``duz_end`` (every input held, the force at the value its modes
follow), and the compliances of its end deflection and velocity to a change of that held
force, ``C = d uz(t_n + h) / d Fz`` and ``Cv = d duz(t_n + h) / d Fz`` (nc x nc; the sums of
the bridge's start- and end-value compliances). So the vehicle knows the deck's end state
for any force it chooses,

    uz(h) = uz_end + C dFz,   duz(h) = duz_end + Cv dFz,   dFz = Fz - Fz_prev,

and in between it takes the deck surface (elastic part, per contact)

    u(tau) = Hermite(uz, duz | uz_end, duz_end)(theta) + ((3 C - h Cv) theta^2 + (h Cv - 2 C) theta^3) dFz,

theta = tau / h: the cubic Hermite interpolant of the free motion and the response to a
force step at tau = 0 with zero value and slope there (a deck that responds like a mass
has h Cv = 2 C and the shape C theta^2) and the bridge's own value and slope at the end.

``dFz`` is solved so that the held force is the mean of the vehicle's contact force over
the interval, ``int F dt = (F_prev + dF) h`` (F = -Fz, compressive), by Newton's method
with a finite-difference Jacobian (each evaluation integrates the interval with RK4 from
the same start state). Momentum is then exchanged exactly, and position and velocity of the
deck at t_n + h are what the bridge computes: the contact closes on the same surface on
both sides at every communication point, however stiff it is. The vehicle's ``Fz`` output
is that held mean, ``wheel_load`` the contact force itself.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .integrate import advance

#: Newton's method: relative impulse tolerance, iteration limit, finite-difference step.
TOLERANCE = 1e-11
MAX_ITERATIONS = 30
FD_STEP = 1e-6


@dataclass(frozen=True)
class BridgeResponse:
    """What the bridge published at t_n for the interval (bridge sign: Fz up on the bridge);
    ``C``, ``Cv`` for a change of the force held over the interval.

    uz, duz, uz_end, duz_end : ndarray, shape (nc,)  -- m, m/s
    C : ndarray, shape (nc, nc) -- m/N;  Cv : ndarray, shape (nc, nc) -- m/(N s)
    """

    uz: np.ndarray
    duz: np.ndarray
    uz_end: np.ndarray
    duz_end: np.ndarray
    C: np.ndarray
    Cv: np.ndarray


def deck_surface(b: BridgeResponse, h: float, tau: np.ndarray, dFz: np.ndarray) -> tuple[np.ndarray, ...]:
    """Elastic deck surface and its first two time derivatives at times ``tau`` into the
    interval, shape (len(tau), nc), for the held force's increment ``dFz`` (N, bridge sign)."""
    th = (np.asarray(tau, dtype=float) / h)[:, None]
    th2 = th * th
    h00, h10, h01, h11 = 2 * th2 * th - 3 * th2 + 1, th2 * th - 2 * th2 + th, 3 * th2 - 2 * th2 * th, th2 * th - th2
    d00, d10, d01, d11 = 6 * th2 - 6 * th, 3 * th2 - 4 * th + 1, 6 * th - 6 * th2, 3 * th2 - 2 * th
    e00, e10, e01, e11 = 12 * th - 6, 6 * th - 4, 6 - 12 * th, 6 * th - 2
    a0, a1, b0, b1 = b.uz, h * b.duz, b.uz_end, h * b.duz_end
    a = (3.0 * b.C - h * b.Cv) @ dFz
    c = (h * b.Cv - 2.0 * b.C) @ dFz
    u = h00 * a0 + h10 * a1 + h01 * b0 + h11 * b1 + th2 * a + th2 * th * c
    ud = (d00 * a0 + d10 * a1 + d01 * b0 + d11 * b1 + 2 * th * a + 3 * th2 * c) / h
    udd = (e00 * a0 + e10 * a1 + e01 * b0 + e11 * b1 + 2 * a + 6 * th * c) / (h * h)
    return u, ud, udd


def surface_end(b: BridgeResponse, h: float, dFz: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The deck surface at t_n + h (value, rate, acceleration): the bridge's end state."""
    u, ud, udd = deck_surface(b, h, np.array([h]), dFz)
    return b.uz_end + b.C @ dFz, b.duz_end + b.Cv @ dFz, udd[0]


def solve_interval(model, x, xd, h: float, n_sub: int, r_irr: np.ndarray, rd_irr: np.ndarray, tau: np.ndarray,
                   b: BridgeResponse, F0: np.ndarray, guess: np.ndarray, acc=None):
    """State after the interval and the held force, with the impulse condition met.

    Parameters
    ----------
    r_irr, rd_irr : ndarray, shape (len(tau), nc)
        The profile's height and rate under the contacts at the RK4 stage times ``tau``.
    F0 : ndarray, shape (nc,)
        Compressive force the bridge's modes follow at t_n (the vehicle's last ``-Fz``).
    guess : ndarray, shape (nc,)
        First guess of the compressive increment (the previous interval's).

    Returns
    -------
    x, xd : ndarray
        State at t_n + h.
    dF : ndarray, shape (nc,)
        Compressive increment: the bridge gets ``Fz = -(F0 + dF)`` held over the interval.
    iterations : int
        Newton iterations (0: the guess met the tolerance); -1 when it did not converge.
    work_error : ndarray, shape (nc,)
        The work the contact force's variation within the interval does on the deck surface,
        bridge sign, J: ``int (Fz - Fz_held) du/dt dtau = (F0 + dF) (u(h) - u(0)) - int F du/dt dtau``
        (u the elastic surface): what the bridge, given the held mean, does not receive
        (docs/coupling.md, "A check that can fail under implicit contacts").
    """
    nc = F0.size

    def run(dF):
        u, ud, _ = deck_surface(b, h, tau, -dF)
        x1, xd1, J, W = advance(model, x, xd, h, n_sub, r_irr + u, rd_irr + ud, acc, impulse=True, work_rate=ud)
        work.append(W)
        return J - (F0 + dF) * h, x1, xd1

    def work_error(dF, W):
        return (F0 + dF) * (b.uz_end - b.C @ dF - b.uz) - W

    work: list[np.ndarray] = []

    scale = max(1.0, float(np.abs(F0).max()), model.weight / max(nc, 1)) * h
    tol = TOLERANCE * scale
    dF = np.asarray(guess, dtype=float).copy()
    R, x1, xd1 = run(dF)
    W1 = work[-1]
    # a contact the bridge does not respond to (off the deck, C = Cv = 0) has the column -h e_l
    live = np.flatnonzero((np.abs(b.C).sum(axis=0) + np.abs(b.Cv).sum(axis=0)) > 0.0)
    jac = None
    for it in range(MAX_ITERATIONS + 1):
        if np.abs(R).max() <= tol:
            return x1, xd1, dF, it, work_error(dF, W1)
        if it == MAX_ITERATIONS:
            break
        if jac is None:
            jac = -h * np.eye(nc)
            eps = FD_STEP * scale / h
            for l in live:
                e = np.zeros(nc)
                e[l] = eps
                jac[:, l] = (run(dF + e)[0] - R) / eps
        step = np.linalg.solve(jac, R)
        R_new, x_new, xd_new = run(dF - step)
        W_new = work[-1]
        if np.abs(R_new).max() > 0.5 * np.abs(R).max():
            jac = None          # slow or no progress (a contact opened or closed): a fresh Jacobian next time
        dF, R, x1, xd1, W1 = dF - step, R_new, x_new, xd_new, W_new
    return x1, xd1, dF, -1, work_error(dF, W1)
