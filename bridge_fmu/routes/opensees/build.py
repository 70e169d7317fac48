"""Model data and FMU of the OpenSees route (``route = "opensees"``).

Called by :func:`bridge_fmu.build.build_bridge_fmu` with the port table (the ports of
the modal bridge FMU). The model file is run here once to check it and to lay out
the paths; the FMU carries the file (``resources/vbi_opensees_model.py``) and runs it
again in the importing process.

The paths are evaluated on a small vector of *path DOFs*: each path node's vertical
displacement (in m) and its slope rotation times the sign that makes it ``dw/ds``
(:mod:`bridge_fmu.model.importers.opensees_layout`). A :class:`~bridge_fmu.model.paths.HermitePath` over
those DOFs gives, through :func:`bridge_fmu.model.operators.path_operator`, the same
sparse rows the full-order route uses: loads ``G^T F`` and deflections ``G q``.

Damping: the model's own (``ops.rayleigh`` in the file) unless the scenario gives
``rayleigh = {alpha, beta}`` (``alpha M + beta K_initial``) or a ``damping_ratio``
(the full route's Rayleigh fit at the lowest and highest kept mode of the model
linearised at its initial state); a list of modal ratios is refused.
"""

from __future__ import annotations

import io
import json
from collections.abc import Sequence
from dataclasses import asdict
from pathlib import Path

import numpy as np

from bridge_fmu.kernels.opensees import AnalysisOptions
from bridge_fmu.kernels.opensees.stepping import PATTERN_TAGS
from bridge_fmu.model.importers.opensees import model_session
from bridge_fmu.model.importers.opensees_layout import ModelLayout, fail, read_layout
from bridge_fmu.model.operators import path_operator
from bridge_fmu.model.paths import HermitePath
from bridge_fmu.spec.opensees import OpenSeesSpec
from vbi_common.errors import Problem, ScenarioError
from vbi_common.packaging.pythonfmu_build import DefaultExperiment, build_fmu

HERE = Path(__file__).resolve().parent
SLAVE_SCRIPT = HERE / "vbi_opensees_bridge_slave.py"
#: The packages the slave imports inside the FMU, by the names it imports them as.
KERNELS = {"opensees_kernels": HERE.parents[1] / "kernels" / "opensees",
           "full_kernels": HERE.parents[1] / "kernels" / "full"}
MODEL_FILE = "vbi_opensees_model.py"         # the user's file inside the FMU (a name nothing imports)
DATA_FILE = "bridge_opensees_model.npz"
OPTIONS_FILE = "bridge_opensees_options.json"
#: OpenSees keeps one domain per process: one instance at a time, and no FMU state.
CAPABILITIES = {"canGetAndSetFMUstate": False, "canSerializeFMUstate": False,
                "canBeInstantiatedOnlyOncePerProcess": True}


def path_dofs(layout: ModelLayout) -> tuple[np.ndarray, np.ndarray, np.ndarray, list]:
    """The path DOF table and a HermitePath over it per path.

    Returns
    -------
    node, dof, scale : ndarray, shape (n_path_dofs,)
        Node tag, 0-based DOF index and the factor from the model's DOF value to the
        path DOF (m per length unit for deflections, +-1 for slope rotations).
    paths : list of HermitePath
    """
    index: dict = {}

    def entry(node: int, dof: int, scale: float) -> int:
        return index.setdefault((node, dof, scale), len(index))

    paths = []
    L = layout.units.length
    for path in layout.paths:
        w = np.array([entry(n, layout.vertical_dof - 1, L) for n in path.nodes])
        r = np.array([entry(n, path.rotation_dof - 1, path.rotation_sign) for n in path.nodes])
        paths.append(HermitePath(path.x, w, r))
    keys = list(index)
    return (np.array([k[0] for k in keys], dtype=np.int64), np.array([k[1] for k in keys], dtype=np.int64),
            np.array([k[2] for k in keys], dtype=float), paths)


def rayleigh_of(spec) -> tuple[tuple, str]:
    """(alpha_M, beta_K0) for OpenSees, or () for the model's own damping; and a description."""
    from bridge_fmu.routes.full.build import rayleigh_fit

    d = spec.damping
    if d.kind == "rayleigh":
        return (d.alpha, d.beta), f"Rayleigh alpha = {d.alpha:g} 1/s, beta = {d.beta:g} s (initial stiffness)"
    if d.kind == "per_mode":
        raise ScenarioError(Problem("bridge.damping_ratio", "a list of modal damping ratios has no equivalent in "
                                    "OpenSees; give one damping_ratio or rayleigh = {alpha, beta} for "
                                    "route = \"opensees\""), spec.source)
    if d.ratio == 0.0:
        return (), "the model file's own damping"
    from bridge_fmu.model.importers.opensees import load_opensees
    from bridge_fmu.reduction.modal import solve_eigenmodes

    fe = load_opensees(spec.model)
    w2, _ = solve_eigenmodes(fe.K, fe.M, spec.modes, spec.max_frequency, spec.solver, check_rigid=True)
    w = np.sqrt(w2)
    alpha, beta = rayleigh_fit(float(w[0]), float(w[-1]), d.ratio)
    return (alpha, beta), (f"Rayleigh fit of damping ratio {d.ratio:g} at {w[0] / 2 / np.pi:.4g} and "
                           f"{w[-1] / 2 / np.pi:.4g} Hz (alpha = {alpha:.4g} 1/s, beta = {beta:.4g} s)")


