"""The full-order bridge FMU's slave: a thin pythonfmu adapter over ``full_kernels``.

Inside the FMU this file, the package ``full_kernels``, the module ``fmu_ports`` and
the model data (``bridge_full_model.npz``, ``ports.json``) sit in ``resources/``; it
needs numpy, scipy and pythonfmu's runtime, nothing of vbi-cosim.

Per exchange interval [t, t + h] (../shared/INTERFACE.md): the load vector is taken
linear in time from ``f0 = G(s)^T Fz`` to ``f1 = G(s + v h)^T (Fz + dFz h)`` (G: the
path rows of the FE model) and the FE equations are integrated over equal sub-steps
no longer than the model's ``time_step``; the step matrix is factorised once per
sub-step size. Outputs are evaluated at the contacts' current ``s`` with total time
derivatives along the moving point.
"""

import math
import os

import numpy as np
import scipy.sparse as sp
from pythonfmu import Fmi2Slave

try:
    from full_kernels import (NewmarkMethod, PathOperator, StepMatrices, initial_acceleration, load_vector, locate,
                              newmark_step, point_values, powers)
    from fmu_ports import ContactSlave
except ImportError:  # imported from the source tree (tests of the slave class)
    from bridge_fmu.full_kernels import (NewmarkMethod, PathOperator, StepMatrices, initial_acceleration, load_vector,
                                         locate, newmark_step, point_values, powers)
    from vbi_common.fmu_ports import ContactSlave

MODEL_FILE = "bridge_full_model.npz"
#: How many sub-step sizes keep their factorisation.
FACTORISATION_CACHE_SIZE = 4


class VbiFullBridge(ContactSlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "Full-order linear FE bridge loaded by moving contact points (vbi-cosim)"

    _state_attrs = ("U", "started", "s_eval")

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_ports(self.resources)
        with np.load(os.path.join(self.resources, MODEL_FILE), allow_pickle=False) as data:
            d = {k: data[k] for k in data.files}
        n = self.n_dofs = int(d["n_dofs"])

        def csr(name):
            return sp.csr_matrix((d[f"{name}_data"], d[f"{name}_indices"], d[f"{name}_indptr"]), shape=(n, n))

        self.M, self.K = csr("M"), csr("K")
        self.C = csr("C") if bool(d["has_C"]) else None
        beta, gamma, am, af = (float(x) for x in d["method"])
        self.method = NewmarkMethod("from model data", beta, gamma, am, af)
        self.time_step = float(d["time_step"])
        self.ops = [PathOperator(d[f"path{p}_breaks"], d[f"path{p}_idx"], d[f"path{p}_val"])
                    for p in range(int(d["n_paths"]))]
        contact_path = d["contact_path"].astype(int)
        n_c = contact_path.size
        idx = self.port_index

        self._init_contacts(n_c)
        self.groups = [(p, np.nonzero(contact_path == p)[0]) for p in range(len(self.ops)) if np.any(contact_path == p)]
        names = [str(x) for x in d["monitor_names"]]
        self.has_moment = bool(d["has_moment"])
        self.monitors = []          # (path, names' positions, seg, P, EI)
        mon_path, mon_s, mon_EI = d["monitor_path"].astype(int), d["monitor_s"], d["monitor_EI"]
        for p in sorted(set(mon_path.tolist())):
            k = np.nonzero(mon_path == p)[0]
            seg, x, on = locate(self.ops[p].breaks, mon_s[k])
            self.monitors.append((p, k, seg, powers(x, on), mon_EI[k]))
        self.i_m_uz = np.array([idx[f"monitor.{m}.uz"] for m in names], dtype=int)
        self.i_m_az = np.array([idx[f"monitor.{m}.az"] for m in names], dtype=int)
        self.i_m_My = np.array([idx[f"monitor.{m}.My"] for m in names], dtype=int) if self.has_moment else None
        self.U = np.zeros((3, n))                   # rows: u, v, a
        self.started = False
        self._factorisations = {}

    def _load(self, s, F):
        f = np.zeros(self.n_dofs)
        for p, k in self.groups:
            seg, x, on = locate(self.ops[p].breaks, s[k])
            f += load_vector(self.ops[p], seg, powers(x, on), F[k], self.n_dofs)
        return f

    def _step_matrices(self, h):
        mats = self._factorisations.get(h)
        if mats is None:
            if len(self._factorisations) >= FACTORISATION_CACHE_SIZE:
                self._factorisations.pop(next(iter(self._factorisations)))
            mats = self._factorisations[h] = StepMatrices.factorise(self.M, self.C, self.K, h, self.method)
        return mats

    def _compute_outputs(self):
        vals = self.values
        if not self.started:
            # before the first step the acceleration follows the loads set at the start time
            self.U[2] = initial_acceleration(self.M, self.C, self.K, self.U[0], self.U[1],
                                             self._load(vals[self.i_s], vals[self.i_F]))
        s, v = self.s_eval, vals[self.i_v]
        Ut = self.U.T
        for p, k in self.groups:
            seg, x, on = locate(self.ops[p].breaks, s[k])
            u, du, ddu = point_values(self.ops[p], seg, powers(x, on), Ut)
            vk = v[k]
            vals[self.i_uz[k]] = u[:, 0]
            vals[self.i_duz[k]] = u[:, 1] + vk * du[:, 0]
            vals[self.i_dduz[k]] = u[:, 2] + 2.0 * vk * du[:, 1] + vk * vk * ddu[:, 0]
        for p, k, seg, P, EI in self.monitors:
            u, _, ddu = point_values(self.ops[p], seg, P, Ut)
            vals[self.i_m_uz[k]] = u[:, 0]
            vals[self.i_m_az[k]] = u[:, 2]
            if self.has_moment:
                vals[self.i_m_My[k]] = EI * ddu[:, 0]

    def do_step(self, current_time, step_size):
        vals = self.values
        s, v = vals[self.i_s], vals[self.i_v]
        F, dF = vals[self.i_F], vals[self.i_dF]
        f0 = self._load(s, F)
        f1 = self._load(s + v * step_size, F + dF * step_size)
        if not self.started:
            self.U[2] = initial_acceleration(self.M, self.C, self.K, self.U[0], self.U[1], f0)
        n_sub = max(1, math.ceil(step_size / self.time_step - 1e-9)) if self.time_step > 0 else 1
        mats = self._step_matrices(step_size / n_sub)
        u, vel, a = self.U
        fa = f0
        for i in range(1, n_sub + 1):
            fb = f1 if i == n_sub else f0 + (f1 - f0) * (i / n_sub)
            u, vel, a = newmark_step(u, vel, a, fa, fb, mats)
            fa = fb
        self.U = np.stack([u, vel, a])
        self.s_eval = s + v * step_size
        self.started = True
        self._dirty = True
        return True
