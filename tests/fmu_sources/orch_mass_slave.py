"""Test FMU: a mass on a spring to ground, driven by a force linear over each step.

    ground --[k]-- (m) <-- F(t) = F + dF (t - t_n)

Inputs F (N) and its slope dF (N/s); outputs x (m), v (m/s). The step is exact for
a force linear in time (matrix exponential of the augmented system), so the only
errors in a coupled run are the master's.
"""

import numpy as np
from pythonfmu import Fmi2Slave
from scipy.linalg import expm

from fmu_ports import ArraySlave


class OrchMass(ArraySlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "mass on a spring, exact for a linear force"

    _state_attrs = ("z",)

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_ports(self.resources)
        self.z = np.zeros(2)
        self._cache = {}

    def exit_initialization_mode(self):
        p = self.port_index
        self.z = np.array([self.values[p["x0"]], self.values[p["v0"]]])
        self._dirty = True

    def _transition(self, h):
        if h not in self._cache:
            p = self.port_index
            m, k = self.values[p["m"]], self.values[p["k"]]
            a = np.zeros((4, 4))
            a[0, 1] = 1.0
            a[1, 0] = -k / m
            a[1, 2] = 1.0 / m
            a[2, 3] = 1.0
            self._cache[h] = expm(a * h)
        return self._cache[h]

    def _compute_outputs(self):
        p = self.port_index
        self.values[p["x"]] = self.z[0]
        self.values[p["v"]] = self.z[1]

    def do_step(self, current_time, step_size):
        p = self.port_index
        w = np.array([self.z[0], self.z[1], self.values[p["F"]], self.values[p["dF"]]])
        self.z = (self._transition(step_size) @ w)[:2]
        self._dirty = True
        return True
