"""M and K of an OpenSees model from OpenSees' own assembly, as an FEModel (routes modal, full).

The model file is run in this process (its domain claimed for the time,
:mod:`bridge_fmu.kernels.opensees.domain`), then OpenSees assembles the matrices
itself: with the ``GimmeMCK`` integrator one analysis step of size 0 forms
``m M + c C + k K`` in a ``FullGeneral`` system, which ``printA`` returns; once with
(1, 0, 0) for M and once with (0, 0, 1) for K. K is the tangent at the state the file
leaves (after its own gravity analysis, say): the linear routes are the model
linearised there. Equations are numbered by OpenSees (``Plain`` numberer,
``Transformation`` constraints: fixed DOFs have no equation); units are converted
to SI as for the importers. The dense FullGeneral system limits this to
:data:`MAX_DENSE_EQUATIONS` equations.
"""

from __future__ import annotations

from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from bridge_fmu.kernels.opensees.domain import DomainBusy, claim_domain, release_domain, run_model_file
from bridge_fmu.model.fe import FEModel
from bridge_fmu.model.importers.checks import check_pair, symmetric_matrix
from bridge_fmu.model.importers.opensees_layout import ModelLayout, describe_failure, fail, read_layout
from bridge_fmu.model.paths import HermitePath
from bridge_fmu.spec.units import to_si

#: Largest model whose matrices are formed (a dense n x n system: 8 n^2 bytes).
MAX_DENSE_EQUATIONS = 8000
INSTALL_HINT = ("install the optional extra: pip install 'vbi-cosim[opensees]' "
                "(and the Debian packages libblas3 liblapack3)")


@dataclass(frozen=True)
class SignedHermitePath(HermitePath):
    """A HermitePath whose slope DOF is ``r_sign`` times a rotation of the model.

    OpenSees' rotations are about global axes; the slope along a path is one of them
    up to the sign (``bridge_fmu.model.importers.opensees_layout``). The sign is applied by evaluating
    the plain Hermite path on ``[V; -V]`` with the negated rotations in the second half,
    so the shape functions are HermitePath's own.
    """

    r_sign: np.ndarray = None

    def _mapped(self, n: int) -> HermitePath:
        r = np.where((self.r_sign < 0) & (self.r_dof >= 0), self.r_dof + n, self.r_dof)
        return HermitePath(self.x, self.w_dof, r)

    def shapes(self, modes: np.ndarray):
        n = modes.shape[0]
        return self._mapped(n).shapes(np.vstack([modes, -modes]))

    def load_vectors(self, s: np.ndarray, n_dofs: int) -> np.ndarray:
        F = self._mapped(n_dofs).load_vectors(s, 2 * n_dofs)
        return F[:n_dofs] - F[n_dofs:]


class _Token:
    """The builder's claim on the domain (held weakly by the registry)."""


@contextmanager
def model_session(file: Path):
    """Run the model file in this process's OpenSees domain; yields (namespace, ops).

    The domain is claimed for the session and wiped after it.
    """
    try:
        import openseespy.opensees as ops
    except (ImportError, RuntimeError) as exc:   # openseespy raises RuntimeError without libblas/liblapack
        raise fail(file, f"type = \"opensees\" needs OpenSeesPy ({exc}); {INSTALL_HINT}") from None
    token = _Token()
    try:
        claim_domain(token, f"the builder reading {file.name}")
    except DomainBusy as exc:
        raise fail(file, str(exc)) from None
    try:
        try:
            namespace = run_model_file(str(file))
        except Exception as exc:  # the user's file may raise anything; name it with its line
            raise fail(file, describe_failure(file, exc)) from None
        yield namespace, ops
    finally:
        ops.wipe()
        release_domain(token)


def _form(ops, m: float, k: float) -> np.ndarray:
    """``m M + k K`` as OpenSees assembles it (dense, equations in OpenSees' numbering)."""
    ops.integrator("GimmeMCK", m, 0.0, k)
    ops.analysis("Transient")
    ops.analyze(1, 0.0)
    a = np.array(ops.printA("-ret"), dtype=float)
    n = int(round(np.sqrt(a.size)))
    return a.reshape(n, n)


