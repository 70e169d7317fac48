"""A trivial FMU for tests and benchmarks: y = k * u, plus a clock x = t."""

from pythonfmu import Fmi2Slave

from fmu_ports import ArraySlave


class VbiGain(ArraySlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "y = k u"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_ports(self.resources)
        self._u = self.port_index["u"]
        self._k = self.port_index["k"]
        self._y = self.port_index["y"]
        self._t = self.port_index["t"]

    def _compute_outputs(self):
        self.values[self._y] = self.values[self._k] * self.values[self._u]

    def do_step(self, current_time, step_size):
        self.values[self._t] = current_time + step_size
        self._dirty = True
        return True
