"""The ctypes mirror of ``vbi_cosim.h`` and the executor that runs a Plan in C.

:class:`CompiledLoop` fills one ``VbiCosim`` from a :class:`~orchestrator.cosim.coupling.plan.Plan`,
the FMUs' function pointers (resolved by :meth:`FmuAdapter.functions`) and buffers it
owns (numpy arrays the C loop writes: history, recorded rows, iteration statistics),
and calls the library. Every call returns ``None`` or a
:class:`~orchestrator.cosim.loop.errors.LoopError` read from ``VbiCosim.error``.
"""

from __future__ import annotations

import ctypes
from collections.abc import Sequence
from typing import Any

import numpy as np

from orchestrator.cosim.coupling.plan import HISTORY, ROWS, Group, Plan
from orchestrator.cosim.coupling.step_control import StepStats
from orchestrator.cosim.loop.errors import LoopError

ABI = 11
_P = ctypes.c_void_p
_I32 = ctypes.c_int32
_I64 = ctypes.c_int64
_D = ctypes.c_double
_PD = ctypes.POINTER(ctypes.c_double)
_PI32 = ctypes.POINTER(ctypes.c_int32)
_PU32 = ctypes.POINTER(ctypes.c_uint32)

#: VbiFmu field order: the component, then the FMI functions by their FMI names.
FMI_FUNCTIONS = ("fmi2GetReal", "fmi2SetReal", "fmi2GetInteger", "fmi2GetBoolean", "fmi2SetRealInputDerivatives",
                 "fmi2DoStep", "fmi2GetFMUstate", "fmi2SetFMUstate", "fmi2FreeFMUstate", "fmi2SetInteger",
                 "fmi2SetBoolean", "vbiGetTyped", "vbiSetTyped")
#: FMI 3.0's types beyond Float64, Int32 and Boolean, in VbiType order from VBI_FLOAT32 (3).
FMI3_VALUE_TYPES = ("Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64")


class VbiFmu(ctypes.Structure):
    _fields_ = [("component", _P)] + [(name, _P) for name in FMI_FUNCTIONS]


#: VbiFmi3 field order (vbi_cosim.h): the instance, then its FMI 3.0 functions.
FMI3_FUNCTIONS = ("fmi3GetFloat64", "fmi3SetFloat64", "fmi3GetInt32", "fmi3GetBoolean", "fmi3DoStep",
                  "fmi3GetFMUState", "fmi3SetFMUState", "fmi3FreeFMUState", "fmi3SetInt32", "fmi3SetBoolean",
                  *(f"fmi3{io}{t}" for t in FMI3_VALUE_TYPES for io in ("Get", "Set")))
#: For an FMI 3.0 FMU, the loop's VbiFmu slot -> (its FMI 3.0 function, the call layer's function in
#: cosim_fmi3.c); FMI 3.0 has no input derivatives.
FMI3_CALLS = {"fmi2GetReal": ("fmi3GetFloat64", "vbi_cosim_fmi3_get_real"),
              "fmi2SetReal": ("fmi3SetFloat64", "vbi_cosim_fmi3_set_real"),
              "fmi2GetInteger": ("fmi3GetInt32", "vbi_cosim_fmi3_get_integer"),
              "fmi2GetBoolean": ("fmi3GetBoolean", "vbi_cosim_fmi3_get_boolean"),
              "fmi2DoStep": ("fmi3DoStep", "vbi_cosim_fmi3_do_step"),
              "fmi2GetFMUstate": ("fmi3GetFMUState", "vbi_cosim_fmi3_get_fmu_state"),
              "fmi2SetFMUstate": ("fmi3SetFMUState", "vbi_cosim_fmi3_set_fmu_state"),
              "fmi2FreeFMUstate": ("fmi3FreeFMUState", "vbi_cosim_fmi3_free_fmu_state"),
              "fmi2SetInteger": ("fmi3SetInt32", "vbi_cosim_fmi3_set_integer"),
              "fmi2SetBoolean": ("fmi3SetBoolean", "vbi_cosim_fmi3_set_boolean"),
              "vbiGetTyped": ("fmi3GetFloat32", "vbi_cosim_fmi3_get_typed"),
              "vbiSetTyped": ("fmi3SetFloat32", "vbi_cosim_fmi3_set_typed")}


class VbiFmi3(ctypes.Structure):
    _fields_ = [("instance", _P)] + [(name, _P) for name in FMI3_FUNCTIONS]


