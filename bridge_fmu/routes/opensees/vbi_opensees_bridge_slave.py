"""The OpenSees-route bridge FMU's slave: OpenSees integrates the user's model, we load it.

Inside the FMU this file, the packages ``opensees_kernels`` and ``full_kernels``, the
module ``fmu_ports``, the model file (``vbi_opensees_model.py``) and the model data
sit in ``resources/``; it needs numpy, openseespy and pythonfmu's runtime in the
importing Python.

Life cycle: ``fmi2EnterInitializationMode`` claims the process's one OpenSees domain,
runs the model file (its own gravity analysis included), checks the path nodes
against the build, replaces the analysis by the transient one of the scenario and
takes the displacements it leaves as the reference: outputs are displacements from
that state. A second instance in the process is refused (its first step answers
fmi2Discard, the message logged and printed on stderr). ``fmi2Terminate`` and
``fmi2FreeInstance`` give the domain back. No FMU state: OpenSees' domain cannot be
saved and restored, so ``canGetAndSetFMUstate = false``.

Per exchange interval [t, t + h] (docs/interface.md, "One exchange interval"): the contact loads
``G(s)^T Fz`` at t and ``G(s + v h)^T (Fz + dFz h)`` at t + h, linear in between, enter
OpenSees as nodal loads on the deck nodes (Hermite shape functions of the deck
elements); OpenSees advances (Newmark or HHT, sub-steps, halving on failure); outputs
at the contacts' current ``s`` with total time derivatives along the moving point.
"""

import json
import os
import sys

import numpy as np
from pythonfmu import Fmi2Slave
from pythonfmu.enums import Fmi2Status

try:
    from fmu_ports import ContactSlave
    from full_kernels import PathOperator, load_vector, locate, point_values, powers
    from opensees_kernels import (
        AnalysisOptions,
        DomainBusy,
        IntervalLoads,
        advance,
        claim_domain,
        release_domain,
        run_model_file,
        setup_transient,
    )
except ImportError:  # imported from the source tree (tests), not from inside an FMU
    from bridge_fmu.kernels.full import PathOperator, load_vector, locate, point_values, powers
    from bridge_fmu.kernels.opensees import (
        AnalysisOptions,
        DomainBusy,
        IntervalLoads,
        advance,
        claim_domain,
        release_domain,
        run_model_file,
        setup_transient,
    )
    from vbi_common.fmu_ports import ContactSlave

MODEL_FILE = "vbi_opensees_model.py"
DATA_FILE = "bridge_opensees_model.npz"
OPTIONS_FILE = "bridge_opensees_options.json"
#: Path node coordinates may differ from the build's by this much (model length units, relative).
COORD_TOLERANCE = 1e-9


