"""A modal basis that represents a local load on a long viaduct: component modes per span.

The lowest global modes of a viaduct of many equal spans crowd into one narrow band
(1250 spans of 25 m: the first 1250 modes within 7 % of 4.09 Hz, each spread over
the whole viaduct), so a load on one span excites hundreds of them and any
affordable number of them misses its local deflection. This module builds the
Craig-Bampton basis instead (Craig and Bampton, AIAA J. 6(7), 1968):

* **components**: every span of the window (``spans = [first, last]``, default all)
  is one component; the spans before and after the window are one component each;
* **interface DOFs**: the free DOFs of the support nodes between two components
  (a pinned support's rotation, an elastic support's deflection too);
* **fixed-interface modes**: per window span, its lowest eigenmodes with every
  interface DOF held (``modes_per_span`` of them and/or those below
  ``max_frequency``); the components outside the window keep none;
* **constraint modes**: per interface DOF, the static deflection of the structure
  under a unit value of that DOF with every other interface DOF held. They are local
  to the two adjacent components; outside the window they are the exact static
  condensation of the whole remaining viaduct onto the window's end supports.

The basis ``T`` is sparse (each column lives on one or two components). The reduced
pencil ``T^T K T``, ``T^T M T`` is solved completely (dense): its eigenvectors ``Z``
give Ritz vectors ``V = T Z`` that are M-orthonormal and K-orthogonal, i.e.
decoupled modes with frequencies. They go through the ordinary modal pipeline
(shapes on the paths, damping, static correction modes, both bridge backends)
unchanged; ``vbi modes`` labels them ``ritz``.

What the basis holds: the static deflection of any load on the window's spans
exactly (constraint modes and fixed-interface modes span the statics of each span
once a few fixed-interface modes are kept), and its dynamics up to about the
per-span cut-off. Loads outside the window are not represented (``vbi modes``
shows the static-deflection error along the path there).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import threadpool_limits

from bridge_fmu.reduction.eigen import SlicingError, dense_lowest_pairs, lowest_eigenpairs
from bridge_fmu.spec.basis import ComponentOptions
from bridge_fmu.spec.properties import ModelError

#: Components up to this many DOFs are solved densely.
DENSE_COMPONENT_DOFS = 1500
#: The reduced pencil is solved densely: at most this many basis vectors ...
MAX_BASIS = 4000
#: ... and at most this many entries of the Ritz vectors (n_dofs x basis size, 8 bytes each).
MAX_RITZ_ENTRIES = 2.5e8
#: Relative tolerance of a support node's coordinate against a span end.
NODE_TOL = 1e-9


def beam_partition(fe, window: tuple | None) -> np.ndarray:
    """Component number of every free DOF of a beam model; -1 for interface DOFs.

    Components 0 .. w-1 are the window's spans in order, w the spans before the
    window, w + 1 the spans after it (either may be empty).
    """
    if fe.flexural_rigidity is None or not fe.paths or not hasattr(fe.paths[0], "x"):
        raise ModelError("a component basis needs a beam model (spans and nodes)")
    ends = np.array([a for a, _, _ in fe.flexural_rigidity] + [fe.flexural_rigidity[-1][1]])
    n_spans = ends.size - 1
    first, last = window if window is not None else (1, n_spans)
    if not 1 <= first <= last <= n_spans:
        raise ModelError(f"the window spans {first} .. {last} are not within the beam's spans 1 .. {n_spans}")
    w = last - first + 1

    def comp_of_span(sp_i: np.ndarray) -> np.ndarray:         # 0-based spans -> components
        c = sp_i - (first - 1)
        return np.where(sp_i < first - 1, w, np.where(sp_i > last - 1, w + 1, c))

    x = np.asarray(fe.paths[0].x, dtype=float)
    xd = x[np.array([lab[0] for lab in fe.dof_labels], dtype=int) - 1]      # each DOF's node coordinate
    j = np.clip(np.searchsorted(ends, xd), 1, n_spans)
    end = np.where(np.abs(xd - ends[j - 1]) <= np.abs(xd - ends[j]), j - 1, j)   # the nearest span end
    at_support = np.abs(xd - ends[end]) <= NODE_TOL * max(ends[-1], 1.0)
    span = np.clip(np.searchsorted(ends, xd, side="right") - 1, 0, n_spans - 1)
    before = comp_of_span(np.maximum(end - 1, 0))       # components on either side of a support
    after = comp_of_span(np.minimum(end, n_spans - 1))
    return np.where(at_support, np.where(before != after, -1, after), comp_of_span(span))


def _component_eigen(K: sp.spmatrix, M: sp.spmatrix, modes: int | None, limit: float | None
                     ) -> tuple[np.ndarray, np.ndarray]:
    """The lowest eigenpairs of one component (interface held), mass-normalised."""
    n = K.shape[0]
    want = n if modes is None else min(modes, n)
    if want == 0 or n == 0:
        return np.zeros(0), np.zeros((n, 0))
    if n <= DENSE_COMPONENT_DOFS:
        Kd, Md = K.toarray(), M.toarray()
        try:
            w2, V = dense_lowest_pairs(Kd, Md, want, limit)
        except la.LinAlgError:             # massless DOFs (lumped mass): the inverse problem
            w2, V = dense_lowest_pairs(Kd, Md, want, limit, mass_definite=False)
    else:
        try:
            w2, V, _ = lowest_eigenpairs(K, M, want, limit)
        except SlicingError as exc:
            raise ModelError(f"component eigenproblem: {exc}") from None
    mm = np.einsum("ij,ij->j", V, M @ V)
    return w2, V / np.sqrt(mm)


def craig_bampton(K: sp.spmatrix, M: sp.spmatrix, comp: np.ndarray, modes: dict, limit: float | None
                  ) -> sp.csc_matrix:
    """The Craig-Bampton basis ``T`` (n x m, sparse): fixed-interface modes, then constraint modes.

    Parameters
    ----------
    K, M : sparse, shape (n, n)
    comp : ndarray of int, shape (n,)
        Component of every DOF, -1 for interface DOFs.
    modes : dict
        Fixed-interface modes per component (absent or 0: none, static condensation only).
    limit : float, optional
        Upper bound of the fixed-interface eigenvalues, (rad/s)^2.
    """
    with threadpool_limits(limits=1, user_api="blas"):     # many small dense problems: threads only spin
        return _craig_bampton(sp.csr_matrix(K), sp.csr_matrix(M), comp, modes, limit)


def _craig_bampton(K, M, comp, modes, limit):
    bnd = np.nonzero(comp < 0)[0]
    rows, cols, vals = [], [], []
    n_cols = 0
    # constraint modes: column j (interface DOF bnd[j]) holds 1 there and -K_cc^-1 K_cb e_j in each component c
    psi_rows, psi_cols, psi_vals = [bnd], [np.arange(bnd.size)], [np.ones(bnd.size)]
    bnd_index = -np.ones(K.shape[0], dtype=np.int64)
    bnd_index[bnd] = np.arange(bnd.size)
    order = np.argsort(comp, kind="stable")                   # the DOFs of each component, ascending
    starts = np.searchsorted(comp[order], np.arange(comp.max() + 2))
    for c in range(int(comp.max()) + 1):
        idx = order[starts[c]:starts[c + 1]]
        if idx.size == 0:
            continue
        contiguous = idx[-1] - idx[0] + 1 == idx.size
        R = K[idx[0]:idx[-1] + 1] if contiguous else K[idx]     # the component's rows (slices are cheap)
        Kcc = (R[:, idx[0]:idx[-1] + 1] if contiguous else R[:, idx]).tocsc()
        Rc = R.tocoo()
        on_bnd = bnd_index[Rc.col] >= 0
        touched, local = np.unique(bnd_index[Rc.col[on_bnd]], return_inverse=True)
        if touched.size:
            rhs = np.zeros((idx.size, touched.size))
            np.add.at(rhs, (Rc.row[on_bnd], local), Rc.data[on_bnd])
            if idx.size <= DENSE_COMPONENT_DOFS:
                X = -la.solve(Kcc.toarray(), rhs, assume_a="sym")
            else:
                X = -spla.splu(Kcc).solve(rhs)
            X[np.abs(X) < 1e-300] = 0.0
            r, cc = np.nonzero(X)
            psi_rows.append(idx[r])
            psi_cols.append(touched[cc])
            psi_vals.append(X[r, cc])
        k = modes.get(c, 0)
        if k or (k is None and limit is not None):
            Mr = M[idx[0]:idx[-1] + 1] if contiguous else M[idx]
            w2, V = _component_eigen(Kcc, (Mr[:, idx[0]:idx[-1] + 1] if contiguous else Mr[:, idx]).tocsc(), k, limit)
            r, cc = np.nonzero(V)
            rows.append(idx[r])
            cols.append(n_cols + cc)
            vals.append(V[r, cc])
            n_cols += V.shape[1]
    rows += [np.concatenate(psi_rows)]
    cols += [n_cols + np.concatenate(psi_cols)]
    vals += [np.concatenate(psi_vals)]
    m = n_cols + bnd.size
    return sp.csc_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(K.shape[0], m))


def component_basis(fe, options: ComponentOptions) -> tuple[np.ndarray, np.ndarray]:
    """Ritz pairs of a beam's component basis: (w2 ascending, V with ``V^T M V = I``).

    Raises
    ------
    ModelError
        The window is off the beam, the basis is too large for the dense reduced
        problem, or the reduced mass matrix is singular.
    """
    comp = beam_partition(fe, options.spans)
    n_window = int(comp.max()) + 1 if options.spans is None else options.spans[1] - options.spans[0] + 1
    modes = {c: options.modes_per_span for c in range(n_window)}
    limit = (2 * np.pi * options.max_frequency) ** 2 if options.max_frequency is not None else None
    T = craig_bampton(fe.K, fe.M, comp, modes, limit)
    m, n = T.shape[1], T.shape[0]
    if m == 0:
        raise ModelError(f"the component basis is empty: no fixed-interface mode (modes_per_span = "
                         f"{options.modes_per_span}, max_frequency = {options.max_frequency} Hz) and no interface "
                         "DOF between components (a single span): keep modes_per_span >= 1 or raise max_frequency")
    if m > MAX_BASIS or m * n > MAX_RITZ_ENTRIES:
        raise ModelError(f"the component basis has {m} vectors of {n} DOFs (more than {MAX_BASIS} vectors or "
                         f"{MAX_RITZ_ENTRIES:.3g} entries): choose a window of spans around the load "
                         "(component.spans) or fewer modes per span")
    Kr = (T.T @ (fe.K @ T)).toarray()
    Mr = (T.T @ (fe.M @ T)).toarray()
    try:
        w2, Z = la.eigh(0.5 * (Kr + Kr.T), 0.5 * (Mr + Mr.T))
    except la.LinAlgError:
        raise ModelError("the component basis has a singular reduced mass matrix (massless basis vectors): "
                         "use mass_model = 'consistent'") from None
    V = np.asarray(T @ Z)
    return w2, V / np.sqrt(np.einsum("ij,ij->j", V, fe.M @ V))
