"""The reference loop: the compiled loop's algorithm in plain Python, for checking it.

The tests run every scheme through both this and the compiled loop
(:mod:`orchestrator.cosim.native`) and require the same results; it is written for
reading (numpy over the same plan, the same FMI calls by the same function pointers,
the same order of floating-point operations), not for speed. The product uses it only
where the compiled loop cannot be built (no C compiler): see the argument in
:mod:`orchestrator.cosim.native`. The C sources (``native/cosim_loop.c``,
``native/cosim_iterative.c``) say what each step does; this module follows them
function by function.
"""

from __future__ import annotations

import ctypes
from typing import Any, Sequence

import numpy as np

from orchestrator.cosim.loop_error import (ENERGY_RESIDUAL, ERROR_ESTIMATE, FMI_STATUS, FUNCTIONS,
                                           NONFINITE_INTERFACE, NONFINITE_ITERATION,
                                           NONFINITE_RECORD, NOT_CONVERGED, RECORD_FULL, LoopError)
from orchestrator.cosim.plan import GAUSS_SEIDEL, HISTORY, INTEGER, JACOBI, REAL, Group, Plan
from orchestrator.cosim.step_control import Controller, StepStats, adaptive_run_steps


class _Failed(Exception):
    def __init__(self, error: LoopError):
        self.error = error


