"""Support reactions of a beam from its modal model, by virtual work (Mueller-Breslau).

For a rigid restraint c, let D be the displacement field with a unit displacement of
DOF c, every other restrained DOF held and the free DOFs in static equilibrium,
``D_f = -K_ff^-1 K_fc``. Virtual work of the inertia, damping and applied forces
through D gives the reaction on the bridge (positive along +z or +x)::

    R_c = D^T M u''  +  D_f^T C_ff u'  -  D^T f(t)

exactly, with no truncation of the static part: ``D^T f`` is the static influence
line of the reaction, which is ``-D(s)`` along a path for a unit vertical force and
``-(D_u(s) - e D_w'(s))`` for a unit longitudinal force at height e above the axis
(:meth:`bridge_fmu.model.paths.HermitePath.longitudinal_shapes`). With the modes V
(``u = V q``, mass-normalised, modal damping ``C_ff V = M_ff V diag(2 zeta w)``) the
dynamic part is two rows on the modal accelerations and velocities. An elastic
vertical support (spring k) gives ``R = -k w`` there: a row on q.

A fork support's torque reaction ``support[i].Mx`` (N m about +x, on the bridge) comes
from the field of a unit twist there, the same way (Rz is the resultant vertical force
of a support).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from bridge_fmu.model.fe import FEModel


@dataclass(frozen=True)
class ReactionModel:
    """Rows and influence lines of the support reactions (n_r of them).

    Attributes
    ----------
    names : tuple of str
        Output names, ``support[i].Rz`` / ``support[i].Rx``.
    rows : ndarray, shape (3, n_r, n_modes)
        Rows on q, q' and q'' (N per unit modal coordinate, velocity, acceleration).
    fz : tuple of PathShapes
        Per path: reaction (N) of a unit vertical force at s, n_r columns.
    fx : tuple of PathShapes
        Per path: reaction (N) of a unit longitudinal force at s and the contact height.
    """

    names: tuple
    rows: np.ndarray
    fz: tuple
    fx: tuple


def reaction_model(fe: FEModel, V: np.ndarray, omega: np.ndarray, zeta: np.ndarray,
                   height: float = 0.0) -> ReactionModel:
    """The support reactions of a beam's modal model (``fe.restraints`` must be set).

    Parameters
    ----------
    V : ndarray, shape (n_dofs, n_modes)
        Mass-normalised modes over the free DOFs.
    omega, zeta : ndarray, shape (n_modes,)
    height : float
        Contact height above the beam axis, m (lever arm of longitudinal forces).
    """
    r, f = fe.restraints, reaction_fields(fe)
    n_m = V.shape[1]
    free = r.free
    Mf_V = r.M[:, free] @ V                         # (n_all, n_m)
    Mff_V = Mf_V[free]
    two_zw = 2.0 * zeta * omega
    rows = np.zeros((3, len(f.names), n_m))
    for j, k in enumerate(f.stiffness):
        if np.isinf(k):
            D = -f.fields[:, j]
            rows[2, j] = D @ Mf_V
            rows[1, j] = (D[free] @ Mff_V) * two_zw
        else:                                       # elastic: the spring's force on the bridge
            rows[0, j] = -k * V[f.position[j]]
    return ReactionModel(f.names, rows, *f.influence_lines(height))


@dataclass(frozen=True)
class ReactionFields:
    """The virtual displacement fields of the reactions, before any reduction.

    Attributes
    ----------
    names : tuple of str
        ``support[i].Rz`` / ``support[i].Rx``.
    fields : ndarray, shape (n_all, n_r)
        ``-D`` per rigid restraint (zero columns for elastic supports).
    stiffness : tuple of float
        ``inf`` for a rigid restraint, else the spring stiffness (N/m).
    position : tuple of int
        The restrained DOF's index among the free DOFs (elastic supports; -1 if restrained).
    paths : tuple of HermitePath
        The model's paths over all DOFs.
    """

    names: tuple
    fields: np.ndarray
    stiffness: tuple
    position: tuple
    paths: tuple

    def influence_lines(self, height: float = 0.0) -> tuple[tuple, tuple]:
        """Per path, the reactions of a unit vertical and of a unit longitudinal force at s."""
        fz = tuple(p.shapes(self.fields) for p in self.paths)
        fx = tuple(p.longitudinal_shapes(self.fields, height) for p in self.paths)
        return fz, fx


def reaction_fields(fe: FEModel) -> ReactionFields:
    """The fields D of every reaction of a beam (``fe.restraints`` must be set)."""
    r = fe.restraints
    if r is None:
        raise ValueError("support reactions need a beam assembled with its restraints (bridge_fmu.model.fe)")
    n_all = r.K.shape[0]
    free = r.free
    wanted = [(f"support[{i}].Rz", c, k) for i, c, k in r.vertical] + \
             [(f"support[{i}].Rx", c, np.inf) for i, c in r.longitudinal] + \
             [(f"support[{i}].Mx", c, np.inf) for i, c in r.torsional]
    lu = spla.splu(sp.csc_matrix(fe.K))
    K_free = sp.csc_matrix(r.K[free])               # rows of the free DOFs, once (not per restraint)
    fields = np.zeros((n_all, len(wanted)))
    position = -np.ones(n_all, dtype=int)
    position[free] = np.arange(free.size)
    for j, (_, c, k) in enumerate(wanted):
        if np.isinf(k):
            D = np.zeros(n_all)
            D[c] = 1.0
            D[free] = -lu.solve(K_free[:, [c]].toarray().ravel())
            fields[:, j] = -D
    return ReactionFields(tuple(n for n, _, _ in wanted), fields, tuple(k for _, _, k in wanted),
                          tuple(int(position[c]) for _, c, _ in wanted), r.paths)


def full_reaction_rows(fe: FEModel, C: sp.spmatrix | None) -> tuple[ReactionFields, np.ndarray]:
    """The reactions of the full-order model: ``R = A[0] u + A[1] u' + A[2] u'' + influence . f``.

    ``C`` is the full model's damping over the free DOFs (None: undamped). Returns the fields
    and ``A``, shape (3, n_r, n_free), dense (n_r rows of the free DOFs).
    """
    r, f = fe.restraints, reaction_fields(fe)
    free = r.free
    A = np.zeros((3, len(f.names), free.size))
    Mf = sp.csr_matrix(r.M[:, free])
    for j, k in enumerate(f.stiffness):
        if np.isinf(k):
            D = -f.fields[:, j]
            A[2, j] = Mf.T @ D
            if C is not None:
                A[1, j] = sp.csr_matrix(C).T @ D[free]
        else:
            A[0, j, f.position[j]] = -k
    return f, A


def evaluate_reactions(model: ReactionModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                       loads: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
    """Reactions (N) for a modal state and loads ``[(path, s, Fz, Fx), ...]`` (for tests and tools)."""
    from bridge_fmu.kernels.modal import shape_values

    out = model.rows[0] @ q + model.rows[1] @ qd + model.rows[2] @ qdd
    for p, s, fz, fx in loads:
        out = out + np.asarray(fz) @ shape_values(model.fz[p], np.asarray(s)) \
            + np.asarray(fx) @ shape_values(model.fx[p], np.asarray(s))
    return out


