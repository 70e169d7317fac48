"""Advancing an OpenSees model over one exchange interval under loads linear in time.

Over [t, t + h] the contact loads are ``f(t + tau) = f0 (1 - tau/h) + f1 tau/h``
(docs/interface.md, "What the bridge does over an interval"). They enter OpenSees as two plain load patterns whose
``Path`` time series are that straight line and its complement, given at
``t - h, t, t + h, t + 2h`` so that rounding of the domain time at the ends of the
interval cannot step outside them. The patterns are replaced every interval; their
tags (and those of their time series) are reserved: :data:`PATTERN_TAGS`.

The domain time is set to the co-simulation time before every analysis step
(``ops.setTime``), so it never drifts from ``t0 + n h``. A step that does not converge
is retried in two halves, down to ``max_halvings`` levels (OpenSees reverts a failed
step to the last committed state, so a retry starts from the same state).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

#: Load pattern and time series tags vbi-cosim uses (a model file must not use them).
PATTERN_TAGS = (2_000_000_001, 2_000_000_002)


@dataclass(frozen=True)
class AnalysisOptions:
    """The transient analysis of the direct route (see bridge_fmu.spec.opensees.OpenSeesSpec)."""

    integrator: str = "newmark"
    alpha: float = 1.0
    algorithm: str = "Newton"
    test: str = "NormDispIncr"
    tolerance: float = 1e-10
    max_iterations: int = 25
    time_step: float = 0.0          # 0: one analysis step per exchange interval
    max_halvings: int = 4
    rayleigh: tuple = ()            # (alpha_M 1/s, beta_K0 s) or () for the model's own damping


def setup_transient(opts: AnalysisOptions) -> None:
    """Replace any analysis the model file defined by the transient analysis of ``opts``."""
    import openseespy.opensees as ops

    ops.wipeAnalysis()
    if opts.rayleigh:
        ops.rayleigh(float(opts.rayleigh[0]), 0.0, float(opts.rayleigh[1]), 0.0)
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test(opts.test, opts.tolerance, opts.max_iterations)
    ops.algorithm(opts.algorithm)
    if opts.integrator == "hht":
        ops.integrator("HHT", opts.alpha)
    else:
        ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")


class IntervalLoads:
    """The two load patterns that carry the contact loads over one interval."""

    def __init__(self) -> None:
        self._active = False

    def clear(self) -> None:
        import openseespy.opensees as ops

        if self._active:
            for tag in PATTERN_TAGS:
                ops.remove("loadPattern", tag)
                ops.remove("timeSeries", tag)
            self._active = False

    def apply(self, t: float, h: float, f0: Mapping[int, np.ndarray], f1: Mapping[int, np.ndarray]) -> None:
        """Loads ``f0`` at t and ``f1`` at t + h, linear in between.

        Parameters
        ----------
        f0, f1 : mapping node tag -> ndarray, shape (ndf,)
            Nodal loads in model units (force, moment).
        """
        import openseespy.opensees as ops

        self.clear()
        if not f0 and not f1:
            return
        times = (t - h, t, t + h, t + 2.0 * h)
        for tag, values, loads in ((PATTERN_TAGS[0], (2.0, 1.0, 0.0, -1.0), f0),
                                   (PATTERN_TAGS[1], (-1.0, 0.0, 1.0, 2.0), f1)):
            ops.timeSeries("Path", tag, "-time", *times, "-values", *values)
            ops.pattern("Plain", tag, tag)
            for node, vec in loads.items():
                ops.load(int(node), *(float(x) for x in vec))
        self._active = True


def _step(ops, t: float, dt: float, depth: int, max_halvings: int) -> bool:
    ops.setTime(t)
    if ops.analyze(1, dt) == 0:
        return True
    if depth >= max_halvings:
        return False
    half = 0.5 * dt
    return _step(ops, t, half, depth + 1, max_halvings) and _step(ops, t + half, half, depth + 1, max_halvings)


def advance(t: float, h: float, opts: AnalysisOptions) -> str | None:
    """Advance the domain from t to t + h (s); None on success, else what failed."""
    import openseespy.opensees as ops

    n_sub = max(1, math.ceil(h / opts.time_step - 1e-9)) if opts.time_step > 0 else 1
    dt = h / n_sub
    for i in range(n_sub):
        t_i = t + i * dt
        if not _step(ops, t_i, dt, 0, opts.max_halvings):
            return (f"OpenSees did not converge in the step from t = {t_i!r} s (dt = {dt:g} s, retried in halves "
                    f"down to {dt / 2 ** opts.max_halvings:g} s; algorithm {opts.algorithm}, test {opts.test} "
                    f"{opts.tolerance:g}, {opts.max_iterations} iterations)")
    ops.setTime(t + h)
    return None
