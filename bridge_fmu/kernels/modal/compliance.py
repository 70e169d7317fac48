"""The contact compliance of the modal bridge over one interval (docs/interface.md, "Contact compliance of the bridge").

For the exact modal step ``q(t + H) = A [q, q'] + c0q p0 + c1q p1`` with
``p1 = Phi(s')^T Fz(t + H)`` and the outputs ``uz_k = Phi(s'_k) q(t + H)``, the
derivative of the deflections at the end of the interval with respect to the forces at
its end (their start values held) is ``C = Phi(s') diag(c1q) Phi(s')^T``; that of the
deflection rates ``duz_k = Phi(s'_k) q' + v'_k Phi'(s'_k) q`` is
``Cv = Phi(s') diag(c1v) Phi(s')^T + diag(v') Phi'(s') diag(c1q) Phi(s')^T``; with respect to
the forces at its start (their end values held) they are ``C0 = Phi(s') diag(c0q) Phi(s)^T``
and ``Cv0 = Phi(s') diag(c0v) Phi(s)^T + diag(v') Phi'(s') diag(c0q) Phi(s)^T``.
"""

from __future__ import annotations

import numpy as np


def predicted_positions(s: np.ndarray, v: np.ndarray, a: np.ndarray, h: float) -> np.ndarray:
    """Where the contacts are at the end of an interval of length h: ``s + v h + a h^2 / 2``
    (``s + v h`` bit for bit where a = 0). The one expression the step and the compliance use."""
    s1 = s + v * h
    if np.any(a != 0.0):
        s1 = np.where(a != 0.0, s1 + 0.5 * a * h * h, s1)
    return s1


def _dots(w: np.ndarray, p: np.ndarray) -> np.ndarray:
    """``M_kl = sum_j w_kj p_lj`` (both of shape (n_contacts, n_modes)) summed as ``vbi_dot``
    sums (bridge_fmu/native/bridge_core.c: two sequential partial sums, even and odd j, added
    at the end), as nm outer-product accumulations."""
    n_c, n_m = w.shape
    wt, pt = w.T.copy(), p.T.copy()
    even, odd, term = np.zeros((n_c, n_c)), np.zeros((n_c, n_c)), np.empty((n_c, n_c))
    for j in range(0, n_m - 1, 2):        # vbi_dot: s0 += a[j] b[j]; s1 += a[j+1] b[j+1]
        even += np.multiply.outer(wt[j], pt[j], out=term)
        odd += np.multiply.outer(wt[j + 1], pt[j + 1], out=term)
    if n_m % 2:
        even += np.multiply.outer(wt[-1], pt[-1], out=term)
    return even + odd


def contact_compliance(phi: np.ndarray, c1q: np.ndarray, on: np.ndarray) -> np.ndarray:
    """``Phi diag(c1q) Phi^T``, symmetric, in the operation order of the C twin
    (bridge_fmu/native/bridge_compliance.c, so both backends agree bit for bit):
    for l >= k, ``C_kl = sum_j (phi_kj c1q_j) phi_lj`` summed as ``vbi_dot`` sums (two
    sequential partial sums, even and odd j, added at the end), mirrored to ``C_lk``.

    Parameters
    ----------
    phi : ndarray, shape (n_contacts, n_modes)
        Mode shapes at the contacts' end positions, m.
    c1q : ndarray, shape (n_modes,)
        Response of q at the end of the step to the generalized force at its end
        (:class:`bridge_kernels.integrator.ModalCoefficients`), s^2.
    on : ndarray of bool, shape (n_contacts,)
        Which contacts are on the deck; the others get exactly zero rows and columns.

    Returns
    -------
    ndarray, shape (n_contacts, n_contacts)
        m/N; row k: the deflected contact, column l: the loaded contact.
    """
    upper = np.triu(_dots(phi * c1q, phi))
    C = upper + np.triu(upper, 1).T
    return np.where(on[:, None] & on[None, :], C, 0.0)


def start_compliance(phi: np.ndarray, c0q: np.ndarray, on: np.ndarray, phi0: np.ndarray,
                     on0: np.ndarray) -> np.ndarray:
    """``C0_kl = d uz_k(t + H) / d Fz_l(t) = sum_j (phi_kj c0q_j) phi0_lj`` (not symmetric), in the
    C twin's order; ``phi``, ``on`` at the end positions s', ``phi0``, ``on0`` at the start
    positions s (m/N)."""
    return np.where(on[:, None] & on0[None, :], _dots(phi * c0q, phi0), 0.0)


def velocity_compliance(phi: np.ndarray, dphi: np.ndarray, v1: np.ndarray, c1q: np.ndarray, c1v: np.ndarray,
                        on: np.ndarray, phi_l: np.ndarray | None = None, on_l: np.ndarray | None = None) -> np.ndarray:
    """``Cv_kl = d duz_k(t + H) / d Fz_l(t + H) = sum_j (phi_kj c1v_j + v1_k (dphi_kj c1q_j)) phi_lj``
    (not symmetric), in the C twin's order (one ``vbi_dot`` per k, l of the weighted row of k
    and the shape row of l). With ``phi_l``, ``on_l`` (the shapes at the start positions s) and
    the start coefficients c0q, c0v in place of c1q, c1v: ``Cv0 = d duz_k(t + H) / d Fz_l(t)``.

    Parameters
    ----------
    phi, dphi : ndarray, shape (n_contacts, n_modes)
        Mode shapes (m) and slopes (1/m) at the contacts' end positions.
    v1 : ndarray, shape (n_contacts,)
        Speeds at the end of the interval, ``v + a H``, m/s.
    c1q, c1v : ndarray, shape (n_modes,)
        Response of q and q' at the end of the step to the generalized force at its end.
    on : ndarray of bool, shape (n_contacts,)
        Which contacts are on the deck at the end; the others get zero rows and columns.

    Returns
    -------
    ndarray, shape (n_contacts, n_contacts)
        m/(N s); row k: the contact whose deflection rate, column l: the loaded contact.
    """
    if phi_l is None:
        phi_l, on_l = phi, on
    w = phi * c1v + v1[:, None] * (dphi * c1q)
    return np.where(on[:, None] & on_l[None, :], _dots(w, phi_l), 0.0)


def end_values(phi: np.ndarray, dphi: np.ndarray, v1: np.ndarray, q1: np.ndarray,
               qd1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``uz = Phi q1`` and ``duz = Phi q1' + v1 Phi' q1`` at the end positions (rows of
    contacts off the deck are zero in phi and dphi, so are their values)."""
    return phi @ q1, phi @ qd1 + v1 * (dphi @ q1)
