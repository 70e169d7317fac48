"""The closed-form moving-force reference (tests/scenarios/independent.py) against a direct
numerical solve of the same modal equations, so the scenario suite's reference is itself checked."""

import numpy as np
from scipy.integrate import solve_ivp

from . import independent


def test_closed_form_moving_forces_match_a_numerical_solve():
    L, EI, mu, zeta, n_modes, v = 20.0, 1e10, 1e4, 0.02, 3, 80.0
    offsets, forces = np.array([0.0, 3.0, 11.0]), np.array([1.7e5, 1.7e5, 2.0e5])
    t = np.linspace(0.0, 0.6, 601)          # the last force leaves at 0.39 s: free vibration after
    uz, az = independent.modal_moving_forces(L, EI, mu, zeta, n_modes, v, offsets, forces, t, 7.0, start=2.0)
    j = np.arange(1, n_modes + 1)
    w = (j * np.pi / L) ** 2 * np.sqrt(EI / mu)

    def load(time):
        x = 2.0 + v * time - offsets
        on = (x >= 0) & (x <= L)
        return -(np.sin(np.outer(j, x[on]) * np.pi / L) @ forces[on]) / (mu * L / 2)

    def rhs(time, y):
        return np.concatenate([y[n_modes:], load(time) - 2 * zeta * w * y[n_modes:] - w * w * y[:n_modes]])

    sol = solve_ivp(rhs, (0.0, 0.6), np.zeros(2 * n_modes), method="DOP853", rtol=1e-11, atol=1e-15,
                    t_eval=t, max_step=1e-3)
    phi = np.sin(j * np.pi * 7.0 / L)
    ref_uz = phi @ sol.y[:n_modes]
    ref_az = phi @ (np.array([load(x) for x in t]).T - 2 * zeta * w[:, None] * sol.y[n_modes:]
                    - (w * w)[:, None] * sol.y[:n_modes])
    assert np.max(np.abs(uz - ref_uz)) <= 1e-8 * np.max(np.abs(ref_uz))
    assert np.max(np.abs(az - ref_az)) <= 1e-6 * np.max(np.abs(ref_az))
    assert np.max(np.abs(uz)) > 1e-4          # a real deflection, not two zeros
