"""The master: a scheme's plan, the buffers of a run, and the compiled loop that runs them.

The schemes (Jacobi, Gauss-Seidel, iterative) are in :mod:`orchestrator.cosim.loop.schemes`.
Every scheme advances all FMUs from ``t_n = t0 + n h`` to ``t_{n+1}``; each exchange
step does, in the compiled loop (:mod:`orchestrator.cosim.loop.native`, ``cosim_loop.c``):
the scheme's advance (which input values each FMU sees over the interval, and in which
order the FMUs step), the settle sweep, the finiteness check of every interface value,
the history, and every ``every`` steps a recorded row.

At every communication point the master *settles* the interface: it sets each
connected input to its source's current output, level by level along the direct
feedthrough declared in ``ModelStructure`` (a bridge's ``contact[k].uz`` depends on
``contact[k].s``), so that recorded values are consistent at ``t_{n+1}``.

Over an interval, an input is seen through the stencils of
:mod:`orchestrator.cosim.coupling.extrapolation`: plain inputs get the stencil's mean over the
interval; inputs with a gradient partner (``Fz`` -> ``dFz``) or of an FMU that can
interpolate inputs get the value at ``t_n`` and the slope of the straight line that
carries the stencil's impulse over the interval.

With adaptive steps (:mod:`orchestrator.cosim.coupling.step_control`, ``native/cosim_adaptive.c``)
the same advance, settle, check and record run under a step controller: every
interval's length from the local error estimate, rejection with state rollback,
intervals cut onto the output times, stencils over the real history times.

This class only configures: it builds the :class:`~orchestrator.cosim.coupling.plan.Plan`, owns
the arrays the loop writes, and turns the loop's :class:`LoopError` into the typed error.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from orchestrator.cosim.coupling.energy import EnergyCheck
from orchestrator.cosim.coupling.plan import HISTORY, LOOP_PASSES, LOOP_TOLERANCE, ROWS, Plan, build_plan
from orchestrator.cosim.coupling.step_control import AdaptiveRun, StepStats
from orchestrator.cosim.fmi.adapter import FmuAdapter
from orchestrator.cosim.loop.errors import LoopError, raise_loop_error
from orchestrator.cosim.system import Assembly

#: Doubles per contact in LoopBuffers.energy (VBI_ENERGY of vbi_cosim.h): W_bridge, W_vehicle,
#: integral |P_bridge|, P_bridge and P_vehicle at the last communication point, steps loaded.
ENERGY_FIELDS = 6
#: The energy check a loop runs with when none is given (the defaults of EnergyCheck; frozen, so shared).
_DEFAULT_ENERGY = EnergyCheck()

__all__ = ["ENERGY_FIELDS", "HISTORY", "IterationOptions", "LoopBuffers", "Master", "kept_master"]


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


_PLANS: dict[tuple[int, int], tuple[Assembly, Plan]] = {}


class LoopBuffers:
    """The arrays the loop reads and writes, owned here (numpy), written in place by the loop.

    ``y`` (n_conn): source values at the current communication point; ``stack``
    (ROWS, n_conn): row 0 the newest value (y_{n+1} of a source already stepped, or an
    iterate), rows 1..3 the history y_n, y_{n-1}, y_{n-2}; ``scale``: running max |y|;
    ``data`` (rows, columns): the recorded rows; ``iterations`` and ``residuals`` per
    step of the iterative scheme; ``inputs`` (2 n_conn): what each input holds over the
    interval (value, h times slope); ``energy`` (contacts, 6): the sums of
    :mod:`orchestrator.cosim.coupling.energy`; ``energy_rows`` (rows, contacts + 1): the residual
    per contact and in total at each recorded row.
    """

    def __init__(self, plan: Plan, rows: int, steps: int, energy: EnergyCheck = _DEFAULT_ENERGY,
                 adaptive: AdaptiveRun | None = None):
        nc = plan.n_conn
        ne = plan.energy_conn.shape[0]
        self.adaptive = adaptive  # None: fixed steps
        self.row_times = np.zeros(rows)
        self.step_weights = np.zeros(3 * ROWS * nc if adaptive is not None else 0)
        self.inputs = np.zeros(2 * nc)
        self.energy = np.zeros((ne, ENERGY_FIELDS))
        # the vehicles' contact[k].duz_used [0, ne) and work_error [ne, 2 ne) after the step, where declared
        self.energy_used = np.zeros(2 * ne)
        self.energy_rows = np.zeros((rows, ne + 1 if ne else 0))
        self.last_step, self.t_last = 0, 0.0  # a shorter last interval (Master.__init__'s t_last)
        self.error_rows = np.zeros(rows)
        self.error_limit = float(energy.error_limit)
        self.energy_limit = float(energy.limit)
        self.energy_warmup = float(energy.warmup_time)
        self.y = np.zeros(nc)
        self.stack = np.zeros((ROWS, nc))
        self.scale = np.zeros(nc)
        self.scratch = np.zeros(9 * nc + plan.max_group)
        self.iscratch = np.zeros(plan.max_group, dtype=np.int32)
        self.data = np.full((rows, plan.n_columns), np.nan)
        self.iterations = np.zeros(steps, dtype=np.int32)
        self.residuals = np.zeros(steps)
        self.loop_passes = LOOP_PASSES
        self.loop_tolerance = LOOP_TOLERANCE

    def reset(self) -> None:
        """Every array back to what it held when made (a run again on the same buffers)."""
        for a in (self.row_times, self.step_weights, self.inputs, self.energy, self.energy_used, self.energy_rows,
                  self.error_rows, self.y, self.stack, self.scale, self.scratch, self.iscratch, self.iterations,
                  self.residuals):
            a.fill(0)
        self.data.fill(np.nan)


class Master:
    """A scheme over a system of instantiated FMUs; steps with :meth:`run` (or :meth:`step`).

    Parameters
    ----------
    assembly : Assembly
    adapters : list of FmuAdapter
        Instantiated, in the order of ``assembly.infos``.
    t0, h : float
        Start time and exchange step, s.
    t_last : float, optional
        The end of the last of ``steps`` intervals when it is shorter than h (stop_time
        not a whole number of steps), s.
    iteration : IterationOptions
    every : int
        Record a row every ``every`` steps (and at t0, :meth:`record`).
    steps : int
        Steps the run will take at most (the size of the recording and statistics).
    adaptive : AdaptiveRun, optional
        Adaptive exchange steps (:mod:`orchestrator.cosim.coupling.step_control`): ``h`` is then the
        largest step, rows are recorded at the run's output times, ``steps`` is unused.
    """

    name: ClassVar[str] = ""
    iterative: ClassVar[bool] = False
    scheme_id: ClassVar[int] = -1

    def __init__(self, assembly: Assembly, adapters: list[FmuAdapter], t0: float, h: float,
                 iteration: IterationOptions = IterationOptions(), every: int = 1, steps: int = 0,
                 energy: EnergyCheck = _DEFAULT_ENERGY, t_last: float | None = None,
                 adaptive: AdaptiveRun | None = None):
        self.assembly = assembly
        self.adapters = adapters
        self.t0 = t0
        self.h = h
        self.iteration = iteration
        self.every = every
        self.conns = assembly.connections
        self.plan = self._plan()
        self.energy_check = energy
        short = t_last is not None and adaptive is None
        rows = adaptive.n_outputs + 1 if adaptive is not None else steps // every + 1 + int(short)
        self.buffers = LoopBuffers(self.plan, rows, steps if self.iterative and adaptive is None else 0, energy,
                                   adaptive)
        if short:
            self.buffers.last_step, self.buffers.t_last = steps, float(t_last)
        self._loop = self._executor()

    def restart(self) -> None:
        """Back to the state right after construction, on the same instances (reset by their pool): the
        buffers as made, the compiled loop as validated (a sweep's next run of the same times)."""
        self.buffers.reset()
        self._loop.restart()

    def _plan(self) -> Plan:
        """The plan of this assembly and scheme, built once per process: an Assembly is immutable, and
        a plan is made of its connections, FMUs, recorded variables and order, not of its start values
        (assemblies that differ only in those share them, :func:`~orchestrator.cosim.system.assemble`)."""
        a = self.assembly
        key = (id(a.connections), self.scheme_id)
        hit = _PLANS.get(key)
        b = hit[0] if hit is not None else None
        if b is not None and b.connections is a.connections and b.infos is a.infos and b.record is a.record \
                and b.order == a.order:
            return hit[1]
        plan = build_plan(self.assembly, self.scheme_id, self.interpolated())
        if len(_PLANS) >= 64:
            _PLANS.clear()
        _PLANS[key] = (self.assembly, plan)
        return plan

    def interpolated(self) -> np.ndarray:  # pragma: no cover - abstract
        """Connections whose source is at t_{n+1} when their target's inputs are set."""
        raise NotImplementedError

    def _executor(self) -> Any:
        from orchestrator.cosim.loop.native import loop_executor

        return loop_executor(self)

    # -- what the loop has done ---------------------------------------------------------
    @property
    def n(self) -> int:
        """Exchange steps done."""
        return self._loop.steps

    @property
    def rows(self) -> int:
        return self._loop.rows

    @property
    def data(self) -> np.ndarray:
        """The recorded rows so far, (rows, columns)."""
        return self.buffers.data[:self.rows]

    @property
    def y(self) -> np.ndarray:
        return self.buffers.y

    @property
    def stack(self) -> np.ndarray:
        return self.buffers.stack

    @property
    def iterations(self) -> np.ndarray:
        return self.buffers.iterations[:self.n]

    @property
    def error_estimate(self) -> tuple[float, float, int]:
        """The largest local error estimate of the run so far, its time (s) and connection (-1: none)."""
        return self._loop.error_estimate

    @property
    def residuals(self) -> np.ndarray:
        return self.buffers.residuals[:self.n]

    @property
    def adaptive(self) -> StepStats | None:
        """Adaptive steps: the time, whether the stop time is reached, the step statistics (None: fixed)."""
        return self._loop.adaptive_progress if self.buffers.adaptive is not None else None

    @property
    def row_times(self) -> np.ndarray:
        """The time of every recorded row so far, s."""
        return self.buffers.row_times[:self.rows]

    @property
    def time(self) -> float:
        """The current communication point t0 + n h (the stop time after a shorter last interval), s."""
        if self.buffers.adaptive is not None:
            return self._loop.adaptive_progress.t
        if self.buffers.last_step > 0 and self.n == self.buffers.last_step:
            return self.buffers.t_last
        return self.t0 + self.n * self.h

    # -- the loop -------------------------------------------------------------------------
    def _check(self, err: LoopError | None) -> None:
        if err is not None:
            opts = self.iteration
            raise_loop_error(err, self.assembly, self.adapters, max_iterations=opts.max_iterations,
                             tolerance=opts.tolerance, energy_names=self.plan.energy_names,
                             energy_limit=self.energy_check.limit, step=self.h,
                             error_limit=self.energy_check.error_limit)

    def settle(self) -> None:
        """Make every connected input equal to its source's current output."""
        self._check(self._loop.settle(self.time))

    def start(self) -> None:
        """Settle at t0 after initialisation and start the history."""
        self._check(self._loop.start())

    def record(self) -> None:
        """Record a row at the current communication point (the loop records the others)."""
        self._check(self._loop.record(self.time))

    def run(self, steps: int) -> None:
        """Advance ``steps`` exchange intervals, recording every ``every`` steps."""
        self._check(self._loop.run(steps))

    def step(self) -> float:
        """Advance every FMU by one exchange interval; return the new time in s."""
        self.run(1)
        return self.time


def kept_master(kept: dict | None, scheme: type[Master], assembly: Assembly, adapters: list[FmuAdapter], t0: float,
                h: float, iteration: IterationOptions, **options: Any) -> Master:
    """``scheme(assembly, adapters, t0, h, iteration, **options)``; with ``kept`` (a kept instance pool's
    ``loops``), fixed steps and the plan, instances, times and options of a master made before, that master
    restarted instead (a sweep's runs differ in start values, which no master holds)."""
    a = assembly
    key = (id(a.connections), id(a.infos), id(a.record), a.order, scheme, t0, h, iteration,
           tuple(sorted(options.items())), tuple(map(id, adapters)))
    use = kept is not None and options.get("adaptive") is None
    hit = kept.get(key) if use else None
    if hit is not None and hit.conns is a.connections and hit.assembly.infos is a.infos \
            and hit.assembly.record is a.record and all(x is y for x, y in zip(hit.adapters, adapters)):
        hit.assembly = a
        hit.restart()
        return hit
    master = scheme(a, adapters, t0, h, iteration, **options)
    if use:
        if len(kept) >= 4:
            kept.clear()
        kept[key] = master
    return master
