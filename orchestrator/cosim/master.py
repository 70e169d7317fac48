"""The master's base class: one exchange step with its checks and bookkeeping.

The schemes (Jacobi, Gauss-Seidel, iterative) are in :mod:`orchestrator.cosim.schemes`.
Every scheme advances all FMUs from ``t_n = t0 + n h`` to ``t_{n+1}``. The public
:meth:`Master.step` does the bookkeeping (time, sequence, finiteness of every
interface value, history); each scheme's :meth:`Master._advance` only decides which
input values each FMU sees over the interval and in which order the FMUs step.

At every communication point the master *settles* the interface: it sets each
connected input to its source's current output, level by level along the direct
feedthrough declared in ``ModelStructure`` (a bridge's ``contact[k].uz`` depends on
``contact[k].s``), so that recorded values are consistent at ``t_{n+1}``.

Over an interval, an input is seen through the stencils of
:mod:`orchestrator.cosim.extrapolation`: plain inputs get the stencil's mean over the
interval; inputs with a gradient partner (``Fz`` -> ``dFz``) or of an FMU that can
interpolate inputs get the value at ``t_n`` and the slope of the straight line that
carries the stencil's impulse over the interval.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Callable, ClassVar

import numpy as np

from orchestrator.cosim.extrapolation import EXTRAPOLATION, INTERPOLATION, MAX_ORDER
from orchestrator.cosim.fmi import FmuAdapter
from orchestrator.cosim.system import Assembly
from vbi_common.errors import SimulationError

HISTORY = MAX_ORDER + 1
#: Passes of the settling sweep over an algebraic loop before giving up on exactness.
LOOP_PASSES = 50


@dataclass(frozen=True)
class IterationOptions:
    """Options of iterative (strong) coupling.

    Parameters
    ----------
    tolerance : float
        Largest accepted interface residual, relative to each variable's running
        maximum magnitude.
    max_iterations : int
        Iterations per exchange interval before the run fails.
    relaxation : float
        Initial Aitken relaxation factor of every interval.
    """

    tolerance: float = 1e-10
    max_iterations: int = 50
    relaxation: float = 1.0


def _group(indices, key: Callable[[int], int], vr: Callable[[int], int]) -> list[tuple[int, np.ndarray, list[int]]]:
    """Group connection indices by instance: [(instance, conn indices, vrs)]."""
    groups: dict[int, list[int]] = {}
    for j in indices:
        groups.setdefault(key(j), []).append(j)
    return [(inst, np.array(js, dtype=int), [vr(j) for j in js]) for inst, js in groups.items()]


def _gradient_vr(c) -> int:
    assert c.gradient is not None
    return c.gradient.vr


class Master:
    """Base class: holds the interface state and steps with :meth:`step`.

    Parameters
    ----------
    assembly : Assembly
    adapters : list of FmuAdapter
        Instantiated and initialised in the order of ``assembly.infos``.
    t0, h : float
        Start time and exchange step, s.
    """

    name: ClassVar[str] = ""
    iterative: ClassVar[bool] = False

    def __init__(self, assembly: Assembly, adapters: list[FmuAdapter], t0: float, h: float,
                 iteration: IterationOptions = IterationOptions()):
        self.assembly = assembly
        self.adapters = adapters
        self.t0 = t0
        self.h = h
        self.iteration = iteration
        self.n = 0
        conns = assembly.connections
        self.conns = conns
        nc = len(conns)
        self.y = np.zeros(nc)  # source values at the current communication point
        # rows: newest (y_{n+1} of sources already stepped, or an iterate), y_n, y_{n-1}, y_{n-2}
        self.stack = np.zeros((HISTORY + 1, nc))
        self.history = self.stack[1:]  # a view: y_n, y_{n-1}, y_{n-2}
        self.available = 0
        self.scale = np.zeros(nc)  # running max |y|, for relative residuals
        self.iterations: list[int] = []
        self.residuals: list[float] = []
        self.orders = np.array([c.order for c in conns], dtype=int)
        self.slope_mask = np.array([c.carries_slope for c in conns], dtype=bool)
        self.start_mask = np.array([c.sample == "start" for c in conns], dtype=bool)

        src = lambda j: conns[j].source.instance  # noqa: E731
        dst = lambda j: conns[j].target.instance  # noqa: E731
        self.sources = _group(range(nc), src, lambda j: conns[j].source.vr)
        self.targets = _group(range(nc), dst, lambda j: conns[j].target.vr)
        self.gradient_targets = _group([j for j in range(nc) if conns[j].gradient is not None], dst,
                                       lambda j: _gradient_vr(conns[j]))
        self.derivative_targets = _group([j for j in range(nc) if conns[j].derivative], dst,
                                         lambda j: conns[j].target.vr)
        self._by_instance: dict[str, dict[int, list[tuple[np.ndarray, list[int]]]]] = {}
        for label, groups in (("targets", self.targets), ("gradients", self.gradient_targets),
                              ("derivatives", self.derivative_targets), ("sources", self.sources)):
            table: dict[int, list[tuple[np.ndarray, list[int]]]] = {}
            for inst, idx, vrs in groups:
                table.setdefault(inst, []).append((idx, vrs))
            self._by_instance[label] = table
        self.skip_unchanged = not self.iterative
        self.levels, self.loop = self._levels()
        self._weights_cache: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]] = {}

    # -- feedthrough levels --------------------------------------------------------
    def _levels(self):
        """Connections in settling order; the last level is an algebraic loop if ``loop``."""
        conns = self.conns
        depends: list[set[int]] = []
        for c in conns:
            deps = c.source.variable.depends_on
            feeders = set()
            for k, other in enumerate(conns):
                if other.target.instance == c.source.instance and (
                        deps is None or other.target.variable.name in deps):
                    feeders.add(k)
            depends.append(feeders)
        level: dict[int, int] = {}
        remaining = set(range(len(conns)))
        depth = 0
        while remaining:
            ready = {j for j in remaining if depends[j] <= set(level)}
            if not ready:
                break
            for j in ready:
                level[j] = depth
            remaining -= ready
            depth += 1
        groups = [[j for j in sorted(level) if level[j] == d] for d in range(depth)]
        if remaining:
            groups.append(sorted(remaining))
        conn_src = lambda j: conns[j].source.instance  # noqa: E731
        conn_dst = lambda j: conns[j].target.instance  # noqa: E731
        levels = [(_group(g, conn_src, lambda j: conns[j].source.vr),
                   _group(g, conn_dst, lambda j: conns[j].target.vr)) for g in groups]
        return levels, bool(remaining)

    # -- communication points ------------------------------------------------------
    def _sweep(self, level) -> None:
        sources, targets = level
        for inst, idx, vrs in sources:
            self.y[idx] = self.adapters[inst].get_real_array(vrs)
        for inst, idx, vrs in targets:
            self.adapters[inst].set_real_array(vrs, self.y[idx])

    def settle(self) -> None:
        """Make every connected input equal to its source's current output."""
        for k, level in enumerate(self.levels):
            if self.loop and k == len(self.levels) - 1:
                for _ in range(LOOP_PASSES):
                    before = self.y.copy()
                    self._sweep(level)
                    if np.all(np.abs(self.y - before) <= 1e-14 * np.maximum(np.abs(self.y), 1e-300)):
                        break
            else:
                self._sweep(level)

    def check_finite(self, time: float) -> None:
        if np.isfinite(self.y).all():
            return
        bad = np.flatnonzero(~np.isfinite(self.y))
        if bad.size:
            c = self.conns[bad[0]]
            raise SimulationError(f"non-finite interface value {float(self.y[bad[0]])!r} (connection {c.name})",
                                  time=time, fmu=self.assembly.names[c.source.instance],
                                  variable=c.source.variable.name)

    def _push_history(self) -> None:
        self.stack[2:] = self.stack[1:-1].copy()
        self.stack[1] = self.y
        self.stack[0] = self.y
        self.available = min(self.available + 1, HISTORY)
        np.maximum(self.scale, np.abs(self.y), out=self.scale)

    def start(self) -> None:
        """Settle at t0 after initialisation and start the history."""
        self.settle()
        self.check_finite(self.t0)
        self._push_history()

    # -- the public step -----------------------------------------------------------
    def step(self) -> float:
        """Advance every FMU by one exchange interval; return the new time in s."""
        n = self.n
        t = self.t0 + n * self.h
        t_next = self.t0 + (n + 1) * self.h
        for a in self.adapters:
            a.time = t
        # The FMUs step by the difference of the two communication points, which is
        # exact in floating point, so their own clocks land on t0 + (n + 1) h.
        self._advance(t, t_next - t)
        for a in self.adapters:
            a.time = t_next
        self.settle()
        self.check_finite(t_next)
        self._push_history()
        self.n = n + 1
        return t_next

    def _advance(self, t: float, h: float) -> None:  # pragma: no cover - abstract
        raise NotImplementedError

    # -- inputs over the interval --------------------------------------------------
    def _weights(self, interpolate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Value and slope weights over ``self.stack``, shape (4, n_conn).

        A connection marked in ``interpolate`` (its source is already at t_{n+1})
        weighs rows 0..2 with an INTERPOLATION stencil, the others rows 1..3 with
        an EXTRAPOLATION stencil; ``sample = start`` connections take row 1, y_n.
        """
        key = (self.available, id(interpolate))  # each master passes one fixed mask
        hit = self._weights_cache.get(key)
        if hit is not None:
            return hit
        nc = len(self.conns)
        wv = np.zeros((HISTORY + 1, nc))
        ws = np.zeros((HISTORY + 1, nc))
        for j in range(nc):
            if self.start_mask[j]:
                wv[1, j] = 1.0
                continue
            interp = bool(interpolate[j])
            avail = min(self.available + (1 if interp else 0), HISTORY)
            table = INTERPOLATION if interp else EXTRAPOLATION
            st = table[max(0, min(int(self.orders[j]), avail - 1))]
            rows = slice(0 if interp else 1, (0 if interp else 1) + len(st.nodes))
            if self.slope_mask[j] and not (interp and st.order == 0):
                wv[rows, j] = st.start
                ws[rows, j] = st.slope
            else:
                wv[rows, j] = st.mean
        self._weights_cache[key] = (wv, ws)
        return wv, ws

    def _set_inputs(self, inst: int, values: np.ndarray, slopes: np.ndarray) -> None:
        """Set instance ``inst``'s connected inputs (and slopes) for the interval."""
        adapter = self.adapters[inst]
        for idx, vrs in self._by_instance["targets"].get(inst, ()):
            v = values[idx]
            # settle() left these inputs at y_n; in Jacobi and Gauss-Seidel nothing has
            # touched them since, so an unchanged value needs no FMI call
            if self.skip_unchanged and (v == self.y[idx]).all():
                continue
            adapter.set_real_array(vrs, v)
        for idx, vrs in self._by_instance["gradients"].get(inst, ()):
            adapter.set_real_array(vrs, slopes[idx] / self.h)
        for idx, vrs in self._by_instance["derivatives"].get(inst, ()):
            adapter.set_real_input_derivatives(vrs, (slopes[idx] / self.h).tolist())

    def _read_outputs(self, inst: int, into: np.ndarray) -> None:
        for idx, vrs in self._by_instance["sources"].get(inst, ()):
            into[idx] = self.adapters[inst].get_real_array(vrs)
