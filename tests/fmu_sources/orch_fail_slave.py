"""Test FMU that fails on purpose: y = t until ``fail_at``, then an error.

``mode`` 0: fmi2DoStep returns an error status (fmi2Discard) for the step starting
at ``fail_at``; ``mode`` 2: it raises, which pythonfmu turns into fmi2Fatal (do not
use in-process: pythonfmu 0.7.0 then corrupts the host's heap);
``mode`` 1: the output y becomes NaN from ``fail_at`` on.
Input u (N) is passed through to ``echo`` so that it can sit in a coupled system.
"""

from pythonfmu import Fmi2Slave

from fmu_ports import ArraySlave


class OrchFail(ArraySlave, Fmi2Slave):
    author = "vbi-cosim"
    description = "fails at fail_at"

    def __init__(self, **kwargs):
        super().__init__(**kwargs)
        self._init_ports(self.resources)

    def _compute_outputs(self):
        p = self.port_index
        self.values[p["echo"]] = self.values[p["u"]]

    def do_step(self, current_time, step_size):
        p = self.port_index
        fail_at = self.values[p["fail_at"]]
        t_end = current_time + step_size
        if current_time >= fail_at - 1e-9 * max(1.0, abs(fail_at)):
            mode = self.values[p["mode"]]
            if mode == 0:
                return False  # pythonfmu 0.7.0 answers fmi2Discard
            if mode == 2:
                # pythonfmu 0.7.0 answers fmi2Fatal; it has no way to return fmi2Error
                raise RuntimeError(f"failing on purpose at t = {current_time} s")
            self.values[p["y"]] = float("nan")
        else:
            self.values[p["y"]] = t_end
        self._dirty = True
        return True
