"""Independent reference solutions for the scenario suite (none of this project's code).

``modal_moving_forces``: moving constant forces on a simply supported Euler-Bernoulli
beam by modal superposition with the analytic modes ``sin(j pi x / L)`` and
frequencies ``(j pi / L)^2 sqrt(EI / mu)``, each damped modal equation solved in closed
form (Fryba's moving-force problem: a sine while the force is on the span, free
vibration after).

``hslm_axles``: the HSLM-A trains of EN 1991-2 Annex E from REFERENCES.md R3.
"""

from __future__ import annotations

import numpy as np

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

    Every modal equation ``q'' + 2 zeta w q' + w^2 q = p(t)`` is solved in closed form
    (:func:`_damped_sine_then_free`): each force loads mode j with ``-F sin(j pi x / L)``
    per modal mass ``mu L / 2`` from the time it enters the span to the time it leaves,
    the beam at rest at ``times[0]``.

    Parameters
    ----------
    offsets : ndarray
        Distance of each force behind the first one, m.
    forces_down : ndarray
        Force magnitudes, N, acting downward.
    """
    j = np.arange(1, n_modes + 1)
    w = (j * np.pi / L) ** 2 * np.sqrt(EI / mu)
    om = j * np.pi * speed / L
    m_modal = mu * L / 2
    t0 = float(times[0])
    q = np.zeros((n_modes, times.size))
    qd = np.zeros_like(q)
    p = np.zeros_like(q)
    for offset, force in zip(offsets, forces_down):
        t_in = (offset - start) / speed
        t_out = t_in + L / speed
        if t_out <= t0:
            continue
        qa, qda, pa = _damped_sine_then_free(-force / m_modal, w, zeta, om, t_in, t_out, t0, times)
        q, qd, p = q + qa, qd + qda, p + pa
    qdd = p - 2 * zeta * w[:, None] * qd - (w * w)[:, None] * q
    phi = np.sin(j * np.pi * x_out / L)
    return phi @ q, phi @ qdd


def _damped_sine_then_free(A: float, w: np.ndarray, zeta: float, om: np.ndarray, t_in: float, t_out: float,
                           t0: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Modal coordinates under ``p = A sin(om (t - t_in))`` on [t_in, t_out], free after.

    ``q'' + 2 zeta w q' + w^2 q = p``, at rest at ``max(t_in, t0)``; closed form: the
    steady-state sine plus the damped homogeneous solution that starts it from rest, then
    free damped vibration from the state at ``t_out``. Returns q, q' and p, each of shape
    (n_modes, n_times); ``p`` includes both ends of [t_in, t_out].
    """
    w, om = (np.asarray(a, dtype=float)[:, None] for a in (w, om))
    wd = w * np.sqrt(1.0 - zeta * zeta)
    sigma = zeta * w
    t_a = max(t_in, t0)
    phase = om * (t_a - t_in)
    a, b = w * w - om * om, 2 * zeta * w * om
    C, D = A * a / (a * a + b * b), -A * b / (a * a + b * b)
    # homogeneous part exp(-sigma tau) (E cos(wd tau) + F sin(wd tau)) with q(0) = q'(0) = 0
    E = -(C * np.sin(phase) + D * np.cos(phase))
    F = (sigma * E - C * om * np.cos(phase) + D * om * np.sin(phase)) / wd

    def forced(tau):
        arg, decay = om * tau + phase, np.exp(-sigma * tau)
        cw, sw = np.cos(wd * tau), np.sin(wd * tau)
        q = C * np.sin(arg) + D * np.cos(arg) + decay * (E * cw + F * sw)
        qd = C * om * np.cos(arg) - D * om * np.sin(arg) \
            + decay * ((wd * F - sigma * E) * cw - (wd * E + sigma * F) * sw)
        return q, qd

    tt = t[None, :]
    q, qd = forced(np.clip(tt - t_a, 0.0, t_out - t_a))
    q1, qd1 = forced(np.full((1, 1), t_out - t_a))
    s = np.maximum(tt - t_out, 0.0)
    decay, cw, sw = np.exp(-sigma * s), np.cos(wd * s), np.sin(wd * s)
    free_q = decay * (q1 * cw + (qd1 + sigma * q1) / wd * sw)
    free_qd = decay * (qd1 * cw - (w * w * q1 + sigma * qd1) / wd * sw)
    after = tt > t_out
    before = tt < t_a
    q = np.where(after, free_q, np.where(before, 0.0, q))
    qd = np.where(after, free_qd, np.where(before, 0.0, qd))
    on = (tt >= t_in) & (tt <= t_out)
    p = np.where(on, A * np.sin(om * (tt - t_in)), 0.0)
    return q, qd, p * np.ones_like(w)


