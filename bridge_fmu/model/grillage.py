"""A grillage deck: longitudinal girders joined by cross beams (``[bridge] type = "grillage"``).

Every node carries three DOFs of the deck plane's out-of-plane motion: the deflection
``w`` (m, +z), the bending rotation ``theta = dw/dx`` and the twist ``twist`` (rad,
right-handed about +x, so ``twist = dw/dy``: a point at +y, the left, rises for a
positive twist). Girder g runs along x at the lateral position y_g on the nodes of the
beam mesh (``elements_per_span`` per span); its elements are the cubic Hermite bending
element on (w, theta) and the linear St. Venant torsion element on the twist, with
consistent mass (mass per length on w, polar mass moment on the twist), exactly the
elements of :func:`bridge_fmu.model.fe.assemble_beam`. A cross beam runs along y between two
neighbouring girders at a cross-beam station (every span end and every
``cross_beam_spacing``): one Hermite bending element on (w, twist) (its slope dw/dy is
the girders' twist there) and one torsion element on theta (its rotation about y is
``-dw/dx``, a sign that the quadratic forms do not see). The in-plane DOFs (axial and
lateral translations, rotation about z) are not modelled: the deck plane is held in
its own plane.

Supports: at every span end under every girder (a bearing), the beam's support types;
with ``fork_supports`` the girder's twist is held at each bearing with a vertical
restraint. Bearings are numbered span end by span end (from the entry), girder by
girder (from the smallest y): ``support[i]`` with ``i = (end - 1) * n_girders + g``;
with ``reactions`` each has ``Rz`` and, with fork supports, the torque ``Mx`` on its girder.

Paths (wheel tracks at lateral position y):

* between two neighbouring girders a and b (``y_a <= y < y_b``) the deflection is
  **linear across**: ``(1 - eta) w_a(x) + eta w_b(x)``, ``eta = (y - y_a) / (y_b - y_a)``
  (the girders' Hermite shapes along x), so a vertical force there loads girder a with
  ``(1 - eta)`` of it and girder b with ``eta`` (the lever rule; work conjugate);
* on or outside an outer girder g (a cantilever), the girder's section turns rigidly:
  ``w_g + twist_g (y - y_g)``; one girder on the axis is the torsion beam.

Twist monitors (``monitor.NAME.twist``, rad) are the deck's cross-section rotation at s:
with one girder its twist; with several, the least-squares slope across the deck of
the girders' deflections, ``sum_g (y_g - ybar) w_g / sum_g (y_g - ybar)^2`` (two
girders: ``(w_2 - w_1) / (y_2 - y_1)``), whatever path the monitor names.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp

from bridge_fmu.model.fe import (
    BeamRestraints,
    FEModel,
    ModelError,
    beam_element_matrices,
    summarise_spans,
    torsion_element_matrices,
)
from bridge_fmu.model.paths import CombinedPath, HermitePath
from bridge_fmu.spec.grillage import GrillageSpec
from bridge_fmu.spec.properties import Support
from vbi_common.errors import Problem, ScenarioError

NAMES = ("w", "theta", "twist")
ND = 3


def grillage_model(spec) -> FEModel:
    """The FE model of a validated ``type = "grillage"`` BridgeSpec (ScenarioError on bad supports)."""
    try:
        return assemble_grillage(spec.spans, spec.supports, spec.elements_per_span, spec.grillage, spec.path_offsets)
    except ModelError as exc:
        raise ScenarioError(Problem("bridge.supports", str(exc)), spec.source) from None


def _stations(spans: Sequence[float], eps: int, spacing: float | None) -> np.ndarray:
    """Node indices along x of the cross-beam stations (every span end, every ``spacing``)."""
    out = [0]
    for i, length in enumerate(spans):
        bays = 1 if spacing is None else int(round(length / spacing))
        out += [i * eps + k * (eps // bays) for k in range(1, bays + 1)]
    return np.array(out)


def _add(parts: list, Ke: np.ndarray, Me: np.ndarray, dofs: np.ndarray) -> None:
    """Element matrices (ne, m, m) on DOF rows (ne, m) into the COO lists ``parts``."""
    m = dofs.shape[1]
    parts.append((np.repeat(dofs, m, axis=1).ravel(), np.tile(dofs, (1, m)).ravel(), Ke.ravel(), Me.ravel()))


def _elements(fn, stiff: float, inertia: float, lengths: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    pairs = [fn(stiff, inertia, le) for le in lengths]
    return np.array([k for k, _ in pairs]), np.array([m for _, m in pairs])


def _check_rigid(x: np.ndarray, y: Sequence[float], support_nodes: np.ndarray, supports: Sequence[Support],
                 fork: bool) -> None:
    """Rigid motions of the deck plane are w = a + b x + c y; each restraint removes one combination."""
    rows = []
    for node, sup in zip(support_nodes, supports):
        for yg in y:
            if sup.vertical > 0:
                rows.append([1.0, x[node], yg])
                if fork:
                    rows.append([0.0, 0.0, 1.0])
            if sup.rotational > 0:
                rows.append([0.0, 1.0, 0.0])
    if not rows or np.linalg.matrix_rank(np.array(rows)) < 3:
        what = "to twist about the deck axis (one girder needs fork_supports = true)" if len(y) == 1 and \
            rows and np.linalg.matrix_rank(np.array(rows)) == 2 else "to move as a rigid body"
        raise ModelError(f"the supports leave the grillage free {what}: it needs vertical restraints at two span "
                         f"ends, and two girders or fork supports")


@dataclass(frozen=True)
class _Deck:
    """The node grid of a grillage: ``nx`` stations along x on each of ``ng`` girders, ND DOFs a node."""

    x: np.ndarray
    g: GrillageSpec

    @property
    def nx(self) -> int:
        return self.x.size

    @property
    def ng(self) -> int:
        return self.g.n_girders

    def dof(self, girder: int, node, local: int):
        return ND * (girder * self.nx + np.asarray(node)) + local

    def girder_path(self, k: int, numbering: np.ndarray, offset: float = 0.0) -> HermitePath:
        nodes = np.arange(self.nx)
        return HermitePath(self.x, numbering[self.dof(k, nodes, 0)], numbering[self.dof(k, nodes, 1)], float(offset),
                           t_dof=numbering[self.dof(k, nodes, 2)])

    def track(self, y: float, numbering: np.ndarray):
        """The path at lateral position y: a girder's (offset beyond the outer girders), or the two
        girders either side of it weighted linearly."""
        ys = self.g.girders
        if y <= ys[0] or y >= ys[-1]:
            k = 0 if y <= ys[0] else self.ng - 1
            return self.girder_path(k, numbering, y - ys[k])
        a = int(np.searchsorted(ys, y, side="right")) - 1
        eta = (y - ys[a]) / (ys[a + 1] - ys[a])
        if eta == 0.0:
            return self.girder_path(a, numbering)
        return CombinedPath(((1.0 - eta, self.girder_path(a, numbering)), (eta, self.girder_path(a + 1, numbering))),
                            float(y))

    def twist(self, index: np.ndarray):
        """The twist about the deck axis (rad) along x: the girder's own, or the girders' deflections
        weighted by their lateral positions."""
        if self.ng == 1:
            none = -np.ones(self.nx, dtype=int)
            return HermitePath(self.x, none, none, 1.0, t_dof=index[self.dof(0, np.arange(self.nx), 2)])
        yc = np.asarray(self.g.girders) - np.mean(self.g.girders)
        return CombinedPath(tuple((float(c), self.girder_path(k, index)) for k, c in enumerate(yc / np.sum(yc**2))))


def assemble_grillage(spans: Sequence[float], supports: Sequence[Support], elements_per_span: int,
                      g: GrillageSpec, path_offsets: Sequence[float] = (0.0,)) -> FEModel:
    """Assemble a grillage deck (see the module docstring).

    Parameters
    ----------
    spans : sequence of float
        Span lengths, m.
    supports : sequence of Support
        One per span end, applied under every girder.
    elements_per_span : int
        Girder elements per span (a multiple of the cross-beam bays per span).
    g : GrillageSpec
        Girder positions and properties, cross beams, fork supports.
    path_offsets : sequence of float
        Lateral position y of each path (wheel track), m.

    Raises
    ------
    ModelError
        If the supports leave a rigid-body motion free.
    """
    n_spans, eps = len(spans), elements_per_span
    x = np.concatenate([[0.0]] + [np.sum(spans[:i]) + np.linspace(0, spans[i], eps + 1)[1:] for i in range(n_spans)])
    deck = _Deck(x, g)
    support_nodes = np.arange(n_spans + 1) * eps
    _check_rigid(x, g.girders, support_nodes, supports, g.fork_supports)
    K, M = _deck_matrices(deck, spans, eps)
    fixed, springs, vertical, torsional = _support_dofs(deck, support_nodes, supports)
    K = K + sp.diags(springs)
    free = np.nonzero(~fixed)[0]
    index = -np.ones(fixed.size, dtype=int)
    index[free] = np.arange(free.size)
    labels = tuple((int(d // ND) + 1, NAMES[d % ND]) for d in free)
    rigid_w = np.array([1.0 if d % ND == 0 else 0.0 for d in free])
    paths = tuple(deck.track(float(y), index) for y in path_offsets)
    twist = deck.twist(index)
    restraints = BeamRestraints(sp.csr_matrix(K), sp.csr_matrix(M), free,
                                tuple(deck.track(float(y), np.arange(fixed.size)) for y in path_offsets),
                                tuple(vertical), torsional=tuple(torsional))
    ng = deck.ng
    cross = "" if ng == 1 else f", cross beams every {g.cross_beam_spacing:g} m"
    desc = (f"grillage deck, {ng} girder{'s' if ng > 1 else ''} at y = {', '.join(f'{y:g}' for y in g.girders)} m, "
            f"{summarise_spans(spans)}, {n_spans * eps} elements per girder{cross}, consistent mass"
            f"{', fork supports' if g.fork_supports else ''}")
    return FEModel(M[free][:, free].tocsr(), K[free][:, free].tocsr(), labels, paths, rigid_w, None, desc,
                   supports_checked=True, twist_path=twist, restraints=restraints)


def _deck_matrices(deck: _Deck, spans: Sequence[float], eps: int) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """K and M over every DOF: girders (bending and torsion elements), then the cross beams at
    every station (bending couples the girders' w and twist, torsion their theta)."""
    g, dof, ng = deck.g, deck.dof, deck.ng
    n_all = ND * deck.nx * ng
    parts: list = []
    le = np.diff(deck.x)
    nodes = np.arange(len(spans) * eps)
    for k in range(ng):
        Kb, Mb = _elements(beam_element_matrices, g.EI[k], g.mass_per_length[k], le)
        _add(parts, Kb, Mb, np.stack([dof(k, nodes, 0), dof(k, nodes, 1), dof(k, nodes + 1, 0),
                                      dof(k, nodes + 1, 1)], axis=1))
        Kt, Mt = _elements(torsion_element_matrices, g.GJ[k], g.polar_mass_moment[k], le)
        _add(parts, Kt, Mt, np.stack([dof(k, nodes, 2), dof(k, nodes + 1, 2)], axis=1))
    stations = _stations(spans, eps, g.cross_beam_spacing) if ng > 1 else np.zeros(0, dtype=int)
    for k in range(ng - 1):
        d = g.girders[k + 1] - g.girders[k]
        Kb, Mb = beam_element_matrices(g.cross_EI, g.cross_mass_per_length, d)
        Kt, Mt = torsion_element_matrices(g.cross_GJ, g.cross_polar_mass_moment, d)
        n_st = stations.size
        _add(parts, np.broadcast_to(Kb, (n_st, 4, 4)), np.broadcast_to(Mb, (n_st, 4, 4)),
             np.stack([dof(k, stations, 0), dof(k, stations, 2), dof(k + 1, stations, 0), dof(k + 1, stations, 2)],
                      axis=1))
        _add(parts, np.broadcast_to(Kt, (n_st, 2, 2)), np.broadcast_to(Mt, (n_st, 2, 2)),
             np.stack([dof(k, stations, 1), dof(k + 1, stations, 1)], axis=1))
    I, J, kv, mv = (np.concatenate([p[i] for p in parts]) for i in range(4))
    K = sp.coo_matrix((kv, (I, J)), shape=(n_all, n_all)).tocsr()
    M = sp.coo_matrix((mv, (I, J)), shape=(n_all, n_all)).tocsr()
    return K, M


def _support_dofs(deck: _Deck, support_nodes: np.ndarray, supports: Sequence[Support]) -> tuple:
    """The fixed DOFs and springs of the bearings (one per girder at every span end; the twist held
    with fork supports), and the restraints for reactions, bearings numbered span end by span end."""
    n_all, ng, dof = ND * deck.nx * deck.ng, deck.ng, deck.dof
    springs = np.zeros(n_all)
    fixed = np.zeros(n_all, dtype=bool)
    vertical, torsional = [], []
    for i, (node, sup) in enumerate(zip(support_nodes, supports)):
        for k in range(ng):
            for dd, stiffness in ((dof(k, node, 0), sup.vertical), (dof(k, node, 1), sup.rotational)):
                if np.isinf(stiffness):
                    fixed[dd] = True
                else:
                    springs[dd] += stiffness
            if sup.vertical > 0:
                vertical.append((i * ng + k + 1, int(dof(k, node, 0)), float(sup.vertical)))
                if deck.g.fork_supports:
                    fixed[dof(k, node, 2)] = True
                    torsional.append((i * ng + k + 1, int(dof(k, node, 2))))
    return fixed, springs, vertical, torsional
