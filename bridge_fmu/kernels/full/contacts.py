"""Loads and responses at points moving along a path, from the full DOF vector.

A path of the FE model is a piecewise cubic in the path coordinate s whose
coefficients are linear in the DOF vector u::

    w(s) = sum_k c_k(seg) (s - breaks[seg])^k,    c_k(seg) = sum_j val[seg, k, j] u[idx[seg, k, j]]

(Hermite beam elements: four DOFs per segment; splines through nodes of imported
models: the few nodes around the segment whose weights are not negligible). The
same rows give the deflection at a point and, transposed, the consistent nodal load
of a vertical force there, so loads and deflections are work conjugate.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathOperator:
    """The linear map from DOFs to the path's cubic coefficients.

    Attributes
    ----------
    breaks : ndarray, shape (n_segments + 1,)
        Path coordinates of the segment ends, m (``breaks[0] == 0``).
    idx : ndarray of int, shape (n_segments, 4, width)
        DOF indices per segment and power (padding: index 0 with weight 0).
    val : ndarray, shape (n_segments, 4, width)
        Weights (1/m^k per unit DOF).
    """

    breaks: np.ndarray
    idx: np.ndarray
    val: np.ndarray

    @property
    def length(self) -> float:
        return float(self.breaks[-1])


def locate(breaks: np.ndarray, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segment index, local coordinate (m) and on-bridge mask of points at ``s`` (m)."""
    seg = np.searchsorted(breaks[1:-1], s, side="right")
    return seg, s - breaks[seg], (s >= breaks[0]) & (s <= breaks[-1])


def powers(x: np.ndarray, on: np.ndarray) -> np.ndarray:
    """[1, x, x^2, x^3] per point, zero rows off the bridge; shape (n_points, 4)."""
    P = np.stack([np.ones_like(x), x, x * x, x * x * x], axis=1)
    P[~on] = 0.0
    return P


def load_vector(op: PathOperator, seg: np.ndarray, P: np.ndarray, F: np.ndarray, n_dofs: int) -> np.ndarray:
    """Consistent nodal loads of vertical forces ``F`` (N) at the points, shape (n_dofs,).

    ``P`` from :func:`powers` (zero rows for points off the bridge: they load nothing).
    """
    w = (P * F[:, None])[:, :, None] * op.val[seg]
    return np.bincount(op.idx[seg].ravel(), weights=w.ravel(), minlength=n_dofs)


def point_values(op: PathOperator, seg: np.ndarray, P: np.ndarray,
                 U: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Values of DOF vectors at the points with their first two s-derivatives.

    Parameters
    ----------
    U : ndarray, shape (n_dofs, n_vectors)
        E.g. columns u, v, a.

    Returns
    -------
    value, d_ds, d2_ds2 : ndarray, shape (n_points, n_vectors)
        Zero for points off the bridge.
    """
    c = np.einsum("pkj,pkjm->pkm", op.val[seg], U[op.idx[seg]])     # (n_points, 4, n_vectors)
    value = np.einsum("pk,pkm->pm", P, c)
    d1 = c[:, 1] * P[:, :1] + 2.0 * c[:, 2] * P[:, 1:2] + 3.0 * c[:, 3] * P[:, 2:3]
    d2 = 2.0 * c[:, 2] * P[:, :1] + 6.0 * c[:, 3] * P[:, 1:2]
    return value, d1, d2
