"""The compiled co-simulation loop (C99) and how it is built and loaded.

The per-step loop of every scheme (``vbi_cosim.h``; ``cosim_loop.c``: Jacobi and
Gauss-Seidel advances, settle sweep, finiteness checks, history, recording;
``cosim_iterative.c``: rollback and Aitken; ``cosim_calls.c``: the FMI calls by pointer
and their status checks; ``cosim_plan.c``: the plan's validation) is one shared library,
``_build/<platform>/vbi_cosim.so`` next to the sources, loaded with ctypes
(:mod:`.abi` mirrors the structs). The Python side only configures it.

Why compiled C at install time, not numba
-----------------------------------------
The loop's work is calling FMI functions by pointer, for any FMU. In C that is a call
through the standard's own ``fmi2...TYPE`` typedefs, checked by the compiler; the native
FMUs are C99 built by the same mechanism (:mod:`vbi_common.native.build_native`, run by
``pip install -e .`` and again whenever a source is newer than the library), so the
loop adds no toolchain. numba would add LLVM (some 150 MB) to the dependencies, a JIT
compile of seconds in every process without a warm on-disk cache (the start-up budget
of ``vbi run --default`` is one second in all), and calls of C function pointers
through ctypes signatures it must type-infer; and the same code would still need a
C-level FMI call for FMUs' pointers. C keeps one language for everything below FMI.

A C compiler is an install requirement
--------------------------------------
``setup.py`` refuses to install without one, naming the packages that provide it, as
numpy and scipy do when built from source. The compiled loop is the one implementation
of the master's algorithm; the tests hold it to golden histories recorded from it
(``tests/orchestrator/golden.py``) and to independent solutions (closed forms, the
monolithic solve) at a tolerance. The Python FMU backend (pythonfmu FMUs) runs under it
like any other FMU.

May import: the standard library, numpy and :mod:`orchestrator.cosim` (plan, errors),
and :mod:`vbi_common.native.build_native` to compile when the library is out of date.
"""

from __future__ import annotations

import ctypes
from pathlib import Path
from typing import Any

FOLDER = Path(__file__).resolve().parent

_STATE: dict[str, Any] = {}


def build(force: bool = False) -> Path:
    """The library, compiled first if it is missing or older than a source (or always, ``force``).

    The folder's ``native.json`` (``"fmi_wrapper": false``) names the sources; the
    compile is :mod:`vbi_common.native.build_native`'s, as for the native FMUs.

    Raises
    ------
    vbi_common.native.build_native.NativeBuildError
        No C compiler, or the compiler failed.
    """
    from vbi_common.native import build_native as bn

    model = bn.read_manifest(FOLDER)
    lib = bn.library_path(model)
    if force or not bn.is_up_to_date(model, lib):
        bn.compile_library(model, lib)
    return lib


def library() -> ctypes.CDLL:
    """The loaded library (once per process).

    Raises
    ------
    OSError
        The library cannot be loaded, or it is of another ABI (rebuild it).
    NativeBuildError
        It cannot be built: the message says why and that vbi needs a C compiler.
    """
    if "lib" not in _STATE:
        from orchestrator.cosim.loop.native.abi import declare
        from vbi_common.native.build_native import NativeBuildError

        try:
            path = build()
        except NativeBuildError as exc:
            raise NativeBuildError(f"the compiled co-simulation loop ({FOLDER}) cannot be built: {exc}. vbi needs a "
                                   "C compiler (see the README's install notes), then: pip install -e .") from exc
        _STATE["lib"] = declare(ctypes.CDLL(str(path)))
    return _STATE["lib"]


def loop_executor(master: Any) -> Any:
    """The compiled loop over ``master``'s plan, FMUs and buffers."""
    from orchestrator.cosim.loop.native.abi import CompiledLoop

    return CompiledLoop(library(), master.plan, [a.functions() for a in master.adapters], master.buffers,
                        master.t0, master.h, master.every, master.iteration.tolerance,
                        master.iteration.max_iterations, master.iteration.relaxation)
