r"""Implicit time integration of ``M a + C v + K u = f(t)``: Newmark and generalized-alpha.

One step of size h from (u, v, a) at t_n (Chung & Hulbert's generalized-alpha; with
``alpha_m = alpha_f = 0`` the Newmark family, ``beta = 1/4, gamma = 1/2`` the average
acceleration rule)::

    M a_{n+1-am} + C v_{n+1-af} + K u_{n+1-af} = f_{n+1-af},     x_{n+1-a} = (1 - a) x_{n+1} + a x_n
    u_{n+1} = u_n + h v_n + h^2 ((1/2 - beta) a_n + beta a_{n+1})
    v_{n+1} = v_n + h ((1 - gamma) a_n + gamma a_{n+1})

Eliminating u_{n+1} and v_{n+1} leaves one linear system for a_{n+1} with the matrix

    S = (1 - am) M + (1 - af) gamma h C + (1 - af) beta h^2 K,

factorised once per step size (sparse LU) and reused: a step costs three sparse
products and one pair of triangular solves. The average acceleration rule is
unconditionally stable and adds no numerical damping; its period error is
``(w h)^2 / 12``. Generalized-alpha with spectral radius ``rho_inf < 1`` damps
frequencies far above ``1 / h`` and keeps second-order accuracy.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


@dataclass(frozen=True)
class NewmarkMethod:
    """Parameters of a generalized-alpha method (Newmark when alpha_m = alpha_f = 0)."""

    name: str
    beta: float
    gamma: float
    alpha_m: float = 0.0
    alpha_f: float = 0.0


def generalized_alpha(rho_inf: float) -> NewmarkMethod:
    """Chung-Hulbert generalized-alpha with high-frequency spectral radius ``rho_inf`` in [0, 1]."""
    if not 0.0 <= rho_inf <= 1.0:
        raise ValueError(f"rho_inf must be in [0, 1], got {rho_inf!r}")
    am = (2.0 * rho_inf - 1.0) / (rho_inf + 1.0)
    af = rho_inf / (rho_inf + 1.0)
    return NewmarkMethod(f"generalized_alpha(rho_inf={rho_inf:g})", 0.25 * (1.0 - am + af) ** 2, 0.5 - am + af, am, af)


#: Named methods; generalized-alpha takes its spectral radius (see :func:`generalized_alpha`).
METHODS = {
    "average_acceleration": NewmarkMethod("average_acceleration", 0.25, 0.5),
    "linear_acceleration": NewmarkMethod("linear_acceleration", 1.0 / 6.0, 0.5),
}


@dataclass(frozen=True)
class StepMatrices:
    """The system matrices and the factorised step matrix for one step size.

    Attributes
    ----------
    h : float
        Step size, s.
    method : NewmarkMethod
    M, C, K : scipy.sparse.csr_matrix, shape (n, n)
    lu : scipy.sparse.linalg.SuperLU
        Factorisation of the step matrix S.
    """

    h: float
    method: NewmarkMethod
    M: sp.csr_matrix
    C: sp.csr_matrix | None
    K: sp.csr_matrix
    lu: object

    @staticmethod
    def factorise(M: sp.spmatrix, C: sp.spmatrix | None, K: sp.spmatrix, h: float,
                  method: NewmarkMethod) -> StepMatrices:
        """Factorise the step matrix of ``method`` for step size ``h`` (s)."""
        if not h > 0:
            raise ValueError(f"step size must be > 0, got {h!r}")
        m = method
        S = (1.0 - m.alpha_m) * M + (1.0 - m.alpha_f) * m.beta * h * h * K
        if C is not None:
            S = S + (1.0 - m.alpha_f) * m.gamma * h * C
        lu = spla.splu(sp.csc_matrix(S))
        return StepMatrices(h, m, sp.csr_matrix(M), None if C is None else sp.csr_matrix(C), sp.csr_matrix(K), lu)


def newmark_step(u: np.ndarray, v: np.ndarray, a: np.ndarray, f0: np.ndarray, f1: np.ndarray,
                 mats: StepMatrices) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Advance one step of size ``mats.h``.

    Parameters
    ----------
    u, v, a : ndarray, shape (n,)
        Displacements (m, rad), velocities and accelerations at the start of the step.
    f0, f1 : ndarray, shape (n,)
        Load vectors (N, N m) at the start and at the end of the step.
    mats : StepMatrices
        From :meth:`StepMatrices.factorise` for this step size.

    Returns
    -------
    u, v, a : ndarray, shape (n,)
        At the end of the step.
    """
    m, h = mats.method, mats.h
    am, af = m.alpha_m, m.alpha_f
    u_pred = u + h * v + (h * h * (0.5 - m.beta)) * a
    v_pred = v + (h * (1.0 - m.gamma)) * a
    rhs = (1.0 - af) * f1 + af * f0 - mats.K @ ((1.0 - af) * u_pred + af * u)
    if am:
        rhs -= am * (mats.M @ a)
    if mats.C is not None:
        rhs -= mats.C @ ((1.0 - af) * v_pred + af * v)
    a1 = mats.lu.solve(rhs)
    return u_pred + (m.beta * h * h) * a1, v_pred + (m.gamma * h) * a1, a1


def initial_acceleration(M: sp.spmatrix, C: sp.spmatrix | None, K: sp.spmatrix, u: np.ndarray,
                         v: np.ndarray, f: np.ndarray) -> np.ndarray:
    """``a = M^-1 (f - C v - K u)`` on the DOFs that carry mass (zero on massless DOFs).

    Massless DOFs (lumped mass: rotations) have no acceleration of their own at the
    start; the first step sets theirs from the step equations.
    """
    r = f - K @ u
    if C is not None:
        r = r - C @ v
    M = sp.csr_matrix(M)
    massive = np.asarray(abs(M).sum(axis=1)).ravel() > 0
    a = np.zeros_like(r)
    if massive.any():
        idx = np.nonzero(massive)[0]
        a[idx] = spla.splu(sp.csc_matrix(M[idx][:, idx])).solve(r[idx])
    return a
