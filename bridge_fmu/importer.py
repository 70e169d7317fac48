"""Import a bridge model from FE software: sparse M and K plus DOF and node tables.

Inputs (the ``[bridge]`` table with ``type = "matrices"``):

* ``mass_matrix``, ``stiffness_matrix``: Matrix Market files (``.mtx``) over the free
  DOFs, both triangles or a ``symmetric`` header;
* ``dofs``: CSV with columns ``node,dof``, one row per matrix row, in matrix order
  (DOFs not listed are constrained);
* ``nodes``: CSV with columns ``node,x,y,z`` (m);
* each ``[[bridge.path]]`` as an ordered list of node ids; the deflection along it is
  the C2 cubic spline through the nodes' ``vertical_dof`` displacements.

Every check failure is a :class:`~vbi_common.errors.ScenarioError` naming the key,
the file and what is wrong.
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import scipy.io
import scipy.sparse as sp

from bridge_fmu.fe import FEModel
from bridge_fmu.paths import SplinePath
from vbi_common.errors import Problem, ScenarioError

#: Relative asymmetry |A - A^T|_max / |A|_max above which a matrix is rejected.
SYMMETRY_TOLERANCE = 1e-8


def read_matrix(path: Path, key: str) -> sp.csr_matrix:
    """Read one Matrix Market file and check it is a finite, square, symmetric real matrix."""
    try:
        A = scipy.io.mmread(str(path))
    except Exception as exc:  # scipy raises ValueError, OSError and others for bad files
        raise ScenarioError(Problem(key, f"{path} is not a readable Matrix Market file: {exc}")) from None
    A = sp.csr_matrix(A, dtype=float)
    if A.shape[0] != A.shape[1]:
        raise ScenarioError(Problem(key, f"{path}: matrix is {A.shape[0]} x {A.shape[1]}, expected a square matrix"))
    if not np.all(np.isfinite(A.data)):
        bad = np.count_nonzero(~np.isfinite(A.data))
        raise ScenarioError(Problem(key, f"{path}: {bad} entries are NaN or Inf"))
    amax = np.max(np.abs(A.data)) if A.nnz else 0.0
    if amax == 0.0:
        raise ScenarioError(Problem(key, f"{path}: the matrix is all zeros"))
    asym = abs(A - A.T)
    if asym.nnz and asym.max() > SYMMETRY_TOLERANCE * amax:
        r, c = (asym > SYMMETRY_TOLERANCE * amax).nonzero()
        raise ScenarioError(Problem(key, f"{path}: the matrix is not symmetric (entry ({r[0] + 1}, {c[0] + 1}) = "
                                         f"{A[r[0], c[0]]:.6g} but ({c[0] + 1}, {r[0] + 1}) = {A[c[0], r[0]]:.6g}); "
                                         f"a file that stores one triangle needs the 'symmetric' Matrix Market header"))
    return ((A + A.T) * 0.5).tocsr()


def _read_csv(path: Path, key: str, columns: tuple[str, ...]) -> list[dict]:
    try:
        with open(path, newline="", encoding="utf-8") as f:
            reader = csv.DictReader(f)
            header = [h.strip() for h in (reader.fieldnames or [])]
            missing = [c for c in columns if c not in header]
            if missing:
                raise ScenarioError(Problem(key, f"{path}: missing column(s) {missing}; expected a header {','.join(columns)}"))
            rows = [{k.strip(): (v or "").strip() for k, v in r.items() if k is not None} for r in reader]
    except OSError as exc:
        raise ScenarioError(Problem(key, f"cannot read {path}: {exc}")) from None
    return rows


def load_matrices(spec) -> FEModel:
    """Build an :class:`FEModel` from a validated ``BridgeSpec`` of type ``matrices``."""
    M = read_matrix(spec.mass_matrix, "bridge.mass_matrix")
    K = read_matrix(spec.stiffness_matrix, "bridge.stiffness_matrix")
    if M.shape != K.shape:
        raise ScenarioError(Problem("bridge.mass_matrix", f"{spec.mass_matrix} is {M.shape[0]} x {M.shape[1]} but "
                                    f"{spec.stiffness_matrix} is {K.shape[0]} x {K.shape[1]}; they must match"))
    n = K.shape[0]
    if np.any(M.diagonal() < 0):
        i = int(np.nonzero(M.diagonal() < 0)[0][0])
        raise ScenarioError(Problem("bridge.mass_matrix", f"{spec.mass_matrix}: negative diagonal entry "
                                    f"M[{i + 1},{i + 1}] = {M[i, i]:.6g}; M must be positive (semi)definite"))
    if np.any(K.diagonal() <= 0):
        i = int(np.nonzero(K.diagonal() <= 0)[0][0])
        raise ScenarioError(Problem("bridge.stiffness_matrix", f"{spec.stiffness_matrix}: diagonal entry "
                                    f"K[{i + 1},{i + 1}] = {K[i, i]:.6g} <= 0; K must be positive definite "
                                    f"(unconstrained DOF or negative stiffness)"))

    rows = _read_csv(spec.dofs, "bridge.dofs", ("node", "dof"))
    if len(rows) != n:
        raise ScenarioError(Problem("bridge.dofs", f"{spec.dofs} lists {len(rows)} DOFs but the matrices have {n} rows"))
    labels = []
    seen = {}
    for i, r in enumerate(rows):
        try:
            node = int(r["node"])
        except ValueError:
            raise ScenarioError(Problem("bridge.dofs", f"{spec.dofs} row {i + 2}: node {r['node']!r} is not an integer id")) from None
        label = (node, r["dof"])
        if label in seen:
            raise ScenarioError(Problem("bridge.dofs", f"{spec.dofs} row {i + 2}: DOF {label} appears twice"))
        seen[label] = i
        labels.append(label)

    coords = {}
    for i, r in enumerate(_read_csv(spec.nodes, "bridge.nodes", ("node", "x", "y", "z"))):
        try:
            coords[int(r["node"])] = np.array([float(r["x"]), float(r["y"]), float(r["z"])])
        except ValueError:
            raise ScenarioError(Problem("bridge.nodes", f"{spec.nodes} row {i + 2}: expected an integer node id and "
                                        f"numeric x, y, z, got {r}")) from None

    paths = []
    for p, ids in enumerate(spec.path_nodes):
        key = f"bridge.path[{p + 1}].nodes"
        unknown = [nid for nid in ids if nid not in coords]
        if unknown:
            raise ScenarioError(Problem(key, f"node ids {unknown[:10]} are not in {spec.nodes}"))
        xyz = np.array([coords[nid] for nid in ids])
        ds = np.linalg.norm(np.diff(xyz, axis=0), axis=1)
        if np.any(ds <= 0):
            i = int(np.nonzero(ds <= 0)[0][0])
            raise ScenarioError(Problem(key, f"consecutive nodes {ids[i]} and {ids[i + 1]} are at the same place"))
        w_dof = np.array([seen.get((nid, spec.vertical_dof), -1) for nid in ids])
        if np.all(w_dof < 0):
            raise ScenarioError(Problem(key, f"none of the path's nodes has a free {spec.vertical_dof!r} DOF in {spec.dofs}"))
        paths.append(SplinePath(np.concatenate([[0.0], np.cumsum(ds)]), w_dof, float(xyz[0, 1])))

    vertical = np.array([1.0 if d == spec.vertical_dof else 0.0 for _, d in labels])
    return FEModel(M, K, tuple(labels), tuple(paths), vertical, None,
                   f"imported model {spec.stiffness_matrix.name}, {n} DOFs")