def _forced_then_free(A: np.ndarray, w: np.ndarray, Om: np.ndarray, t_in: float, t_out: float,
                      t: np.ndarray) -> np.ndarray:
    """Undamped modal coordinates under p(t) = A sin(Om (t - t_in)) on [t_in, t_out], at rest
    before, free vibration after (closed form); shape (n_modes, n_times)."""
    A, w, Om = (np.asarray(a, dtype=float)[:, None] for a in (A, w, Om))
    tau = np.clip(t[None, :] - t_in, 0.0, t_out - t_in)
    c = A / (w * w - Om * Om)
    q = c * (np.sin(Om * tau) - Om / w * np.sin(w * tau))
    qd = c * Om * (np.cos(Om * tau) - np.cos(w * tau))
    after = np.maximum(t[None, :] - t_out, 0.0)
    return q * np.cos(w * after) + qd / w * np.sin(w * after)


def modal_bending_torsion(L: float, EI: float, mu: float, GJ: float, Im: float, f_max: float, speed: float,
                          starts: np.ndarray, offsets_y: np.ndarray, forces_up: np.ndarray, times: np.ndarray,
                          x_out: float, y_out: float) -> tuple[np.ndarray, np.ndarray]:
    """Deflection (m, up) at (x_out, y_out) and twist (rad) at x_out of a simply supported
    beam with fork supports under constant vertical forces moving at ``speed`` along lines
    at lateral offsets, by closed-form modal superposition (undamped, from rest).

    Bending modes ``sin(j pi x / L)``, ``w_j = (j pi / L)^2 sqrt(EI / mu)``; St. Venant torsion
    modes ``sin(i pi x / L)``, ``w_i = (i pi / L) sqrt(GJ / Im)``; every mode of either kind
    up to ``f_max`` Hz. A force F at lateral offset e loads bending mode j with F sin(j pi x/L)
    per modal mass mu L / 2 and torsion mode i with the torque F e per modal inertia Im L / 2;
    a point at y sees ``w + twist * y`` (twist about +x, right-handed).

    Parameters
    ----------
    starts : ndarray
        Position of each force at t = 0 (m along the beam; < 0: not yet on it).
    offsets_y : ndarray
        Lateral offset of each force, m.
    forces_up : ndarray
        Force on the bridge, N, z up (weight < 0).
    """
    uz = np.zeros(times.size)
    twist = np.zeros(times.size)
    for kind in ("bending", "torsion"):
        if kind == "bending":
            j = np.arange(1, int(np.sqrt(2 * np.pi * f_max / (np.pi / L) ** 2 / np.sqrt(EI / mu))) + 2)
            w = (j * np.pi / L) ** 2 * np.sqrt(EI / mu)
        else:
            j = np.arange(1, int(2 * np.pi * f_max / (np.pi / L) / np.sqrt(GJ / Im)) + 2)
            w = j * np.pi / L * np.sqrt(GJ / Im)
        keep = w <= 2 * np.pi * f_max
        j, w = j[keep], w[keep]
        Om = j * np.pi * speed / L
        phi = np.sin(j * np.pi * x_out / L)
        for x0, e, F in zip(starts, offsets_y, forces_up):
            A = 2 * F / (mu * L) if kind == "bending" else 2 * F * e / (Im * L)
            q = _forced_then_free(np.full(j.size, A), w, Om, -x0 / speed, (L - x0) / speed, times)
            if kind == "bending":
                uz += phi @ q
            else:
                twist += phi @ q
    return uz + y_out * twist, twist