def fmi3_slots(lib: ctypes.CDLL, f: dict[str, int]) -> tuple[VbiFmi3, dict[str, int | None]]:
    """The VbiFmi3 of an FMI 3.0 FMU's ``instance`` and functions, and the VbiFmu slots that call
    it through the loop's FMI 3.0 call layer (None where the FMU lacks the function)."""
    calls = VbiFmi3(f["instance"], *[f.get(name) or None for name in FMI3_FUNCTIONS])
    slots = {slot: (ctypes.cast(getattr(lib, shim), _P).value if f.get(fmi3) else None)
             for slot, (fmi3, shim) in FMI3_CALLS.items()}
    return calls, slots


class VbiGroup(ctypes.Structure):
    _fields_ = [("fmu", _I32), ("n", _I32), ("vrs", _PU32), ("index", _PI32), ("types", _PI32)]


class VbiError(ctypes.Structure):
    _fields_ = [("outcome", _I32), ("function", _I32), ("status", _I32), ("fmu", _I32), ("index", _I32),
                ("iterations", _I32), ("time", _D), ("value", _D), ("residual", _D),
                ("message", ctypes.c_char * 200)]


class VbiCosim(ctypes.Structure):
    _fields_ = [
        ("abi", _I32), ("scheme", _I32), ("n_fmus", _I32), ("n_conn", _I32), ("fmus", ctypes.POINTER(VbiFmu)),
        ("sources", ctypes.POINTER(VbiGroup)), ("targets", ctypes.POINTER(VbiGroup)),
        ("gradients", ctypes.POINTER(VbiGroup)), ("derivatives", ctypes.POINTER(VbiGroup)),
        ("n_levels", _I32), ("n_level_groups", _I32), ("loop", _I32), ("loop_passes", _I32),
        ("loop_tolerance", _D),
        ("level_src_start", _PI32), ("level_src_count", _PI32), ("level_tgt_start", _PI32),
        ("level_tgt_count", _PI32), ("level_groups", ctypes.POINTER(VbiGroup)), ("level_reuse", _PI32),
        ("order", _PI32), ("feeds_later", _PI32),
        ("value_weights", _PD), ("slope_weights", _PD), ("end_weights", _PD),
        ("held", _PI32), ("skip_unchanged", _I32), ("max_iterations", _I32), ("tolerance", _D), ("relaxation", _D),
        ("t0", _D), ("h", _D),
        ("n_columns", _I32), ("every", _I32), ("row_capacity", _I64), ("n_record_groups", _I32),
        ("record_groups", ctypes.POINTER(VbiGroup)), ("record_types", _PI32), ("column_from_conn", _PI32),
        ("y", _PD), ("stack", _PD), ("scale", _PD), ("scratch", _PD), ("states", ctypes.POINTER(_P)),
        ("iscratch", _PI32), ("max_group", _I32), ("data", _PD), ("iterations", _PI32), ("residuals", _PD),
        ("stats_capacity", _I64),
        ("n", _I64), ("rows", _I64), ("available", _I32), ("valid", _I32), ("error", VbiError),
        ("n_energy", _I32), ("energy_warmup", _D), ("energy_conn", _PI32), ("energy_limit", _D),
        ("energy", _PD), ("inputs", _PD), ("energy_rows", _PD), ("last_step", _I64), ("t_last", _D),
        ("error_limit", _D), ("error_estimate_max", _D), ("error_max_time", _D), ("error_max_index", _I32),
        ("error_since_row", _D), ("error_rows", _PD),
        ("adaptive", _I32), ("rollback", _I32), ("step_tolerance", _D), ("min_step", _D), ("h_first", _D),
        ("output_interval", _D), ("t_stop", _D), ("n_outputs", _I64),
        ("orders", _PI32), ("interp", _PI32), ("carries", _PI32), ("taylor", _PI32), ("scale_group", _PI32),
        ("step_weights", _PD), ("row_times", _PD),
        ("t", _D), ("h_now", _D), ("h_next", _D), ("err_prev", _D), ("hist_t", _D * HISTORY),
        ("next_output", _I64), ("rejected", _I64), ("over_tolerance", _I64),
        ("h_min_taken", _D), ("h_max_taken", _D), ("done", _I32),
        ("energy_reads", ctypes.POINTER(VbiGroup)), ("energy_read", _PI32), ("energy_used", _PD),
        ("level_records", ctypes.POINTER(VbiGroup)), ("record_merged", _PI32),
    ]


