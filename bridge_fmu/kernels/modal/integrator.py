r"""Exact discrete transition of decoupled modal equations under a linear load.

Each mass-normalised mode obeys

    q'' + 2 zeta w q' + w^2 q = p(t),    p(t) = p0 + (p1 - p0) (t - t_n) / h

on [t_n, t_n + h]. Its exact solution is linear in the start state and in the two
load values,

    [q, q']_{n+1} = A [q, q']_n + c0 p0 + c1 p1,

with coefficients that depend only on (w, zeta, h). They are computed here once per
step size and applied with a few vectorised multiply-adds per step.

Two formulas, each used where it is accurate to a few ulps:

* ``theta = w h`` small (``theta <= 0.5`` and ``2 zeta theta <= 1``, rigid-body
  modes ``w = 0`` included): the power series of the exponential of the augmented
  (state, load, load rate) system in dimensionless form. All its terms are of one
  order, so nothing cancels however small ``theta`` is.
* otherwise: the closed form (homogeneous transition plus a polynomial particular
  solution), written with ``sin(x)/x`` and ``sinh(x)/x`` so that zeta = 1 is not a
  special case, and with the exponentials combined before they are evaluated so
  that strongly overdamped modes at huge ``theta`` neither overflow nor lose digits.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Limits of the series branch (see module docstring).
SERIES_THETA_MAX = 0.5
SERIES_DAMPING_THETA_MAX = 1.0
#: Terms of the exponential series; the augmented matrix has norm <= 1.6 there.
SERIES_TERMS = 32


@dataclass(frozen=True)
class ModalCoefficients:
    """Transition coefficients of every mode for one step size.

    Attributes
    ----------
    h : float
        Step size, s.
    a11, a12, a21, a22 : ndarray, shape (n_modes,)
        Homogeneous transition matrix (units s, 1/s where they apply).
    c0q, c0v, c1q, c1v : ndarray, shape (n_modes,)
        Response of (q, q') to the load at the start (c0) and at the end (c1).
    """

    h: float
    a11: np.ndarray
    a12: np.ndarray
    a21: np.ndarray
    a22: np.ndarray
    c0q: np.ndarray
    c0v: np.ndarray
    c1q: np.ndarray
    c1v: np.ndarray


def modal_coefficients(omega: np.ndarray, zeta: np.ndarray, h: float) -> ModalCoefficients:
    """Exact transition coefficients for a load linear over the step.

    Parameters
    ----------
    omega : ndarray, shape (n_modes,)
        Circular natural frequencies, rad/s (0 for rigid-body modes).
    zeta : ndarray, shape (n_modes,)
        Damping ratios (any value >= 0).
    h : float
        Step size, s (> 0).

    Returns
    -------
    ModalCoefficients
    """
    omega = np.asarray(omega, dtype=float)
    zeta = np.broadcast_to(np.asarray(zeta, dtype=float), omega.shape)
    if not h > 0:
        raise ValueError(f"step size must be > 0, got {h!r}")
    theta = omega * h
    series = (theta <= SERIES_THETA_MAX) & (2.0 * zeta * theta <= SERIES_DAMPING_THETA_MAX)
    out = np.empty((8, omega.size))
    if series.any():
        out[:, series] = _series(theta[series], zeta[series], h)
    if (~series).any():
        out[:, ~series] = _closed_form(omega[~series], zeta[~series], h)
    return ModalCoefficients(h, *out)


def _series(theta: np.ndarray, zeta: np.ndarray, h: float) -> np.ndarray:
    # Dimensionless augmented state z = [q, q' h, p h^2, p' h^3], dz/d(t/h) = G z.
    n = theta.size
    G = np.zeros((n, 4, 4))
    G[:, 0, 1] = 1.0
    G[:, 1, 0] = -theta * theta
    G[:, 1, 1] = -2.0 * zeta * theta
    G[:, 1, 2] = 1.0
    G[:, 2, 3] = 1.0
    E = np.broadcast_to(np.eye(4), (n, 4, 4)).copy()
    term = E.copy()
    for k in range(1, SERIES_TERMS + 1):
        term = term @ G / k
        E += term
    h2 = h * h
    return np.stack([
        E[:, 0, 0], E[:, 0, 1] * h, E[:, 1, 0] / h, E[:, 1, 1],
        (E[:, 0, 2] - E[:, 0, 3]) * h2, (E[:, 1, 2] - E[:, 1, 3]) * h,
        E[:, 0, 3] * h2, E[:, 1, 3] * h,
    ])


def _sinc(x: np.ndarray) -> np.ndarray:
    return np.sinc(x / np.pi)


def _sinhc(x: np.ndarray) -> np.ndarray:
    small = x < 1e-3
    xs = np.where(small, 1.0, x)
    x2 = x * x
    return np.where(small, 1.0 + x2 / 6.0 + x2 * x2 / 120.0, np.sinh(np.minimum(xs, 700.0)) / xs)


def _closed_form(omega: np.ndarray, zeta: np.ndarray, h: float) -> np.ndarray:
    theta = omega * h
    zt = zeta * theta
    disc = 1.0 - zeta * zeta
    x = theta * np.sqrt(np.abs(disc))
    under = disc >= 0.0
    # e^{-zeta theta} * C and e^{-zeta theta} * S with C = cos x | cosh x, S = sin x / x | sinh x / x
    EC = np.empty_like(theta)
    ES = np.empty_like(theta)
    u = under
    EC[u] = np.exp(-zt[u]) * np.cos(x[u])
    ES[u] = np.exp(-zt[u]) * _sinc(x[u])
    o = ~under
    if o.any():
        xo, zo = x[o], zt[o]
        near = xo < 0.1
        e_plus = np.exp(np.minimum(xo - zo, 0.0))   # x < zeta theta always for zeta > 1
        e_minus = np.exp(-xo - zo)
        ec = 0.5 * (e_plus + e_minus)
        es = np.where(near, np.exp(-zo) * _sinhc(np.where(near, xo, 0.0)),
                      (e_plus - e_minus) / (2.0 * np.where(near, 1.0, xo)))
        ec = np.where(near, np.exp(-zo) * np.cosh(np.where(near, xo, 0.0)), ec)
        EC[o] = ec
        ES[o] = es
    a11 = EC + zt * ES
    a12 = h * ES
    a21 = -omega * theta * ES
    a22 = EC - zt * ES
    w2 = omega * omega
    # particular solution q_p = a + b t for p = p0 + r t: b = r / w^2, a = p0 / w^2 - 2 zeta r / w^3
    u_q = (1.0 - a11) / w2
    u_v = -a21 / w2
    w_q = -2.0 * zeta / (w2 * omega) * (1.0 - a11) + (h - a12) / w2
    w_v = -2.0 * zeta / (w2 * omega) * (-a21) + (1.0 - a22) / w2
    c1q, c1v = w_q / h, w_v / h
    return np.stack([a11, a12, a21, a22, u_q - c1q, u_v - c1v, c1q, c1v])


def modal_step(q: np.ndarray, qd: np.ndarray, p0: np.ndarray, p1: np.ndarray,
               coeffs: ModalCoefficients) -> tuple[np.ndarray, np.ndarray]:
    """Advance all modes over one step, exactly for a load linear in time.

    Parameters
    ----------
    q, qd : ndarray, shape (n_modes,)
        Modal coordinates and velocities at the start of the step.
    p0, p1 : ndarray, shape (n_modes,)
        Generalized forces (per unit modal mass) at the start and end of the step.
    coeffs : ModalCoefficients
        From :func:`modal_coefficients` for this step size.

    Returns
    -------
    q, qd : ndarray, shape (n_modes,)
        At the end of the step.
    """
    c = coeffs
    q1 = c.a11 * q
    q1 += c.a12 * qd
    q1 += c.c0q * p0
    q1 += c.c1q * p1
    qd1 = c.a21 * q
    qd1 += c.a22 * qd
    qd1 += c.c0v * p0
    qd1 += c.c1v * p1
    return q1, qd1
