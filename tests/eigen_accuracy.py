"""How closely two eigensolutions of one model can agree: the tolerance of tests that solve a
model twice (in other units, or with the sparse solver against the dense one).

Neither path of :func:`bridge_fmu.reduction.modal.solve_eigenmodes` promises more than round-off of
the largest eigenvalue:

- the dense path (``n <= DENSE_MAX_DOFS``) is LAPACK's generalised symmetric eigensolver,
  not an iteration with a convergence tolerance: it reduces ``K phi = w2 M phi`` with the
  Cholesky factor of M to a symmetric matrix C (norm ``w2_max``) and solves that backward
  stably, so by Weyl's theorem ``|dw2_i| <= p(n) eps w2_max``, a relative error of
  ``p(n) eps w2_max / w2_i`` that grows towards the lowest mode;
- the sparse path (spectrum slicing, :mod:`bridge_fmu.reduction.eigen`) runs ARPACK with ``tol = 0``
  (converged to machine precision) on the shift-inverted operator, whose LU factors of
  ``K - sigma M`` carry the same ``eps w2_max`` in absolute terms. (The substructured solver
  of models from ``eigen_substructure.MIN_DOFS`` DOFs stops at a residual ``RESIDUAL_TOL``
  instead; no test model here is that large.)

Two solves of one model differ by up to the sum of their errors, and a frequency
``f = sqrt(w2) / (2 pi)`` by half the relative error of w2. A bit-identical result is
not promised at all: K and M in other units, another BLAS kernel or thread count, or the
other path each change the round-off. The observed differences (the ANSYS file in
mm-t-s units, beams and a grillage sparse against dense) are 0.15 to 0.55 of
``eps w2_max / w2_i``; ``ROUND_OFF_FACTOR`` stands for LAPACK's p(n) (a small multiple
in practice) with room to spare.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as la

#: p(n) of the bound above per solve: a modest multiple of eps w2_max (the observed errors are below 1).
ROUND_OFF_FACTOR = 8.0


def largest_eigenvalue(K, M) -> float:
    """w2_max of the pencil (K, M), dense (the test models are small)."""
    Kd = K.toarray() if hasattr(K, "toarray") else np.asarray(K)
    Md = M.toarray() if hasattr(M, "toarray") else np.asarray(M)
    n = Kd.shape[0]
    return float(la.eigh(Kd, Md, eigvals_only=True, subset_by_index=[n - 1, n - 1])[0])


def frequency_rtol(K, M, f_hz, solves: int = 2) -> np.ndarray:
    """Per mode relative tolerance for frequencies ``f_hz`` (Hz) of the pencil (K, M) computed
    ``solves`` times independently: ``solves * ROUND_OFF_FACTOR * eps * w2_max / w2_i / 2``."""
    w2 = (2.0 * np.pi * np.asarray(f_hz, dtype=float)) ** 2
    return solves * ROUND_OFF_FACTOR * np.finfo(float).eps * largest_eigenvalue(K, M) / w2 / 2.0


def assert_same_frequencies(f, f_ref, K, M, solves: int = 2) -> None:
    """``f`` and ``f_ref`` agree mode by mode within what the eigensolver guarantees."""
    f, f_ref = np.asarray(f, dtype=float), np.asarray(f_ref, dtype=float)
    assert f.shape == f_ref.shape, (f.shape, f_ref.shape)
    rtol = frequency_rtol(K, M, f_ref, solves)
    err = np.abs(f - f_ref) / f_ref
    assert np.all(err <= rtol), (err, rtol)