def declare(lib: ctypes.CDLL) -> ctypes.CDLL:
    """Set the signatures of the library's functions; check its ABI and struct size."""
    lib.vbi_cosim_size.restype = ctypes.c_size_t
    lib.vbi_cosim_size.argtypes = []
    lib.vbi_cosim_abi.restype = _I32
    lib.vbi_cosim_abi.argtypes = []
    for name in ("vbi_cosim_validate", "vbi_cosim_start"):
        getattr(lib, name).restype = _I32
        getattr(lib, name).argtypes = [ctypes.POINTER(VbiCosim)]
    for name in ("vbi_cosim_settle", "vbi_cosim_record"):
        getattr(lib, name).restype = _I32
        getattr(lib, name).argtypes = [ctypes.POINTER(VbiCosim), _D]
    lib.vbi_cosim_run.restype = _I32
    lib.vbi_cosim_run.argtypes = [ctypes.POINTER(VbiCosim), _I64]
    if lib.vbi_cosim_abi() != ABI or lib.vbi_cosim_size() != ctypes.sizeof(VbiCosim):
        raise OSError(f"the compiled loop has ABI {lib.vbi_cosim_abi()} and a VbiCosim of {lib.vbi_cosim_size()} "
                      f"bytes; this Python side expects ABI {ABI} and {ctypes.sizeof(VbiCosim)} bytes (rebuild it: "
                      "pip install -e .)")
    return lib


def _ptr(a: np.ndarray, kind: Any) -> Any:
    return a.ctypes.data_as(kind) if a.size else ctypes.cast(None, kind)


def _buffer_ptr(a: np.ndarray, kind: Any) -> Any:
    """A pointer to a run's buffer (new, writable, C-contiguous; empty: NULL) through ctypes' from_buffer, which
    keeps the array alive as ``data_as`` does, in a third of its time (14 of them per run)."""
    return kind(kind._type_.from_buffer(a)) if a.size else ctypes.cast(None, kind)


