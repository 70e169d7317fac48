"""Master algorithms with a fixed exchange step: Jacobi, Gauss-Seidel, iterative.

Each scheme's :meth:`~orchestrator.cosim.master.Master._advance` decides which input
values each FMU sees over an interval and in which order the FMUs step; the checks
and bookkeeping are the base class's (:mod:`orchestrator.cosim.master`).
"""

from __future__ import annotations

import numpy as np

from orchestrator.cosim.extrapolation import EXTRAPOLATION
from orchestrator.cosim.master import HISTORY, IterationOptions, Master
from vbi_common.errors import SimulationError

__all__ = ["SCHEMES", "GaussSeidelMaster", "IterationOptions", "IterativeMaster", "JacobiMaster", "Master"]


class JacobiMaster(Master):
    """All FMUs step in parallel on inputs extrapolated from the past."""

    name = "jacobi"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._interp = np.zeros(len(self.conns), dtype=bool)

    def _advance(self, t: float, h: float) -> None:
        wv, ws = self._weights(self._interp)
        values = (wv * self.stack).sum(axis=0)
        slopes = (ws * self.stack).sum(axis=0)
        for inst in range(len(self.adapters)):
            self._set_inputs(inst, values, slopes)
        for a in self.adapters:
            a.do_step(t, h)


class GaussSeidelMaster(Master):
    """FMUs step one after another; later ones interpolate the new outputs of earlier ones."""

    name = "gauss-seidel"

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        position = {inst: k for k, inst in enumerate(self.assembly.order)}
        self._interp = np.array([position[c.source.instance] < position[c.target.instance]
                                 for c in self.conns], dtype=bool)
        self._has_inputs = {c.target.instance for c in self.conns}
        # only outputs an FMU later in the order interpolates need reading mid-step; the
        # rest of row 0 is overwritten with the settled values at the end of the step
        self._feeds_later = {c.source.instance for c, later in zip(self.conns, self._interp) if later}

    def _advance(self, t: float, h: float) -> None:
        wv, ws = self._weights(self._interp)
        newest = self.stack[0]  # filled with y_{n+1} as each source steps
        for inst in self.assembly.order:
            if inst in self._has_inputs:
                values = (wv * self.stack).sum(axis=0)
                slopes = (ws * self.stack).sum(axis=0)
                self._set_inputs(inst, values, slopes)
            self.adapters[inst].do_step(t, h)
            if inst in self._feeds_later:
                self._read_outputs(inst, newest)


class IterativeMaster(Master):
    """Jacobi steps repeated from saved FMU states until the interface converges.

    The unknowns are the interface values at ``t_{n+1}``. Each iteration restores
    every FMU to ``t_n``, interpolates the inputs between ``y_n`` and the current
    estimate, steps all FMUs, sets the inputs to the estimate's end values and reads
    the outputs back: ``x -> G(x)``. The fixed point ``x = G(x)`` is found with
    Aitken's dynamic relaxation (Küttler and Wall 2008).
    """

    name = "iterative"
    iterative = True

    def __init__(self, *args, **kwargs):
        super().__init__(*args, **kwargs)
        self._interp = np.ones(len(self.conns), dtype=bool)

    def _advance(self, t: float, h: float) -> None:
        opts = self.iteration
        # first estimate of y_{n+1}: the Jacobi extrapolation's end value
        x = (self._end_weights() * self.history).sum(axis=0)
        wv, ws = self._weights(self._interp)
        states = [a.get_state() for a in self.adapters]
        try:
            omega = opts.relaxation
            r_prev = None
            g = np.empty_like(x)
            for k in range(1, opts.max_iterations + 1):
                if k > 1:
                    for a, s in zip(self.adapters, states):
                        a.set_state(s)
                self.stack[0] = x
                values = (wv * self.stack).sum(axis=0)
                slopes = (ws * self.stack).sum(axis=0)
                for inst in range(len(self.adapters)):
                    self._set_inputs(inst, values, slopes)
                for a in self.adapters:
                    a.time = t
                    a.do_step(t, h)
                for inst, idx, vrs in self.targets:
                    self.adapters[inst].set_real_array(vrs, x[idx])
                for inst in range(len(self.adapters)):
                    self._read_outputs(inst, g)
                r = g - x
                scale = np.maximum(np.maximum(self.scale, np.abs(g)), 1e-300)
                residual = float(np.max(np.abs(r) / scale)) if r.size else 0.0
                if not np.isfinite(residual):
                    bad = int(np.flatnonzero(~np.isfinite(g))[0]) if (~np.isfinite(g)).any() else 0
                    c = self.conns[bad]
                    raise SimulationError("non-finite interface value during iteration",
                                          time=t + h, fmu=self.assembly.names[c.source.instance],
                                          variable=c.source.variable.name)
                if residual <= opts.tolerance:
                    break
                if r_prev is not None:
                    dr = r - r_prev
                    denom = float(dr @ dr)
                    if denom > 0.0:
                        omega = -omega * float(r_prev @ dr) / denom
                x = x + omega * r
                r_prev = r
            else:
                raise SimulationError(f"iterative coupling did not converge in {opts.max_iterations} "
                                      f"iterations (residual {residual:.3g} > tolerance {opts.tolerance:g})",
                                      time=t + h)
        finally:
            for a, s in zip(self.adapters, states):
                a.free_state(s)
        self.iterations.append(k)
        self.residuals.append(residual)

    def _end_weights(self) -> np.ndarray:
        nc = len(self.conns)
        we = np.zeros((HISTORY, nc))
        for j in range(nc):
            st = EXTRAPOLATION[max(0, min(int(self.orders[j]), self.available - 1))]
            we[:len(st.nodes), j] = st.end
        return we


#: Master algorithms by scenario name.
SCHEMES: dict[str, type[Master]] = {
    JacobiMaster.name: JacobiMaster,
    GaussSeidelMaster.name: GaussSeidelMaster,
    IterativeMaster.name: IterativeMaster,
}

