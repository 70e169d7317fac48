"""Test FMU: a mass tied by a coupling spring to a moving point, returning the spring force.

    x_in(t) --[kc]-- (m) --[k]-- ground

Inputs x (m) and its slope dx (m/s), the displacement of the point the coupling
spring is tied to, linear over each step; output F = kc (x2 - x) (N), the force the
spring exerts on that point (direct feedthrough from x). Exact for a linear x(t).
"""

import numpy as np
from pythonfmu import Fmi2Slave
from scipy.linalg import expm

from fmu_ports import ArraySlave


class OrchSpringMass(ArraySlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "mass on a coupling spring, returns the spring force"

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
            m, k, kc = self.values[p["m"]], self.values[p["k"]], self.values[p["kc"]]
            a = np.zeros((4, 4))
            a[0, 1] = 1.0
            a[1, 0] = -(k + kc) / m
            a[1, 2] = kc / m
            a[2, 3] = 1.0
            self._cache[h] = expm(a * h)
        return self._cache[h]

    def _compute_outputs(self):
        p = self.port_index
        self.values[p["x2"]] = self.z[0]
        self.values[p["F"]] = self.values[p["kc"]] * (self.z[0] - self.values[p["x"]])

    def do_step(self, current_time, step_size):
        p = self.port_index
        w = np.array([self.z[0], self.z[1], self.values[p["x"]], self.values[p["dx"]]])
        self.z = (self._transition(step_size) @ w)[:2]
        self._dirty = True
        return True
