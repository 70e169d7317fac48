"""Support reactions of a beam from its modal model, by virtual work (Mueller-Breslau).

For a rigid restraint c, let D be the displacement field with a unit displacement of
DOF c, every other restrained DOF held and the free DOFs in static equilibrium,
``D_f = -K_ff^-1 K_fc``. Virtual work of the inertia, damping and applied forces
through D gives the reaction on the bridge (positive along +z or +x)::

    R_c = D^T M u''  +  D_f^T C_ff u'  -  D^T f(t)

exactly, with no truncation of the static part: ``D^T f`` is the static influence
line of the reaction, which is ``-D(s)`` along a path for a unit vertical force and
``-(D_u(s) - e D_w'(s))`` for a unit longitudinal force at height e above the axis
(:meth:`bridge_fmu.paths.HermitePath.longitudinal_shapes`). With the modes V
(``u = V q``, mass-normalised, modal damping ``C_ff V = M_ff V diag(2 zeta w)``) the
dynamic part is two rows on the modal accelerations and velocities. An elastic
vertical support (spring k) gives ``R = -k w`` there: a row on q.

The fork supports' torque reactions are not reported (Rz is the resultant vertical
force of a support).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from bridge_fmu.fe import FEModel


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
    r = fe.restraints
    if r is None:
        raise ValueError("support reactions need a beam assembled with its restraints (bridge_fmu.fe)")
    n_all, n_m = r.K.shape[0], V.shape[1]
    free = r.free
    wanted = [(f"support[{i}].Rz", c, k) for i, c, k in r.vertical] + \
             [(f"support[{i}].Rx", c, np.inf) for i, c in r.longitudinal]
    lu = spla.splu(sp.csc_matrix(fe.K))
    Mf_V = r.M[:, free] @ V                         # (n_all, n_m)
    Mff_V = Mf_V[free]
    two_zw = 2.0 * zeta * omega
    rows = np.zeros((3, len(wanted), n_m))
    fields = np.zeros((n_all, len(wanted)))
    position = -np.ones(n_all, dtype=int)
    position[free] = np.arange(free.size)
    for j, (_, c, k) in enumerate(wanted):
        if np.isinf(k):
            D = np.zeros(n_all)
            D[c] = 1.0
            D[free] = -lu.solve(np.asarray(r.K[free][:, [c]].todense()).ravel())
            rows[2, j] = D @ Mf_V
            rows[1, j] = (D[free] @ Mff_V) * two_zw
            fields[:, j] = -D
        else:                                       # elastic: the spring's force on the bridge
            rows[0, j] = -k * V[position[c]]
    fz = tuple(p.shapes(fields) for p in r.paths)
    fx = tuple(p.longitudinal_shapes(fields, height) for p in r.paths)
    return ReactionModel(tuple(n for n, _, _ in wanted), rows, fz, fx)


def evaluate_reactions(model: ReactionModel, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                       loads: list[tuple[int, np.ndarray, np.ndarray, np.ndarray]]) -> np.ndarray:
    """Reactions (N) for a modal state and loads ``[(path, s, Fz, Fx), ...]`` (for tests and tools)."""
    from bridge_fmu.bridge_kernels import shape_values

    out = model.rows[0] @ q + model.rows[1] @ qd + model.rows[2] @ qdd
    for p, s, fz, fx in loads:
        out = out + np.asarray(fz) @ shape_values(model.fz[p], np.asarray(s)) \
            + np.asarray(fx) @ shape_values(model.fx[p], np.asarray(s))
    return out


