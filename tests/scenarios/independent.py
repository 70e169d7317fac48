"""Independent reference solutions for the scenario suite (none of this project's code).

``modal_moving_forces``: moving constant forces on a simply supported Euler-Bernoulli
beam by modal superposition with the analytic modes ``sin(j pi x / L)`` and
frequencies ``(j pi / L)^2 sqrt(EI / mu)``, each modal equation integrated by
``solve_ivp`` (rtol 1e-10) with the axle positions from the constant speed.

``hslm_axles``: the HSLM-A trains of EN 1991-2 Annex E from REFERENCES.md R3.
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp

#: R3: (N intermediate coaches, coach length D m, bogie axle spacing d m, axle force P kN)
HSLM = {
    "A1": (18, 18, 2.0, 170), "A2": (17, 19, 3.5, 200), "A3": (16, 20, 2.0, 180), "A4": (15, 21, 3.0, 190),
    "A5": (14, 22, 2.0, 170), "A6": (13, 23, 2.0, 180), "A7": (13, 24, 2.0, 190), "A8": (12, 25, 2.5, 190),
    "A9": (11, 26, 2.0, 210), "A10": (11, 27, 2.0, 210),
}


def hslm_axles(train: str) -> tuple[np.ndarray, np.ndarray]:
    """Axle offsets behind the first axle (m) and axle forces (N, positive down)."""
    N, D, d, P = HSLM[train]
    front = [0.0, 3.0, 14.0, 17.0, 20.525, 20.525 + d]
    centres = 18.7625 + D * np.arange(1, N + 2)
    length = 2 * (18.7625 + (N + 2) * D / 2)
    half = np.array(front + [c + s for c in centres for s in (-d / 2, d / 2)])
    rear = length - np.array(front)
    x = np.unique(np.round(np.concatenate([half, rear]), 9))
    return x, np.full(x.size, P * 1e3)


def modal_moving_forces(L: float, EI: float, mu: float, zeta: float, n_modes: int, speed: float,
                        offsets: np.ndarray, forces_down: np.ndarray, times: np.ndarray, x_out: float,
                        start: float = 0.0):
    """Deflection (m, up) and acceleration (m/s^2) at ``x_out`` under moving forces.

    Parameters
    ----------
    offsets : ndarray
        Distance of each force behind the first one, m.
    forces_down : ndarray
        Force magnitudes, N, acting downward.
    """
    j = np.arange(1, n_modes + 1)
    w = (j * np.pi / L) ** 2 * np.sqrt(EI / mu)
    m_modal = mu * L / 2

    def load(t):
        x = start + speed * t - offsets
        on = (x >= 0) & (x <= L)
        return -(np.sin(np.outer(j, x[on]) * np.pi / L) @ forces_down[on]) / m_modal

    def rhs(t, y):
        q, qd = y[:n_modes], y[n_modes:]
        return np.concatenate([qd, load(t) - 2 * zeta * w * qd - w * w * q])

    sol = solve_ivp(rhs, (times[0], times[-1]), np.zeros(2 * n_modes), method="DOP853", rtol=1e-10,
                    atol=1e-14, t_eval=times, max_step=2e-3)
    assert sol.success, sol.message
    q, qd = sol.y[:n_modes], sol.y[n_modes:]
    qdd = np.array([load(t) for t in sol.t]).T - 2 * zeta * w[:, None] * qd - (w * w)[:, None] * q
    phi = np.sin(j * np.pi * x_out / L)
    return phi @ q, phi @ qdd
