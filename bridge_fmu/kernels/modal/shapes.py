"""Mode shapes along a path as piecewise cubics in the path coordinate.

Both ways a bridge model describes deflection along a path end up as one cubic per
segment: Hermite beam elements (exact element shape functions) and the C2 cubic
spline through nodal values of imported models. The build step turns either into
polynomial coefficients per mode; at run time only Horner's rule is left.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class PathShapes:
    """Mode shapes of every mode along one path.

    Attributes
    ----------
    breaks : ndarray, shape (n_segments + 1,)
        Path coordinates of the segment ends, m, increasing, ``breaks[0] == 0``.
    coef : ndarray, shape (n_segments, 4, n_modes)
        ``phi_j(s) = sum_k coef[i, k, j] * (s - breaks[i])**k`` on segment i (m per
        unit modal coordinate).
    """

    breaks: np.ndarray
    coef: np.ndarray

    @property
    def length(self) -> float:
        return float(self.breaks[-1])

    @property
    def n_modes(self) -> int:
        return self.coef.shape[2]


def shape_values(shapes: PathShapes, s: np.ndarray) -> np.ndarray:
    """Mode shapes only (no derivatives) at points of one path, shape (n_points, n_modes)."""
    s = np.asarray(s, dtype=float)
    b = shapes.breaks
    seg = np.clip(np.searchsorted(b, s, side="right") - 1, 0, b.size - 2)
    x = (s - b[seg])[:, None]
    c = shapes.coef[seg]
    phi = ((c[:, 3] * x + c[:, 2]) * x + c[:, 1]) * x + c[:, 0]
    off = (s < b[0]) | (s > b[-1])
    if off.any():
        phi[off] = 0.0
    return phi


def evaluate_shapes(shapes: PathShapes, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mode shapes and their first two derivatives in s at points of one path.

    Parameters
    ----------
    shapes : PathShapes
    s : ndarray, shape (n_points,)
        Path coordinates, m. Points outside ``[0, length]`` are on rigid ground:
        their rows are zero.

    Returns
    -------
    phi, dphi, ddphi : ndarray, shape (n_points, n_modes)
        Shapes (m), slopes (1/m) and curvatures (1/m^2) per unit modal coordinate.
    """
    s = np.asarray(s, dtype=float)
    b = shapes.breaks
    seg = np.clip(np.searchsorted(b, s, side="right") - 1, 0, b.size - 2)
    x = (s - b[seg])[:, None]
    c = shapes.coef[seg]                      # (n_points, 4, n_modes)
    c0, c1, c2, c3 = c[:, 0], c[:, 1], c[:, 2], c[:, 3]
    phi = ((c3 * x + c2) * x + c1) * x + c0
    dphi = (3.0 * c3 * x + 2.0 * c2) * x + c1
    ddphi = 6.0 * c3 * x + 2.0 * c2
    off = (s < b[0]) | (s > b[-1])
    if off.any():
        phi[off] = 0.0
        dphi[off] = 0.0
        ddphi[off] = 0.0
    return phi, dphi, ddphi


def locate(shapes: PathShapes, s: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Segment index, local coordinate (m) and on-bridge mask of points on a path."""
    b = shapes.breaks
    seg = np.searchsorted(b[1:-1], s, side="right")      # 0 .. n_segments - 1, no clipping needed
    x = s - b[seg]
    on = (s >= b[0]) & (s <= b[-1])
    return seg, x, on


def powers(x: np.ndarray, on: np.ndarray) -> np.ndarray:
    """[1, x, x^2, x^3] per point, zero rows off the bridge; shape (n_points, 4)."""
    P = np.empty((x.size, 4))
    P[:, 0] = 1.0
    P[:, 1] = x
    P[:, 2] = x * x
    P[:, 3] = P[:, 2] * x
    P[~on] = 0.0
    return P


def generalized_force(block: np.ndarray, P: np.ndarray, F: np.ndarray) -> np.ndarray:
    """``Phi(s)^T F`` from gathered segment coefficients.

    Parameters
    ----------
    block : ndarray, shape (n_points, 4, n_modes)
        ``coef[seg]`` of the points.
    P : ndarray, shape (n_points, 4)
        From :func:`powers`.
    F : ndarray, shape (n_points,)
        Forces, N.

    Returns
    -------
    ndarray, shape (n_modes,)
    """
    w = (P * F[:, None]).reshape(-1)
    return w @ block.reshape(w.size, -1)


def path_response(block: np.ndarray, P: np.ndarray, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Physical values of modal vectors at the points, with s-derivatives.

    Parameters
    ----------
    block : ndarray, shape (n_points, 4, n_modes)
    P : ndarray, shape (n_points, 4)
        From :func:`powers` (x^k, zero off the bridge).
    Q : ndarray, shape (n_modes, n_vectors)
        Modal vectors, e.g. columns q, q', q''.

    Returns
    -------
    value, d_ds, d2_ds2 : ndarray, shape (n_points, n_vectors)
    """
    n_p = block.shape[0]
    R = (block.reshape(4 * n_p, -1) @ Q).reshape(n_p, 4, -1)     # one GEMM: (n_points, 4, n_vectors)
    value = np.einsum("pk,pkv->pv", P, R)
    d1 = R[:, 1] * P[:, :1] + 2.0 * R[:, 2] * P[:, 1:2] + 3.0 * R[:, 3] * P[:, 2:3]
    d2 = 2.0 * R[:, 2] * P[:, :1] + 6.0 * R[:, 3] * P[:, 1:2]
    return value, d1, d2
