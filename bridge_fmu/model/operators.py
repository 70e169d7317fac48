"""Path operators of an FE model: the sparse rows behind a path's shape functions.

A path (:mod:`bridge_fmu.model.paths`) maps any set of DOF vectors to piecewise cubics
(``path.shapes(V)``, linear in V). Probed with vectors of the DOFs the path touches it
gives, per segment and power, the weights of those DOFs: the rows of
:class:`~bridge_fmu.kernels.full.PathOperator`. A Hermite segment (beams, grillage
girders and their weighted sums) depends on the DOFs of its two nodes only, so a few
probes serve every node at once (one unit per every third node and DOF slot; a
10^5-DOF viaduct's path in a fraction of a second). The not-a-knot spline of imported
models couples every path node: it is probed DOF by DOF, and since its weights decay by
about 2 - sqrt(3) per node, those below ``DROP_TOLERANCE`` times the largest of their
row are dropped (a few dozen nodes per row remain).
"""

from __future__ import annotations

from dataclasses import replace

import numpy as np

from bridge_fmu.kernels.full import PathOperator
from bridge_fmu.model.paths import CombinedPath, HermitePath, SplinePath

#: Spline weights below this fraction of the largest in their row are dropped.
DROP_TOLERANCE = 1e-15
#: DOF columns per batch of unit vectors (bounds the memory of one shapes() call).
BATCH = 256


def _fields(path: HermitePath | SplinePath, height: float | None) -> tuple[str, ...]:
    fields = ("w_dof", "r_dof") if isinstance(path, HermitePath) else ("w_dof",)
    if height is None and getattr(path, "t_dof", None) is not None:
        fields += ("t_dof",)                      # beams with torsion: offset paths see the twist
    if height is not None and getattr(path, "a_dof", None) is not None:
        fields += ("a_dof",)
    return fields


def path_operator(path, height: float | None = None) -> PathOperator:
    """The :class:`PathOperator` of a HermitePath, SplinePath or CombinedPath (a grillage's
    wheel track: a weighted sum of girder paths); DOF indices as in the model.

    With ``height`` (m above the beam axis, Hermite paths only): the operator of the deck
    surface's longitudinal displacement there (``path.longitudinal_shapes``), whose
    transpose loads the model with a longitudinal force.
    """
    parts = path.terms if isinstance(path, CombinedPath) else ((1.0, path),)
    touched = np.unique(np.concatenate([getattr(p, f) for _, p in parts for f in _fields(p, height)]))
    touched = touched[touched >= 0]

    def over_touched(p):                          # the same path over the touched DOFs only
        local = {f: np.searchsorted(touched, getattr(p, f)) for f in _fields(p, height)}
        return replace(p, **{f: np.where(getattr(p, f) >= 0, v, -1) for f, v in local.items()})

    reduced = CombinedPath(tuple((w, over_touched(p)) for w, p in parts), path.offset) \
        if isinstance(path, CombinedPath) else over_touched(path)
    shapes = (lambda E: reduced.shapes(E)) if height is None else (lambda E: reduced.longitudinal_shapes(E, height))
    n_rows = 4 * (path.x.size - 1)
    if all(isinstance(p, HermitePath) for _, p in parts):
        r, d, w = _local_weights(reduced, height, touched.size, shapes)
    else:
        r, d, w = _unit_vector_weights(touched.size, n_rows, shapes)
    return _pack(path.x, r, touched[d], w, n_rows)


def _local_weights(reduced, height, n_touched: int, shapes) -> tuple[np.ndarray, ...]:
    """Weights of a Hermite-type path by probing: segment e depends on the DOFs of nodes e and
    e + 1 only, so one probe vector holds a unit at the j-th DOF of every third node, and the
    response of segment e belongs to whichever of its two nodes the probe set (3 x the most
    DOFs of any node probes instead of one per DOF)."""
    red_parts = reduced.terms if isinstance(reduced, CombinedPath) else ((1.0, reduced),)
    n_nodes = reduced.x.size
    per_node: list[list[int]] = [[] for _ in range(n_nodes)]
    for _, p in red_parts:
        for f in _fields(p, height):
            for node, dof in enumerate(getattr(p, f)):
                if dof >= 0 and dof not in per_node[node]:
                    per_node[node].append(int(dof))
    slots = max((len(x) for x in per_node), default=0)
    if slots == 0:
        return (np.zeros(0, dtype=int),) * 2 + (np.zeros(0),)
    E = np.zeros((n_touched, 3 * slots))
    for node, dofs in enumerate(per_node):
        for j, dof in enumerate(dofs):
            E[dof, 3 * j + node % 3] = 1.0
    coef = shapes(E).coef                          # (n_seg, 4, 3 slots)
    seg = np.arange(n_nodes - 1)
    r_all, d_all, w_all = [], [], []
    for end in (0, 1):                             # the segment's start node, then its end node
        node = seg + end
        for j in range(slots):
            has = np.array([j < len(per_node[n]) for n in node])
            e = seg[has]
            dof = np.array([per_node[n][j] for n in node[has]], dtype=int)
            for k in range(4):
                r_all.append(4 * e + k)
                d_all.append(dof)
                w_all.append(coef[e, k, 3 * j + node[has] % 3])
    r, d, w = (np.concatenate(x) for x in (r_all, d_all, w_all))
    keep = w != 0.0
    return r[keep], d[keep], w[keep]


def _unit_vector_weights(n_touched: int, n_rows: int, shapes) -> tuple[np.ndarray, ...]:
    """Weights of any path from its response to unit vectors, dropping the negligible ones
    (spline paths couple every node; their weights decay geometrically)."""

    def batches():
        for start in range(0, n_touched, BATCH):
            cols = np.arange(start, min(start + BATCH, n_touched))
            E = np.zeros((n_touched, cols.size))
            E[cols, np.arange(cols.size)] = 1.0
            yield cols, shapes(E).coef.reshape(n_rows, cols.size)    # (segment, power) x column

    big = np.zeros(n_rows)
    for _, coef in batches():                     # pass 1: the largest weight of each row
        big = np.maximum(big, np.abs(coef).max(axis=1))
    r_all, d_all, w_all = [], [], []
    for cols, coef in batches():                  # pass 2: the weights that matter
        r, c = np.nonzero(np.abs(coef) > DROP_TOLERANCE * big[:, None])
        r_all.append(r)
        d_all.append(cols[c])
        w_all.append(coef[r, c])
    return tuple(np.concatenate(x) for x in (r_all, d_all, w_all))


def _pack(x: np.ndarray, r: np.ndarray, d: np.ndarray, w: np.ndarray, n_rows: int) -> PathOperator:
    """Rows (segment, power) of weights w on DOFs d as the padded arrays of a PathOperator."""
    n_seg = n_rows // 4
    order = np.lexsort((d, r))
    r, d, w = r[order], d[order], w[order]
    counts = np.bincount(r, minlength=n_rows)
    width = max(int(counts.max()) if counts.size else 1, 1)
    slot = np.arange(r.size) - np.repeat(np.cumsum(counts) - counts, counts)
    idx = np.zeros((n_rows, width), dtype=np.int64)
    val = np.zeros((n_rows, width))
    idx[r, slot] = d
    val[r, slot] = w
    return PathOperator(x.astype(float).copy(), idx.reshape(n_seg, 4, width), val.reshape(n_seg, 4, width))
