"""What a model file says about its deck: paths, vertical DOF, units; checked against the model.

Read from the namespace the file leaves (:func:`read_layout`) and from the OpenSees
domain it built. Every problem is a :class:`~vbi_common.errors.ScenarioError` keyed
``bridge.model`` that names the file and the item (``paths[2]``, node tags, element
tags and types).

Geometry: a path is a straight horizontal line of deck nodes, in order; consecutive
nodes are joined by a beam element (Hermite interpolation of the vertical deflection
from the nodes' vertical displacement and the rotation about the horizontal axis
across the path). The slope along the path is ``dw/ds = theta . (t x e_v)`` (t: the
path's direction, e_v: up); in 2D that is ``+-theta_z``, in 3D ``+-theta_x`` or
``+-theta_y`` for paths along a global axis (skewed paths in 3D are not supported).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from bridge_fmu.spec.units import UnitSystem, parse_units
from vbi_common.errors import Problem, ProblemCollector, ScenarioError

#: OpenSees element classes whose displacement field along the axis is the cubic Hermite one.
HERMITE_ELEMENTS = ("ElasticBeam2d", "ElasticBeam3d", "DispBeamColumn2d", "DispBeamColumn3d")
#: |t . e_v| above which a path segment counts as not horizontal.
HORIZONTAL_TOLERANCE = 1e-6


@dataclass(frozen=True)
class PathLayout:
    """One path along deck nodes.

    Attributes
    ----------
    nodes : tuple of int
        Node tags in order.
    x : ndarray, shape (n_nodes,)
        Arc length from the first node, m.
    rotation_dof : int
        1-based DOF of the rotation that gives the slope along the path.
    rotation_sign : float
        ``dw/ds = rotation_sign * rotation``.
    elements : tuple of int
        The beam element between each pair of consecutive nodes.
    """

    nodes: tuple
    x: np.ndarray
    rotation_dof: int
    rotation_sign: float
    elements: tuple


@dataclass(frozen=True)
class ModelLayout:
    """A model file's deck as vbi-cosim couples to it.

    Attributes
    ----------
    file : Path
    ndm, ndf : int
    vertical_dof : int
        1-based DOF of the vertical displacement (up positive).
    units : UnitSystem
    paths : tuple of PathLayout
    coords : dict node tag -> ndarray (ndm,)
        Model-unit coordinates of the path nodes (the FMU checks its run of the file).
    """

    file: Path
    ndm: int
    ndf: int
    vertical_dof: int
    units: UnitSystem
    paths: tuple
    coords: dict

    def translational(self, dof: int) -> bool:
        return dof <= self.ndm


def fail(file: Path, message: str) -> ScenarioError:
    return ScenarioError(Problem("bridge.model", f"{file}: {message}"))


def _path_lists(value, file: Path) -> list:
    if value is None:
        raise fail(file, "defines no `paths`: give the deck nodes of each path in order, e.g. "
                         "paths = [[1, 2, 3, 4, 5]] (path 1 first)")
    if isinstance(value, (list, tuple)) and value and all(isinstance(n, int) and not isinstance(n, bool)
                                                          for n in value):
        value = [value]                          # one path given as a flat list
    if not isinstance(value, (list, tuple)) or not value:
        raise fail(file, f"`paths` must be a list of node-tag lists (one per path), got {value!r}")
    out = []
    for p, nodes in enumerate(value):
        if (not isinstance(nodes, (list, tuple)) or len(nodes) < 2
                or not all(isinstance(n, int) and not isinstance(n, bool) for n in nodes)):
            raise fail(file, f"paths[{p + 1}]: expected a list of at least two node tags (integers), got {nodes!r}")
        if len(set(nodes)) != len(nodes):
            raise fail(file, f"paths[{p + 1}]: a node tag appears twice")
        out.append(tuple(int(n) for n in nodes))
    return out


def _beam_between(ops, pairs: dict, a: int, b: int, p: int, file: Path) -> int:
    tags = pairs.get(frozenset((a, b)), [])
    if not tags:
        raise fail(file, f"paths[{p + 1}]: no element connects nodes {a} and {b} (consecutive path nodes must "
                         f"be joined by a deck beam element: {', '.join(HERMITE_ELEMENTS)})")
    for tag in tags:
        if ops.eleType(tag) in HERMITE_ELEMENTS:
            return tag
    kinds = sorted({ops.eleType(t) for t in tags})
    raise fail(file, f"paths[{p + 1}]: element(s) {tags} between nodes {a} and {b} are {kinds}; the deck "
                     f"deflection is interpolated with the Hermite shape functions of "
                     f"{', '.join(HERMITE_ELEMENTS)} (elasticBeamColumn, dispBeamColumn)")


def read_layout(namespace: dict, file: Path) -> ModelLayout:
    """Check and collect the deck layout of a model file just run (the domain is its model)."""
    import openseespy.opensees as ops

    ndm, ndf = int(np.ravel(ops.getNDM())[0]), int(np.ravel(ops.getNDF())[0])
    if (ndm, ndf) not in ((2, 3), (3, 6)):
        raise fail(file, f"the model is ndm = {ndm}, ndf = {ndf}; paths need beam nodes with rotations "
                         f"(ndm 2 with ndf 3, or ndm 3 with ndf 6)")
    vdof = namespace.get("vertical_dof", ndm)
    if not isinstance(vdof, int) or isinstance(vdof, bool) or not 1 <= vdof <= ndm:
        raise fail(file, f"vertical_dof = {vdof!r}: expected a translational DOF from 1 to {ndm} "
                         f"(default {ndm}: {'y' if ndm == 2 else 'z'} up)")
    problems = ProblemCollector(file)
    units = parse_units(namespace.get("units"), problems, "units")
    if problems.problems:
        raise fail(file, "; ".join(f"{p.key}: {p.message}" for p in problems.problems))
    known = set(ops.getNodeTags())
    pairs: dict = {}
    for tag in ops.getEleTags():
        en = ops.eleNodes(tag)
        if len(en) == 2:
            pairs.setdefault(frozenset(en), []).append(tag)
    e_v = np.eye(3)[vdof - 1]
    paths, coords = [], {}
    for p, nodes in enumerate(_path_lists(namespace.get("paths"), file)):
        unknown = [n for n in nodes if n not in known]
        if unknown:
            raise fail(file, f"paths[{p + 1}]: node tags {unknown[:10]} are not in the model")
        xyz = np.zeros((len(nodes), 3))
        for i, n in enumerate(nodes):
            coords[n] = np.array(ops.nodeCoord(n), dtype=float)
            xyz[i, :ndm] = coords[n]
        d = np.diff(xyz, axis=0)
        ds = np.linalg.norm(d, axis=1)
        if np.any(ds <= 0):
            i = int(np.nonzero(ds <= 0)[0][0])
            raise fail(file, f"paths[{p + 1}]: consecutive nodes {nodes[i]} and {nodes[i + 1]} are at the same place")
        t = d / ds[:, None]
        if np.any(np.abs(t @ e_v) > HORIZONTAL_TOLERANCE):
            i = int(np.nonzero(np.abs(t @ e_v) > HORIZONTAL_TOLERANCE)[0][0])
            raise fail(file, f"paths[{p + 1}]: the segment from node {nodes[i]} to {nodes[i + 1]} is not horizontal "
                             f"(perpendicular to DOF {vdof}); paths must be straight and level")
        if np.any(np.abs(t - t[0]).max(axis=1) > HORIZONTAL_TOLERANCE):
            i = int(np.nonzero(np.abs(t - t[0]).max(axis=1) > HORIZONTAL_TOLERANCE)[0][0])
            raise fail(file, f"paths[{p + 1}]: the path turns at node {nodes[i]}; a path must be a straight line "
                             f"(give a turning lane as several paths)")
        c = np.cross(t[0], e_v)                 # dw/ds = theta . c
        if ndm == 2:
            rot, sign = 3, float(np.sign(c[2]))
        else:
            axis = int(np.argmax(np.abs(c)))
            if abs(abs(c[axis]) - 1.0) > HORIZONTAL_TOLERANCE:
                raise fail(file, f"paths[{p + 1}]: the path is skewed to the global axes (direction "
                                 f"{np.round(t[0], 6).tolist()}); in 3D a path must run along a global axis")
            rot, sign = 4 + axis, float(np.sign(c[axis]))
        elements = tuple(_beam_between(ops, pairs, a, b, p, file) for a, b in zip(nodes[:-1], nodes[1:]))
        x = np.concatenate([[0.0], np.cumsum(ds)]) * units.length
        paths.append(PathLayout(nodes, x, rot, sign, elements))
    return ModelLayout(file, ndm, ndf, vdof, units, tuple(paths), coords)


def describe_failure(file: Path, exc: BaseException) -> str:
    """``file: line N: <error>`` for an exception raised while running a model file."""
    import traceback

    frames = [f for f in traceback.extract_tb(exc.__traceback__) if Path(f.filename).resolve() == Path(file).resolve()]
    where = f"line {frames[-1].lineno}: " if frames else ""
    return f"running the model file failed: {where}{type(exc).__name__}: {exc}"
