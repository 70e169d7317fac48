"""Master algorithms with a fixed exchange step: Jacobi, Gauss-Seidel, iterative.

A scheme decides which input values each FMU sees over an interval and in which order
the FMUs step; here it is a name, the loop's scheme code and which connections see a
source already at t_{n+1}. The algorithms themselves run in the compiled loop
(:mod:`orchestrator.cosim.loop.native`): ``advance_jacobi`` and ``advance_gauss_seidel`` in
``cosim_loop.c``, the iterative scheme in ``cosim_iterative.c``.
"""

from __future__ import annotations

import numpy as np

from orchestrator.cosim.coupling.plan import GAUSS_SEIDEL, ITERATIVE, JACOBI
from orchestrator.cosim.loop.master import IterationOptions, Master

__all__ = ["SCHEMES", "GaussSeidelMaster", "IterationOptions", "IterativeMaster", "JacobiMaster", "Master"]


class JacobiMaster(Master):
    """All FMUs step in parallel on inputs extrapolated from the past."""

    name = "jacobi"
    scheme_id = JACOBI

    def interpolated(self) -> np.ndarray:
        return np.zeros(len(self.conns), dtype=bool)


class GaussSeidelMaster(Master):
    """FMUs step one after another; later ones interpolate the new outputs of earlier ones.

    The order is ``assembly.order`` (given, or derived from the connection graph).
    """

    name = "gauss-seidel"
    scheme_id = GAUSS_SEIDEL

    def interpolated(self) -> np.ndarray:
        position = {inst: k for k, inst in enumerate(self.assembly.order)}
        return np.array([position[c.source.instance] < position[c.target.instance] for c in self.conns], dtype=bool)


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
    scheme_id = ITERATIVE

    def interpolated(self) -> np.ndarray:
        return np.ones(len(self.conns), dtype=bool)


#: Master algorithms by scenario name.
SCHEMES: dict[str, type[Master]] = {
    JacobiMaster.name: JacobiMaster,
    GaussSeidelMaster.name: GaussSeidelMaster,
    IterativeMaster.name: IterativeMaster,
}