def _check(spec, layout: ModelLayout, ops, contact_paths: Sequence[int]) -> None:
    n = len(layout.paths)
    bad = [p for p in contact_paths if not 1 <= p <= n]
    if bad:
        raise ScenarioError(Problem("vehicle", f"contacts on path(s) {bad}, but {layout.file.name} defines "
                                    f"{n} path(s) (1..{n})"), spec.source)
    for m in spec.monitors:
        if m.path > n or m.s > layout.paths[m.path - 1].x[-1]:
            length = f"length {layout.paths[m.path - 1].x[-1]:g} m" if m.path <= n else f"{n} path(s)"
            raise ScenarioError(Problem("bridge.monitor", f"monitor {m.name!r} at s = {m.s} m on path {m.path} is "
                                        f"off the model's paths ({length})"), spec.source)
    clash = sorted(set(PATTERN_TAGS) & set(ops.getPatterns()))
    if clash:
        raise fail(layout.file, f"load pattern tag(s) {clash} are reserved for the contact loads of vbi-cosim")


def opensees_model_data(spec, contact_paths: Sequence[int]) -> tuple[bytes, bytes, str]:
    """The ``.npz`` and options JSON the OpenSees-route FMU runs on, and a description."""
    with model_session(spec.model) as (namespace, ops):
        layout = read_layout(namespace, spec.model)
        _check(spec, layout, ops, contact_paths)
        n_nodes, n_elements = len(ops.getNodeTags()), len(ops.getEleTags())
    node, dof, scale, paths = path_dofs(layout)
    arrays: dict[str, np.ndarray] = {
        "node": node, "dof": dof, "scale": scale, "n_paths": np.array(len(paths)), "ndf": np.array(layout.ndf),
        "contact_path": np.array([p - 1 for p in contact_paths], dtype=int),
        "units": np.array([layout.units.length, layout.units.mass, layout.units.force]),
        "monitor_names": np.array([m.name for m in spec.monitors], dtype=str),
        "monitor_path": np.array([m.path - 1 for m in spec.monitors], dtype=int),
        "monitor_s": np.array([m.s for m in spec.monitors], dtype=float),
        "check_nodes": np.array(sorted(layout.coords), dtype=np.int64),
        "check_coords": np.array([layout.coords[n] for n in sorted(layout.coords)], dtype=float)}
    for p, path in enumerate(paths):
        op = path_operator(path)
        arrays.update({f"path{p}_breaks": op.breaks, f"path{p}_idx": op.idx, f"path{p}_val": op.val})
    buf = io.BytesIO()
    np.savez(buf, **arrays)
    rayleigh, damping_text = rayleigh_of(spec)
    o = spec.opensees or OpenSeesSpec()
    opts = AnalysisOptions(o.integrator, o.alpha, o.algorithm, o.test, o.tolerance, o.max_iterations,
                           o.time_step or 0.0, o.max_halvings, tuple(float(x) for x in rayleigh))
    options = json.dumps({"analysis": asdict(opts), "model_name": spec.model.name}, indent=1).encode()
    integ = "Newmark average acceleration" if o.integrator == "newmark" else f"HHT alpha = {o.alpha:g}"
    sub = f"steps <= {o.time_step:g} s" if o.time_step else "one step per exchange interval"
    text = (f"OpenSees model {spec.model.name} ({n_nodes} nodes, {n_elements} elements, {len(paths)} path(s)) "
            f"integrated by OpenSees: {integ}, {o.algorithm}, {sub}, {damping_text}")
    return buf.getvalue(), options, text


def build_opensees_fmu(spec, ports, dest: Path, contact_paths: Sequence[int]) -> Path:
    """Build the OpenSees-route bridge FMU (pythonfmu; needs numpy and openseespy where it runs)."""
    data, options, text = opensees_model_data(spec, contact_paths)
    return build_fmu(
        SLAVE_SCRIPT, Path(dest), ports, runtime=KERNELS,
        data_files={DATA_FILE: data, OPTIONS_FILE: options, MODEL_FILE: Path(spec.model).read_bytes()},
        description=f"vbi-cosim bridge: {text}; {len(contact_paths)} contact(s)",
        default_experiment=DefaultExperiment(0.0, 1.0, 1e-3), capabilities=CAPABILITIES,
    )