def assemble(layout: ModelLayout, ops) -> tuple[sp.csr_matrix, sp.csr_matrix, list, dict]:
    """M and K (model units) over OpenSees' equations, the (node, DOF) of each equation and the
    equation of every (node, DOF) (-1: fixed or constrained)."""
    file = layout.file
    ops.wipeAnalysis()
    ops.system("FullGeneral")
    ops.numberer("Plain")
    ops.constraints("Transformation")
    ops.algorithm("Linear")
    n = len(ops.getNodeTags()) * layout.ndf          # an upper bound of the equations, before numbering
    if n > MAX_DENSE_EQUATIONS:
        raise fail(file, f"{n} DOFs: the modal and full routes form OpenSees' matrices in a dense system "
                         f"(at most {MAX_DENSE_EQUATIONS} DOFs); use route = \"opensees\"")
    M = _form(ops, 1.0, 0.0)
    K = _form(ops, 0.0, 1.0)
    n = M.shape[0]
    if n == 0:
        raise fail(file, "the model has no free DOFs")
    labels: list = [None] * n
    equation: dict = {}
    for node in ops.getNodeTags():
        for d, eq in enumerate(ops.nodeDOFs(node)):
            equation[(node, d + 1)] = int(eq)
            if 0 <= eq < n:
                labels[eq] = (int(node), d + 1)
    if any(lab is None for lab in labels):
        raise fail(file, "an equation of the assembled system belongs to no node DOF (constraints OpenSees "
                         "could not resolve)")
    ops.wipeAnalysis()
    return sp.csr_matrix(M), sp.csr_matrix(K), labels, equation


def _signed_paths(layout: ModelLayout, equation: dict) -> tuple:
    paths = []
    for p, path in enumerate(layout.paths):
        w = np.array([equation[(n, layout.vertical_dof)] for n in path.nodes], dtype=int)
        r = np.array([equation[(n, path.rotation_dof)] for n in path.nodes], dtype=int)
        if np.all(w < 0):
            raise fail(layout.file, f"paths[{p + 1}]: none of the path's nodes has a free DOF {layout.vertical_dof}")
        paths.append(SignedHermitePath(path.x, w, r, r_sign=np.full(w.size, path.rotation_sign)))
    return tuple(paths)


def load_opensees(file: Path) -> FEModel:
    """The linear FE model (SI) of an OpenSees model file, for the modal and full routes."""
    with model_session(file) as (namespace, ops):
        layout = read_layout(namespace, file)
        mp_nodes = set(ops.getConstrainedNodes())
        for p, path in enumerate(layout.paths):
            for n in path.nodes:
                for d in (layout.vertical_dof, path.rotation_dof):
                    if n in mp_nodes and d in ops.getConstrainedDOFs(n):
                        raise fail(file, f"paths[{p + 1}]: DOF {d} of node {n} is constrained by an MP "
                                         f"constraint (equalDOF, rigid link); the modal and full routes need the "
                                         f"path nodes' own DOFs")
        M, K, labels, equation = assemble(layout, ops)
        n_elements = len(ops.getEleTags())
    M = symmetric_matrix(M, file, "bridge.model", "mass matrix from OpenSees")
    K = symmetric_matrix(K, file, "bridge.model", "tangent stiffness matrix from OpenSees")
    text_labels = tuple((n, f"DOF{d}") for n, d in labels)
    check_pair(M, K, text_labels, file, "bridge.model")
    translational = np.array([layout.translational(d) for _, d in labels])
    M, K = to_si(M, K, translational, layout.units)
    vertical = np.array([1.0 if d == layout.vertical_dof else 0.0 for _, d in labels])
    desc = (f"OpenSees model {file.name}, {len(labels)} equations, {n_elements} elements"
            + ("" if layout.units.is_si else f", converted from {layout.units.name}"))
    return FEModel(M, K, text_labels, _signed_paths(layout, equation), vertical, None, desc)