class VbiOpenSeesBridge(ContactSlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "Bridge model integrated by OpenSees, loaded by moving contact points (vbi-cosim)"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_ports(self.resources)
        with np.load(os.path.join(self.resources, DATA_FILE), allow_pickle=False) as data:
            d = {k: data[k] for k in data.files}
        with open(os.path.join(self.resources, OPTIONS_FILE), encoding="utf-8") as f:
            options = json.load(f)
        a = options["analysis"]
        a["rayleigh"] = tuple(a["rayleigh"])
        self.opts = AnalysisOptions(**a)
        self.model_name = options["model_name"]
        self.node, self.dof, self.scale = d["node"], d["dof"], d["scale"]
        self.ndf = int(d["ndf"])
        length, _, force = (float(x) for x in d["units"])
        self.load_scale = self.scale / (force * length)        # path-DOF force (N, N m) -> model load
        self.check_nodes, self.check_coords = d["check_nodes"], d["check_coords"]
        self.ops_paths = [PathOperator(d[f"path{p}_breaks"], d[f"path{p}_idx"], d[f"path{p}_val"])
                          for p in range(int(d["n_paths"]))]
        contact_path = d["contact_path"].astype(int)
        n_c = contact_path.size
        idx = self.port_index

        self._init_contacts(n_c)
        self.groups = [(p, np.nonzero(contact_path == p)[0]) for p in range(len(self.ops_paths))
                       if np.any(contact_path == p)]
        names = [str(x) for x in d["monitor_names"]]
        mon_path, mon_s = d["monitor_path"].astype(int), d["monitor_s"]
        self.monitors = []          # (path, names' positions, seg, P)
        for p in sorted(set(mon_path.tolist())):
            k = np.nonzero(mon_path == p)[0]
            seg, x, on = locate(self.ops_paths[p].breaks, mon_s[k])
            self.monitors.append((p, k, seg, powers(x, on)))
        self.i_m_uz = np.array([idx[f"monitor.{m}.uz"] for m in names], dtype=int)
        self.i_m_az = np.array([idx[f"monitor.{m}.az"] for m in names], dtype=int)
        self.nodes_of_dofs = np.unique(self.node)
        self._rows_of = {int(n): np.nonzero(self.node == n)[0] for n in self.nodes_of_dofs}
        self.U = np.zeros((self.node.size, 3))                             # path DOFs: u, v, a (from the reference)
        self.u_ref = np.zeros(self.node.size)
        self.start_time = 0.0
        self.opened = False
        self.refusal = None
        self.loads = IntervalLoads()

    # -- the OpenSees domain ------------------------------------------------------
    def _say(self, message):
        self.log(message, status=Fmi2Status.error)
        print(f"vbi OpenSees bridge {self.instance_name!r}: {message}", file=sys.stderr, flush=True)

    def setup_experiment(self, start_time, stop_time=None, tolerance=None):
        self.start_time = float(start_time)

    def enter_initialization_mode(self):
        self._open()

    def _open(self):
        if self.opened or self.refusal:
            return
        try:
            claim_domain(self, f"FMU instance {self.instance_name!r}")
        except DomainBusy as exc:
            self.refusal = str(exc)
            self._say(self.refusal)
            return
        import openseespy.opensees as ops
        try:
            run_model_file(os.path.join(self.resources, MODEL_FILE))
            self._check_model(ops)
            setup_transient(self.opts)
            ops.setTime(self.start_time)
        except Exception as exc:  # the user's file or OpenSees may raise anything: report it, refuse to step
            self.refusal = f"the model file {self.model_name} could not be set up: {type(exc).__name__}: {exc}"
            release_domain(self)
            self._say(self.refusal)
            return
        self.opened = True
        self.u_ref = self._read(self.nodes_of_dofs)[:, 0].copy()
        self._dirty = True

    def _check_model(self, ops):
        known = set(ops.getNodeTags())
        for n, xyz in zip(self.check_nodes.tolist(), self.check_coords):
            if n not in known:
                raise ValueError(f"path node {n} is not in the model (the file built another model than at build)")
            c = np.array(ops.nodeCoord(n), dtype=float)
            if np.max(np.abs(c - xyz)) > COORD_TOLERANCE * max(1.0, np.max(np.abs(xyz))):
                raise ValueError(f"path node {n} is at {c.tolist()}, at build it was at {xyz.tolist()}")

    def _read(self, nodes):
        """Path DOF values (u, v, a) of the path DOFs of ``nodes``, in SI, from OpenSees."""
        import openseespy.opensees as ops

        U = self.U.copy()
        for n in nodes.tolist():
            k = self._rows_of[n]
            dofs, scale = self.dof[k], self.scale[k]
            U[k, 0] = np.asarray(ops.nodeDisp(n))[dofs] * scale
            U[k, 1] = np.asarray(ops.nodeVel(n))[dofs] * scale
            U[k, 2] = np.asarray(ops.nodeAccel(n))[dofs] * scale
        return U

    def terminate(self):
        if self.opened:
            if self._dirty:
                self._compute_outputs()
                self._dirty = False
            self.loads = IntervalLoads()
            self.opened = False
        release_domain(self)

    def __del__(self):
        try:
            release_domain(self)
        except Exception:  # interpreter teardown: the registry may be gone already
            pass

    def _get_fmu_state(self):
        raise RuntimeError("the OpenSees bridge cannot save its state: OpenSees' domain cannot be copied "
                           "(canGetAndSetFMUstate = false); use a non-iterative coupling scheme")

    def _set_fmu_state(self, state):
        self._get_fmu_state()

    # -- loads and outputs --------------------------------------------------------
    def _nodal_loads(self, s, F):
        """Model-unit nodal loads of contact forces F (N) at s (m): {node: ndarray (ndf,)}."""
        Q = np.zeros(self.node.size)
        for p, k in self.groups:
            seg, x, on = locate(self.ops_paths[p].breaks, s[k])
            Q += load_vector(self.ops_paths[p], seg, powers(x, on), F[k], self.node.size)
        hit = np.nonzero(Q)[0]
        loads = {}
        for j in hit.tolist():
            vec = loads.setdefault(int(self.node[j]), np.zeros(self.ndf))
            vec[self.dof[j]] += Q[j] * self.load_scale[j]
        return loads

    def _compute_outputs(self):
        if not self.opened:
            return
        vals = self.values
        s, v = self.s_eval, vals[self.i_v]
        points = []
        for p, k in self.groups:
            seg, x, on = locate(self.ops_paths[p].breaks, s[k])
            points.append((p, k, seg, powers(x, on), True))
        points += [(p, k, seg, P, False) for p, k, seg, P in self.monitors]
        used = np.unique(np.concatenate([self.ops_paths[p].idx[seg].ravel() for p, _, seg, _, _ in points]))
        U = self._read(np.unique(self.node[used]))
        U[:, 0] -= self.u_ref
        for p, k, seg, P, contact in points:
            u, du, ddu = point_values(self.ops_paths[p], seg, P, U)
            if contact:
                vk = v[k]
                vals[self.i_uz[k]] = u[:, 0]
                vals[self.i_duz[k]] = u[:, 1] + vk * du[:, 0]
                vals[self.i_dduz[k]] = u[:, 2] + 2.0 * vk * du[:, 1] + vk * vk * ddu[:, 0]
            else:
                vals[self.i_m_uz[k]] = u[:, 0]
                vals[self.i_m_az[k]] = u[:, 2]

    def do_step(self, current_time, step_size):
        if not self.opened and not self.refusal:
            self._open()
        if self.refusal:
            self._say(self.refusal)
            return False
        vals = self.values
        s, v = vals[self.i_s].copy(), vals[self.i_v].copy()
        F, dF = vals[self.i_F].copy(), vals[self.i_dF].copy()
        self.loads.apply(current_time, step_size, self._nodal_loads(s, F),
                         self._nodal_loads(s + v * step_size, F + dF * step_size))
        failure = advance(current_time, step_size, self.opts)
        if failure is not None:
            self._say(failure)
            return False
        self.s_eval = s + v * step_size
        self._dirty = True
        return True