class ReferenceLoop:
    """Runs a Plan in Python on the same buffers as :class:`~orchestrator.cosim.native.abi.CompiledLoop`."""

    def __init__(self, plan: Plan, adapters: Sequence[Any], buffers: Any, t0: float, h: float, every: int,
                 tolerance: float, max_iterations: int, relaxation: float):
        self.plan, self.b = plan, buffers
        self.t0, self.h, self.every = t0, h, every
        self.tolerance, self.max_iterations, self.relaxation = tolerance, max_iterations, relaxation
        self.fmi = [{name: a.raw(f"fmi2{name}") for name in ("GetReal", "SetReal", "GetInteger", "GetBoolean",
                     "SetRealInputDerivatives", "DoStep", "GetFMUstate", "SetFMUstate", "FreeFMUstate")}
                    for a in adapters]
        self.components = [a.functions()["component"] for a in adapters]
        self.steps = 0
        self.rows = 0
        self.available = 0
        self._error = (0.0, 0.0, -1)  # largest estimate, its time, its connection
        self._error_since_row = 0.0
        # adaptive steps (step_control.py, the twin of native/cosim_adaptive.c)
        self.control = Controller(buffers.adaptive, t0, h) if buffers.adaptive is not None else None
        self.step_w: np.ndarray | None = None  # the interval's weights [3][ROWS][n_conn]

    # -- FMI calls by pointer, statuses checked --------------------------------------
    def _fmi(self, fmu: int, function: str, time: float, *args: Any) -> None:
        status = self.fmi[fmu][function](self.components[fmu], *args)
        if status > 1:
            raise _Failed(LoopError(FMI_STATUS, time, fmu=fmu, function=FUNCTIONS.index(f"fmi2{function}"),
                                    status=int(status)))

    def _get(self, g: Group, into: np.ndarray, time: float) -> None:
        if g.n:
            buf = (ctypes.c_double * g.n)()
            self._fmi(g.fmu, "GetReal", time, (ctypes.c_uint * g.n)(*g.vrs), g.n, buf)
            into[g.index] = np.frombuffer(buf, dtype=np.float64)

    def _set(self, g: Group, values: np.ndarray, time: float, function: str = "SetReal") -> None:
        if g.n:
            args: list[Any] = [(ctypes.c_uint * g.n)(*g.vrs), g.n]
            if function == "SetRealInputDerivatives":
                args.append((ctypes.c_int * g.n)(*([1] * g.n)))
            self._fmi(g.fmu, function, time, *args, (ctypes.c_double * g.n)(*values[g.index]))

    # -- inputs over the interval -------------------------------------------------------
    def _weights(self, w: np.ndarray) -> np.ndarray:
        return w[max(1, self.available) - 1]

    def _inputs(self) -> tuple[np.ndarray, np.ndarray]:
        stack = self.b.stack
        if self.step_w is not None:
            return (self.step_w[0] * stack).sum(axis=0), (self.step_w[1] * stack).sum(axis=0)
        return ((self._weights(self.plan.value_weights) * stack).sum(axis=0),
                (self._weights(self.plan.slope_weights) * stack).sum(axis=0))

    def _set_inputs(self, fmu: int, values: np.ndarray, slopes: np.ndarray, t: float, skip: bool = True) -> None:
        g = self.plan.targets[fmu]
        unchanged = bool(skip and self.plan.skip_unchanged and g.n and (values[g.index] == self.b.y[g.index]).all())
        if not unchanged:
            self._set(g, values, t)
        self.b.inputs[g.index] = self.b.y[g.index] if unchanged else values[g.index]
        nc = self.plan.n_conn
        for grp in (self.plan.gradients[fmu], self.plan.derivatives[fmu]):
            self.b.inputs[nc + grp.index] = slopes[grp.index]
        h = self.control.h_now if self.control is not None else self.h
        self._set(self.plan.gradients[fmu], slopes / h, t)
        self._set(self.plan.derivatives[fmu], slopes / h, t, "SetRealInputDerivatives")

    # -- interface energy (native/cosim_energy.c, the same operations in the same order) ----
    @staticmethod
    def _residual(wb: float, wv: float, a: float) -> float:
        return abs(wb - wv) / a if a > 0.0 else 0.0

    def _energy_start(self) -> None:
        y, en = self.b.y, self.b.energy
        for e, (fz, du, _) in enumerate(self.plan.energy_conn):
            power = float(y[fz]) * float(y[du])
            en[e] = (0.0, 0.0, 0.0, power, power, 0.0)

    def _energy_update(self, h: float, time: float) -> None:
        y, inp, en, nc = self.b.y, self.b.inputs, self.b.energy, self.plan.n_conn
        read = self.plan.energy_read
        if read.any():  # the vehicles' own contact velocities (contact[k].duz_used)
            for g in self.plan.energy_reads:
                self._get(g, self.b.energy_used, time)
        for e, (fz, du, dd) in enumerate(self.plan.energy_conn):
            force_bridge = float(inp[fz]) + float(inp[nc + fz])
            velocity_vehicle = float(inp[du])
            if dd >= 0:
                velocity_vehicle = velocity_vehicle + h * float(inp[dd])
            if read.any() and read[e] & 1:
                velocity_vehicle = float(self.b.energy_used[e])
            pb = force_bridge * float(y[du])
            pv = float(y[fz]) * velocity_vehicle
            wb, wv, a, pb0, pv0, loaded = (float(x) for x in en[e])
            wv = wv + 0.5 * h * (pv0 + pv)
            if read.any() and read[e] & 2:   # what the held mean left out
                wv = wv + float(self.b.energy_used[len(read) + e])
            en[e] = (wb + 0.5 * h * (pb0 + pb), wv, a + 0.5 * h * (abs(pb0) + abs(pb)),
                     pb, pv, loaded + h if pb != 0.0 or loaded > 0.0 else loaded)
            if self.b.energy_limit > 0.0 and en[e, 5] > self.b.energy_warmup:
                r = self._residual(float(en[e, 0]), float(en[e, 1]), float(en[e, 2]))
                if not r <= self.b.energy_limit:
                    raise _Failed(LoopError(ENERGY_RESIDUAL, time, index=e, value=float(en[e, 0] - en[e, 1]),
                                            residual=r))

    @property
    def error_estimate(self) -> tuple[float, float, int]:
        return self._error

    def _error_estimate(self, short_step: bool, time: float) -> None:
        if self.available < HISTORY or short_step:
            return
        we, hist, y, scale = self.plan.end_weights[HISTORY - 1], self.b.stack, self.b.y, self.b.scale
        worst, where = 0.0, -1
        for j in range(self.plan.n_conn):
            if self.plan.held[j]:
                continue
            acc = float(we[0, j]) * float(hist[1, j])
            for row in range(1, HISTORY):
                acc = acc + float(we[row, j]) * float(hist[row + 1, j])
            mag = abs(float(y[j]))
            sj = float(scale[j])
            floor = sj if sj > mag else mag
            floor = floor if floor > 1e-300 else 1e-300
            e = abs(float(y[j]) - acc) / floor
            if e > worst:
                worst, where = e, j
        self._note_error(worst, where, time)

    def _note_error(self, worst: float, where: int, time: float) -> None:
        self._error_since_row = max(self._error_since_row, worst)
        if where >= 0 and worst > self._error[0]:
            self._error = (worst, time, where)

    def _error_check(self, time: float) -> None:
        worst, when, where = self._error
        if self.b.error_limit > 0.0 and worst > self.b.error_limit and when == time:
            raise _Failed(LoopError(ERROR_ESTIMATE, time, index=where, residual=worst))

    def _energy_row(self, row: int) -> None:
        self.b.error_rows[row] = self._error_since_row
        self._error_since_row = 0.0
        en = self.b.energy
        if not en.shape[0]:
            return
        wb = wv = a = 0.0
        for e in range(en.shape[0]):
            self.b.energy_rows[row, e] = self._residual(float(en[e, 0]), float(en[e, 1]), float(en[e, 2]))
            wb, wv, a = wb + float(en[e, 0]), wv + float(en[e, 1]), a + float(en[e, 2])
        self.b.energy_rows[row, en.shape[0]] = self._residual(wb, wv, a)

    # -- settling, checks, history, recording ------------------------------------------
    def _sweep(self, level: Any, reuse: bool, time: float) -> None:
        for g, from_row0 in zip(level.sources, level.reuse):
            if reuse and from_row0:
                self.b.y[g.index] = self.b.stack[0, g.index]
            else:
                self._get(g, self.b.y, time)
        for g in level.targets:
            self._set(g, self.b.y, time)

    def _settle(self, reuse: bool, time: float) -> None:
        y = self.b.y
        for k, level in enumerate(self.plan.levels):
            if self.plan.loop and k == len(self.plan.levels) - 1:
                for _ in range(self.b.loop_passes):
                    before = y.copy()
                    self._sweep(level, False, time)
                    if np.all(np.abs(y - before) <= self.b.loop_tolerance * np.maximum(np.abs(y), 1e-300)):
                        break
            else:
                self._sweep(level, reuse and k == 0, time)

    def _check_finite(self, time: float) -> None:
        bad = np.flatnonzero(~np.isfinite(self.b.y))
        if bad.size:
            raise _Failed(LoopError(NONFINITE_INTERFACE, time, index=int(bad[0]), value=float(self.b.y[bad[0]])))

    def _push_history(self) -> None:
        s = self.b.stack
        s[2:] = s[1:-1].copy()
        s[1] = self.b.y
        s[0] = self.b.y
        self.available = min(self.available + 1, HISTORY)
        np.maximum(self.b.scale, np.abs(self.b.y), out=self.b.scale)

    def _record(self, time: float) -> None:
        if self.rows >= self.b.data.shape[0]:
            raise _Failed(LoopError(RECORD_FULL, time))
        row = self.b.data[self.rows]
        for g, kind in zip(self.plan.record_groups, self.plan.record_types):
            if not g.n:
                continue
            vrs = (ctypes.c_uint * g.n)(*g.vrs)
            if kind == REAL:
                real = (ctypes.c_double * g.n)()
                self._fmi(g.fmu, "GetReal", time, vrs, g.n, real)
                row[g.index] = list(real)
                continue
            ints = (ctypes.c_int * g.n)()
            self._fmi(g.fmu, "GetInteger" if kind == INTEGER else "GetBoolean", time, vrs, g.n, ints)
            row[g.index] = [float(v) for v in ints] if kind == INTEGER else [1.0 if v else 0.0 for v in ints]
        cols = np.flatnonzero(self.plan.column_from_conn >= 0)
        row[cols] = self.b.y[self.plan.column_from_conn[cols]]
        bad = np.flatnonzero(~np.isfinite(row))
        if bad.size:
            raise _Failed(LoopError(NONFINITE_RECORD, time, index=int(bad[0]), value=float(row[bad[0]])))
        self._energy_row(self.rows)
        self.b.row_times[self.rows] = time
        self.rows += 1

    # -- the schemes ----------------------------------------------------------------------
    def _jacobi(self, t: float, h: float, skip: bool = True) -> None:
        values, slopes = self._inputs()
        for i in range(self.plan.n_fmus):
            self._set_inputs(i, values, slopes, t, skip)
        for i in range(self.plan.n_fmus):
            self._fmi(i, "DoStep", t, t, h, 1)

    def _gauss_seidel(self, t: float, h: float, skip: bool = True) -> None:
        for i in self.plan.order:
            if self.plan.targets[i].n:
                values, slopes = self._inputs()
                self._set_inputs(int(i), values, slopes, t, skip)
            self._fmi(int(i), "DoStep", t, t, h, 1)
            if self.plan.feeds_later[i]:
                self._get(self.plan.sources[i], self.b.stack[0], t + h)

    def _iterative(self, t: float, h: float) -> None:
        n_fmus, nc = self.plan.n_fmus, self.plan.n_conn
        we = self.plan.end_weights[max(1, self.available) - 1]
        x = (we * self.b.stack[1:]).sum(axis=0)
        states = [ctypes.c_void_p() for _ in range(n_fmus)]
        got = 0
        try:
            for i in range(n_fmus):
                self._fmi(i, "GetFMUstate", t, ctypes.byref(states[i]))
                got += 1
            omega, r_prev, residual = self.relaxation, None, 0.0
            for k in range(1, self.max_iterations + 1):
                if k > 1:
                    for i in range(n_fmus):
                        self._fmi(i, "SetFMUstate", t, states[i])
                self.b.stack[0] = x
                values, slopes = self._inputs()
                for i in range(n_fmus):
                    self._set_inputs(i, values, slopes, t)
                for i in range(n_fmus):
                    self._fmi(i, "DoStep", t, t, h, 0)
                for g in self.plan.targets:
                    self._set(g, x, t + h)
                g_val = np.zeros(nc)
                for g in self.plan.sources:
                    self._get(g, g_val, t + h)
                r = g_val - x
                scale = np.maximum(np.maximum(self.b.scale, np.abs(g_val)), 1e-300)
                residual = float(np.max(np.abs(r) / scale)) if r.size else 0.0
                if not np.isfinite(residual):
                    bad = np.flatnonzero(~np.isfinite(g_val))
                    j = int(bad[0]) if bad.size else 0
                    raise _Failed(LoopError(NONFINITE_ITERATION, t + h, index=j, value=float(g_val[j]),
                                            iterations=k))
                if residual <= self.tolerance:
                    break
                if r_prev is not None:
                    dr = r - r_prev
                    denom = float(dr @ dr)
                    if denom > 0.0:
                        omega = -omega * float(r_prev @ dr) / denom
                x = x + omega * r
                r_prev = r
            else:
                raise _Failed(LoopError(NOT_CONVERGED, t + h, residual=residual, iterations=self.max_iterations))
            self.b.stack[0] = x
            if self.steps < self.b.iterations.size:
                self.b.iterations[self.steps] = k
                self.b.residuals[self.steps] = residual
        finally:
            for i in range(got):
                self.fmi[i]["FreeFMUstate"](self.components[i], ctypes.byref(states[i]))

    def _advance(self, t: float, h: float, skip: bool) -> None:
        (self._gauss_seidel if self.plan.scheme == GAUSS_SEIDEL else self._jacobi)(t, h, skip)

    def _step(self) -> None:
        t = self.t0 + self.steps * self.h
        last = self.b.last_step > 0 and self.steps + 1 >= self.b.last_step
        t_next = self.b.t_last if last else self.t0 + (self.steps + 1) * self.h
        advance = {JACOBI: self._jacobi, GAUSS_SEIDEL: self._gauss_seidel}.get(self.plan.scheme, self._iterative)
        advance(t, t_next - t)
        self._settle(self.plan.scheme == GAUSS_SEIDEL, t_next)
        self._error_estimate(last, t_next)
        self._check_finite(t_next)
        self._push_history()
        self.steps += 1
        self._energy_update(t_next - t, t_next)
        self._error_check(t_next)

    # -- the interface of the compiled loop ------------------------------------------------
    @staticmethod
    def _guard(fn: Any, *args: Any) -> LoopError | None:
        try:
            fn(*args)
        except _Failed as failed:
            return failed.error
        return None

    def settle(self, time: float) -> LoopError | None:
        return self._guard(self._settle, False, time)

    def start(self) -> LoopError | None:
        def start() -> None:
            self._settle(False, self.t0)
            self._check_finite(self.t0)
            self._push_history()
            self._energy_start()
        return self._guard(start)

    def record(self, time: float) -> LoopError | None:
        return self._guard(self._record, time)

    @property
    def adaptive_progress(self) -> StepStats:
        assert self.control is not None
        return self.control.stats()

    def run(self, steps: int) -> LoopError | None:
        if self.control is not None:
            return self._guard(adaptive_run_steps, self, self.control, steps)

        def run() -> None:
            for _ in range(steps):
                self._step()
                if self.b.last_step > 0 and self.steps == self.b.last_step:
                    self._record(self.b.t_last)
                elif self.steps % self.every == 0:
                    self._record(self.t0 + self.steps * self.h)
        return self._guard(run)