class _Tables:
    """The plan's read-only tables as ctypes arrays, in a template VbiCosim (made once per plan)."""

    _CACHE: dict[int, tuple[Plan, _Tables]] = {}

    @classmethod
    def of(cls, plan: Plan) -> _Tables:
        hit = cls._CACHE.get(id(plan))
        if hit is not None and hit[0] is plan:
            return hit[1]
        tables = cls(plan)
        if len(cls._CACHE) >= 64:
            cls._CACHE.clear()
        cls._CACHE[id(plan)] = (plan, tables)
        return tables

    def __init__(self, plan: Plan):
        self._keep: list[Any] = []   # every array the template points into
        c = self.c = VbiCosim()
        c.abi, c.scheme, c.n_fmus, c.n_conn = ABI, plan.scheme, plan.n_fmus, plan.n_conn
        c.sources, c.targets = self._groups(plan.sources), self._groups(plan.targets)
        c.gradients, c.derivatives = self._groups(plan.gradients), self._groups(plan.derivatives)
        level_groups: list[Group] = []
        starts: list[list[int]] = [[], [], [], []]
        reuse: list[int] = []
        records: list[Group | None] = []
        for lv in plan.levels:
            starts[0].append(len(level_groups))
            starts[1].append(len(lv.sources))
            level_groups += lv.sources
            reuse += [int(r) for r in lv.reuse]
            records += list(lv.records) or [None] * len(lv.sources)
            starts[2].append(len(level_groups))
            starts[3].append(len(lv.targets))
            level_groups += lv.targets
            reuse += [0] * len(lv.targets)
            records += [None] * len(lv.targets)
        self._settle_records(plan, level_groups, records)
        c.n_levels, c.n_level_groups, c.loop = len(plan.levels), len(level_groups), int(plan.loop)
        arrays = [self._int32(s) for s in starts]
        c.level_src_start, c.level_src_count, c.level_tgt_start, c.level_tgt_count = arrays
        c.level_groups = self._groups(level_groups)
        c.level_reuse = self._int32(reuse)
        c.order, c.feeds_later = self._int32(plan.order), self._int32(plan.feeds_later)
        # the loop wants a connection's four weights together: [available][connection][row]
        c.value_weights = self._double(plan.value_weights.transpose(0, 2, 1))
        c.slope_weights = self._double(plan.slope_weights.transpose(0, 2, 1))
        c.end_weights = self._double(plan.end_weights)
        c.held = self._int32(plan.held)
        c.skip_unchanged = int(plan.skip_unchanged)
        c.n_columns = plan.n_columns
        c.n_record_groups = len(plan.record_groups)
        c.record_groups = self._groups(plan.record_groups)
        c.record_types = self._int32(plan.record_types)
        c.column_from_conn = self._int32(plan.column_from_conn)
        c.max_group = plan.max_group
        c.n_energy = plan.energy_conn.shape[0]
        c.energy_conn = self._int32(plan.energy_conn)
        c.orders, c.interp = self._int32(plan.orders), self._int32(plan.interp)
        c.carries, c.taylor = self._int32(plan.carries), self._int32(plan.taylor)
        c.scale_group = self._int32(plan.scale_group)
        if plan.energy_read.any():
            c.energy_reads, c.energy_read = self._groups(plan.energy_reads), self._int32(plan.energy_read)

    def _settle_records(self, plan: Plan, level_groups: list[Group], records: list[Group | None]) -> None:
        """level_records (a source group's references, then its merged record group's) and record_merged."""
        merged = [r for r in records if r is not None]
        if not merged:
            return
        empty = np.zeros(0, dtype=np.int32)
        both = [Group(g.fmu, np.concatenate([g.vrs, r.vrs]), np.concatenate([g.index, r.index]))
                if r is not None else Group(g.fmu, empty.astype(np.uint32), empty)
                for g, r in zip(level_groups, records)]
        self.c.level_records = self._groups(both)
        self.c.record_merged = self._int32([any(g is r for r in merged) for g in plan.record_groups])

    def _int32(self, values: Any) -> Any:
        a = np.ascontiguousarray(values, dtype=np.int32)
        self._keep.append(a)
        return _ptr(a, _PI32)

    def _double(self, values: np.ndarray) -> Any:
        a = np.ascontiguousarray(values, dtype=np.float64)
        self._keep.append(a)
        return _ptr(a, _PD)

    def _groups(self, groups: Sequence[Group]) -> Any:
        arr = (VbiGroup * max(1, len(groups)))()
        for k, g in enumerate(groups):
            vrs = np.ascontiguousarray(g.vrs, dtype=np.uint32)
            idx = np.ascontiguousarray(g.index, dtype=np.int32)
            self._keep += [vrs, idx]
            arr[k].fmu, arr[k].n = g.fmu, g.n
            arr[k].vrs, arr[k].index = _ptr(vrs, _PU32), _ptr(idx, _PI32)
            if g.types is not None:          # a connection group with Integer or Boolean references
                types = np.ascontiguousarray(g.types, dtype=np.int32)
                self._keep.append(types)
                arr[k].types = _ptr(types, _PI32)
        self._keep.append(arr)
        return arr


