"""The lowest eigenpairs of a large banded model by algebraic substructuring, checked by Sturm counts.

Spectrum slicing (:mod:`bridge_fmu.reduction.eigen`) spends most of its time in ARPACK's
orthogonalisation of long Lanczos vectors (memory-bound work on ~100 vectors of the
full length per slice). For models whose stiffness is banded in its own DOF order
(beams and viaducts: half-bandwidth 3), this module does what AMLS-type solvers do:

1. **Substructures.** The DOF range is cut into blocks of ``BLOCK_DOFS`` DOFs
   separated by ``bandwidth`` DOFs; with a half-bandwidth b no matrix entry couples two
   blocks, so the separators are the interface of a Craig-Bampton basis
   (:func:`bridge_fmu.reduction.component_modes.craig_bampton`): ``MODES_PER_BLOCK``
   fixed-interface modes per block plus the static constraint modes of the separators.
2. **Reduced problem.** Its lowest ``want + margin`` eigenpairs (sparse, a few
   thousand DOFs: spectrum slicing) give a subspace of the model's lowest modes.
3. **Refinement.** Shift-invert subspace iteration at a shift just below the lowest
   Ritz value (one factorisation, block solves) with Rayleigh-Ritz, until every kept
   pair's relative residual ``|K v - w2 M v| / |K v|`` is below ``RESIDUAL_TOL``
   (at most ``MAX_ITERATIONS``).
4. **Check.** A Sturm count just above the last kept eigenvalue must equal the number
   kept: no mode below it is missed.

If the model is not banded enough, a check fails or the iteration does not
converge, :func:`substructured_eigenpairs` returns None and the caller slices the
spectrum as before.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from bridge_fmu.reduction.component_modes import craig_bampton
from bridge_fmu.reduction.eigen import SlicingError, _just_above, _lowest_eigenpairs, _Pencil

#: Models from this many DOFs on are tried (below, slicing is fast anyway).
MIN_DOFS = 20_000
#: Largest half-bandwidth (in the model's DOF order) for which the DOF range is cut into blocks.
MAX_BANDWIDTH = 16
#: DOFs per block and fixed-interface modes per block.
BLOCK_DOFS = 120
MODES_PER_BLOCK = 4
#: Accepted relative residual of a kept eigenpair, and the most refinement iterations.
RESIDUAL_TOL = 1e-5
MAX_ITERATIONS = 6


def _scaled(A: sp.spmatrix, d: np.ndarray) -> sp.csr_matrix:
    c = A.tocoo()
    return sp.csr_matrix((c.data * d[c.row] * d[c.col], (c.row, c.col)), shape=A.shape)


def substructured_eigenpairs(K: sp.spmatrix, M: sp.spmatrix, want: int, limit: float | None = None
                             ) -> tuple[np.ndarray, np.ndarray, dict] | None:
    """The lowest ``want`` eigenpairs (or those below ``limit``, the fewer), or None where this method
    does not apply or does not converge.

    Returns
    -------
    w2, V, info
        As :func:`bridge_fmu.reduction.eigen.lowest_eigenpairs` (V not yet mass-normalised); ``info`` holds
        ``method = "substructured"``, ``blocks``, ``reduced_dofs``, ``iterations``, ``residual``
        (the largest relative residual) and ``sturm_check``.
    """
    n = K.shape[0]
    if n < MIN_DOFS:
        return None
    coo = sp.coo_matrix(K)
    bw = int(np.max(np.abs(coo.row - coo.col))) if coo.nnz else 0
    if bw == 0 or bw > MAX_BANDWIDTH or np.any(coo.data[coo.row == coo.col] <= 0):
        return None
    with threadpool_limits(limits=1, user_api="blas"):
        try:
            return _solve(K, M, want, limit, bw)
        except (SlicingError, RuntimeError, la.LinAlgError):
            return None


def _solve(K, M, want, limit, bw):
    n = K.shape[0]
    d = 1.0 / np.sqrt(K.diagonal())
    Ks, Ms = _scaled(K, d), _scaled(M, d)
    pencil = _Pencil(K, M)                     # the same scaled pencil, for Sturm counts
    if limit is not None:
        want = min(want, pencil.count(limit))
        if want == 0:
            return None
    pos = np.arange(n) % (BLOCK_DOFS + bw)
    comp = np.where(pos < BLOCK_DOFS, np.arange(n) // (BLOCK_DOFS + bw), -1)
    n_blocks = int(comp.max()) + 1
    T = craig_bampton(Ks, Ms, comp, {c: MODES_PER_BLOCK for c in range(n_blocks)}, None)
    p = min(want + max(20, want // 5), T.shape[1] - 2)
    if p < want:
        return None
    Kr, Mr = sp.csr_matrix(T.T @ (Ks @ T)), sp.csr_matrix(T.T @ (Ms @ T))
    w2r, Z, _ = _lowest_eigenpairs(Kr, Mr, p, None)
    X = np.asarray(T @ Z)
    sigma = 0.98 * float(w2r[0])               # below the lowest eigenvalue (Ritz values are upper bounds)
    if pencil.count(sigma) != 0:
        return None
    lu = spla.splu(sp.csc_matrix(Ks - sigma * Ms))
    residual = np.inf
    for it in range(1, MAX_ITERATIONS + 1):  # noqa: B007 (the count is reported after the loop)
        rhs = np.asarray(Ms @ X)
        X = lu.solve(rhs)
        scale = 1.0 / np.linalg.norm(X, axis=0)   # columns of one scale: well-conditioned Gram matrices
        X *= scale
        MX = np.asarray(Ms @ X)
        A, B = X.T @ (rhs * scale + sigma * MX), X.T @ MX     # K X = M X_old + sigma M X: no K product
        w2, Y = la.eigh(0.5 * (A + A.T), 0.5 * (B + B.T))
        X = X @ Y
        V = X[:, :want]
        KV = Ks @ V
        residual = float(np.max(np.linalg.norm(KV - (Ms @ V) * w2[:want], axis=0) / np.linalg.norm(KV, axis=0)))
        if residual <= RESIDUAL_TOL:
            break
    else:
        return None
    w2 = w2[:want]
    if limit is not None and w2[-1] > limit:
        return None
    check = pencil.count(_just_above(w2[-1]))
    if check != want:
        return None
    info = {"method": "substructured", "blocks": n_blocks, "reduced_dofs": T.shape[1], "iterations": it,
            "residual": residual, "factorisations": pencil.factorisations + 1, "sturm_check": check}
    return w2, d[:, None] * V, info
