"""The floor of the master overhead: the compiled loop's own FMI calls, replayed without its logic.

``per_step(system, options, steps)`` runs the same system three times on fresh FMU
instances, each initialised exactly as ``Orchestrator.run`` does:

1. traced: the compiled loop steps spy FMUs (bench/floor/floor.c) that forward every
   call to the real FMUs and log it with its arguments;
2. floor: ``vbi_floor_replay`` makes the logged calls of the steps again, in order and
   with the same arguments (values set, times, FMU states), on fresh FMUs: the same FMI
   traffic and FMU work, none of the loop's coupling logic;
3. loop: the compiled loop steps the real FMUs (``Master.run``), timed.

Both timings exclude instantiation and initialisation.
"""

from __future__ import annotations

import ctypes
import time
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.cosim.fmi.instances import InstancePool
from orchestrator.cosim.loop import native
from orchestrator.cosim.loop.native.abi import FMI_FUNCTIONS, CompiledLoop, VbiFmu
from orchestrator.cosim.loop.schemes import SCHEMES
from orchestrator.cosim.runner import Orchestrator, RunOptions
from orchestrator.cosim.system import Assembly, System, assemble

FLOOR = Path(__file__).resolve().parent / "floor"
_LIB: list[ctypes.CDLL] = []


def library() -> ctypes.CDLL:
    """bench/floor/floor.c, compiled by the project's native build (once)."""
    if not _LIB:
        from vbi_common.native import build_native as bn

        model = bn.read_manifest(FLOOR)
        lib_path = bn.library_path(model)
        if (not bn.is_up_to_date(model, lib_path)
                or lib_path.stat().st_mtime < (native.FOLDER / "vbi_cosim.h").stat().st_mtime):
            bn.compile_library(model, lib_path, extra_flags=("-I", str(native.FOLDER)))
        lib = ctypes.CDLL(str(lib_path))
        lib.vbi_trace_new.restype = ctypes.c_void_p
        lib.vbi_trace_new.argtypes = [ctypes.c_int64, ctypes.c_int64, ctypes.c_int64, ctypes.c_int32]
        lib.vbi_trace_free.argtypes = [ctypes.c_void_p]
        lib.vbi_trace_record.argtypes = [ctypes.c_void_p, ctypes.c_int32]
        lib.vbi_trace_calls.restype = ctypes.c_int64
        lib.vbi_trace_calls.argtypes = [ctypes.c_void_p]
        lib.vbi_spy_size.restype = ctypes.c_size_t
        lib.vbi_spy_init.restype = ctypes.c_int32
        lib.vbi_spy_init.argtypes = [ctypes.c_void_p, ctypes.POINTER(VbiFmu), ctypes.POINTER(VbiFmu), ctypes.c_int32,
                                     ctypes.c_void_p]
        lib.vbi_floor_replay.restype = ctypes.c_int64
        lib.vbi_floor_replay.argtypes = [ctypes.c_void_p, ctypes.POINTER(VbiFmu), ctypes.POINTER(ctypes.c_double),
                                         ctypes.POINTER(ctypes.c_int32), ctypes.POINTER(ctypes.c_void_p)]
        _LIB.append(lib)
    return _LIB[0]


def _fmu_array(functions: list[dict[str, int]]) -> Any:
    arr = (VbiFmu * len(functions))()
    for k, f in enumerate(functions):
        arr[k].component = f["component"]
        for name in FMI_FUNCTIONS:
            setattr(arr[k], name, f.get(name) or None)
    return arr


class _Run:
    """Fresh instances of a system, initialised as Orchestrator.run does, and their master."""

    def __init__(self, assembly: Assembly, opts: RunOptions, steps: int):
        self.pool = InstancePool(keep=False)
        self.adapters = [self.pool.acquire(info, inst.name, opts.start_time)
                         for inst, info in zip(assembly.system.instances, assembly.infos)]
        self.master = SCHEMES[opts.scheme](assembly, self.adapters, opts.start_time, opts.step, opts.iteration,
                                           every=opts.output_every, steps=steps)
        self.orchestrator = Orchestrator(assembly, opts)

    def initialise(self) -> None:
        self.orchestrator._initialize(self.adapters, self.master)
        self.master.record()

    def close(self) -> None:
        self.pool.release(self.adapters, reusable=False)


def per_step(system: System | Assembly, opts: RunOptions, steps: int) -> tuple[float, float, int]:
    """(floor µs, compiled loop µs, FMI calls) per exchange step over ``steps`` steps."""
    lib = library()
    assembly = system if isinstance(system, Assembly) else assemble(system, opts.extrapolation)
    m = 10 if SCHEMES[opts.scheme].iterative else 1   # room for 10 iterations per step on average
    n_conn = len(assembly.connections) + len(assembly.record) + 8
    trace = lib.vbi_trace_new(steps * (8 + 12 * m) * len(assembly.infos) + 64, steps * 4 * m * n_conn + 64,
                              steps * 2 * m * n_conn + 64, 64)
    if not trace:
        raise MemoryError("cannot allocate the trace")
    try:
        traced = _Run(assembly, opts, steps)
        try:
            real = _fmu_array([a.functions() for a in traced.adapters])
            n = len(traced.adapters)
            spies = ctypes.create_string_buffer(lib.vbi_spy_size() * n)
            spy_fmus = (VbiFmu * n)()
            if lib.vbi_spy_init(spies, spy_fmus, real, n, trace) != 0:
                raise RuntimeError("vbi_spy_init failed")
            spy_functions = [{"component": ctypes.addressof(spies) + k * lib.vbi_spy_size(),
                              **{name: getattr(spy_fmus[k], name) or 0 for name in FMI_FUNCTIONS}} for k in range(n)]
            mt = traced.master
            mt._loop = CompiledLoop(native.library(), mt.plan, spy_functions, mt.buffers, mt.t0, mt.h, mt.every,
                                    mt.iteration.tolerance, mt.iteration.max_iterations, mt.iteration.relaxation)
            traced.initialise()
            lib.vbi_trace_record(trace, 1)
            mt.run(steps)
            lib.vbi_trace_record(trace, 0)
            calls = lib.vbi_trace_calls(trace)
            if calls < 0:
                raise RuntimeError("the trace overflowed its buffers")
        finally:
            traced.close()
        floor = _Run(assembly, opts, steps)
        try:
            floor.initialise()
            fmus = _fmu_array([a.functions() for a in floor.adapters])
            buf = np.zeros(65536)
            ibuf = np.zeros(65536, dtype=np.int32)
            slots = (ctypes.c_void_p * 64)()
            t = time.perf_counter()
            bad = lib.vbi_floor_replay(trace, fmus, buf.ctypes.data_as(ctypes.POINTER(ctypes.c_double)),
                                       ibuf.ctypes.data_as(ctypes.POINTER(ctypes.c_int32)), slots)
            floor_s = time.perf_counter() - t
            if bad:
                raise RuntimeError(f"the replay failed at call {bad - 1}")
        finally:
            floor.close()
        loop = _Run(assembly, opts, steps)
        try:
            loop.initialise()
            t = time.perf_counter()
            loop.master.run(steps)
            loop_s = time.perf_counter() - t
        finally:
            loop.close()
    finally:
        lib.vbi_trace_free(trace)
    return floor_s / steps * 1e6, loop_s / steps * 1e6, int(calls)