class CompiledLoop:
    """Runs a Plan in the compiled library on the given buffers (see :class:`~orchestrator.cosim.loop.master.Master`).

    Parameters
    ----------
    lib : ctypes.CDLL
        From :func:`orchestrator.cosim.loop.native.library`.
    plan : Plan
    functions : sequence of dict
        Per FMU: ``component`` and the addresses of :data:`FMI_FUNCTIONS` (0 if absent).
    buffers : LoopBuffers
        The arrays the loop reads and writes (kept alive by the caller).
    """

    def __init__(self, lib: ctypes.CDLL, plan: Plan, functions: Sequence[dict[str, int]], buffers: Any,
                 t0: float, h: float, every: int, tolerance: float, max_iterations: int, relaxation: float):
        self._lib = lib
        self._tables = _Tables.of(plan)
        c = VbiCosim()
        ctypes.memmove(ctypes.byref(c), ctypes.byref(self._tables.c), ctypes.sizeof(VbiCosim))
        fmus = (VbiFmu * plan.n_fmus)()
        self._fmi3 = []                      # the FMI 3.0 FMUs' VbiFmi3, alive while the loop runs
        for k, f in enumerate(functions):
            if "instance" in f:               # FMI 3.0: the component is its VbiFmi3
                calls, slots = fmi3_slots(lib, f)
                self._fmi3.append(calls)
                f = {"component": ctypes.addressof(calls), **slots}
            fmus[k] = VbiFmu(f["component"], *[f.get(name) or None for name in FMI_FUNCTIONS])
        self._fmus = fmus
        c.fmus = fmus
        c.loop_passes, c.loop_tolerance = buffers.loop_passes, buffers.loop_tolerance
        c.max_iterations, c.tolerance, c.relaxation, c.t0, c.h = max_iterations, tolerance, relaxation, t0, h
        c.every, c.row_capacity = every, buffers.data.shape[0]
        b = buffers
        c.y, c.stack, c.scale = _buffer_ptr(b.y, _PD), _buffer_ptr(b.stack, _PD), _buffer_ptr(b.scale, _PD)
        c.scratch = _buffer_ptr(b.scratch, _PD)
        self._states = (_P * plan.n_fmus)()
        c.states = self._states
        c.iscratch = _buffer_ptr(b.iscratch, _PI32)
        c.data = _buffer_ptr(b.data, _PD)
        c.iterations, c.residuals = _buffer_ptr(b.iterations, _PI32), _buffer_ptr(b.residuals, _PD)
        c.stats_capacity = b.iterations.size
        c.energy_limit, c.energy_warmup = b.energy_limit, b.energy_warmup
        c.last_step, c.t_last = b.last_step, b.t_last
        c.error_limit, c.error_max_index, c.error_rows = b.error_limit, -1, _buffer_ptr(b.error_rows, _PD)
        c.energy, c.inputs = _buffer_ptr(b.energy, _PD), _buffer_ptr(b.inputs, _PD)
        c.energy_rows = _buffer_ptr(b.energy_rows, _PD)
        c.row_times = _buffer_ptr(b.row_times, _PD)
        c.energy_used = _buffer_ptr(b.energy_used, _PD)
        a = b.adaptive
        if a is not None:
            c.adaptive, c.rollback, c.step_tolerance, c.min_step = 1, int(a.rollback), a.tolerance, a.min_step
            c.h_first, c.output_interval, c.t_stop, c.n_outputs = a.h_first, a.output_interval, a.t_stop, a.n_outputs
            c.step_weights = _buffer_ptr(b.step_weights, _PD)
        self._c = c
        self._ref = ctypes.byref(c)
        if lib.vbi_cosim_validate(self._ref) != 0:
            raise ValueError(f"the compiled loop refused its plan: {c.error.message.decode(errors='replace')}")
        self._validated = bytes(c)           # restart(): the loop as it was before its first call

    def restart(self) -> None:
        """The loop as validated, before its first call (its buffers reset by the caller)."""
        ctypes.memmove(self._ref, self._validated, len(self._validated))

    # -- progress -----------------------------------------------------------------
    @property
    def steps(self) -> int:
        return int(self._c.n)

    @property
    def rows(self) -> int:
        return int(self._c.rows)

    @property
    def error_estimate(self) -> tuple[float, float, int]:
        """The largest local error estimate so far, its time and connection (-1: none yet)."""
        c = self._c
        return float(c.error_estimate_max), float(c.error_max_time), int(c.error_max_index)

    @property
    def adaptive_progress(self) -> StepStats:
        """Adaptive steps: the current time, whether stop_time is reached, the step statistics."""
        c = self._c
        return StepStats(float(c.t), bool(c.done), int(c.rejected), int(c.over_tolerance), float(c.h_min_taken),
                         float(c.h_max_taken))

    def _outcome(self, rc: int) -> LoopError | None:
        if rc == 0:
            return None
        e = self._c.error
        return LoopError(outcome=int(e.outcome), function=int(e.function), status=int(e.status), fmu=int(e.fmu),
                         index=int(e.index), time=float(e.time), value=float(e.value), residual=float(e.residual),
                         iterations=int(e.iterations), message=e.message.decode(errors="replace"))

    # -- the loop ---------------------------------------------------------------------
    def settle(self, time: float) -> LoopError | None:
        return self._outcome(self._lib.vbi_cosim_settle(self._ref, time))

    def start(self) -> LoopError | None:
        return self._outcome(self._lib.vbi_cosim_start(self._ref))

    def record(self, time: float) -> LoopError | None:
        return self._outcome(self._lib.vbi_cosim_record(self._ref, time))

    def run(self, steps: int) -> LoopError | None:
        return self._outcome(self._lib.vbi_cosim_run(self._ref, steps))


__all__ = ["ABI", "CompiledLoop", "FMI_FUNCTIONS", "HISTORY", "ROWS", "declare"]
