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

Without a C compiler
--------------------
The install still succeeds; the library is then missing, and a run uses
:class:`~orchestrator.cosim.reference_loop.ReferenceLoop`, saying so once per process.
That is not a second implementation kept beside the first: it is the reference the
tests check the compiled loop against (same plan, same FMI calls by the same pointers,
same order of floating-point operations, results compared bit for bit), written for
reading, not speed; it is promoted to run the product only where the compiled loop
cannot exist. Any change to the algorithm changes both or the tests fail. The
environment variable ``VBI_COSIM_LOOP=reference`` selects it explicitly (for those
tests); ``compiled`` (default) falls back only when the library cannot be had.

May import: the standard library, numpy and :mod:`orchestrator.cosim` (plan, errors),
and :mod:`vbi_common.native.build_native` to compile when the library is out of date.
"""

from __future__ import annotations

import ctypes
import os
import sys
from pathlib import Path
from typing import Any

FOLDER = Path(__file__).resolve().parent
#: Selects the loop: "compiled" (default; the reference only when no library can be had) or "reference".
ENV = "VBI_COSIM_LOOP"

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
    OSError, NativeBuildError
        It cannot be built or loaded (the reason is in the message).
    """
    if "lib" not in _STATE:
        from orchestrator.cosim.native.abi import declare

        _STATE["lib"] = declare(ctypes.CDLL(str(build())))
    return _STATE["lib"]


def unavailable_reason() -> str | None:
    """None when the compiled loop loads, else why not (the first attempt's reason, kept)."""
    if "reason" not in _STATE:
        try:
            library()
            _STATE["reason"] = None
        except Exception as exc:  # NativeBuildError, OSError: any reason means the reference runs
            _STATE["reason"] = f"{type(exc).__name__}: {exc}"
    return _STATE["reason"]


def loop_executor(master: Any) -> Any:
    """The executor of ``master``'s plan: the compiled loop, or the reference (see above)."""
    choice = os.environ.get(ENV, "compiled")
    args = (master.buffers, master.t0, master.h, master.every, master.iteration.tolerance,
            master.iteration.max_iterations, master.iteration.relaxation)
    if choice != "reference":
        reason = unavailable_reason()
        if reason is None:
            from orchestrator.cosim.native.abi import CompiledLoop

            return CompiledLoop(library(), master.plan, [a.functions() for a in master.adapters], *args)
        if not _STATE.get("told"):
            _STATE["told"] = True
            print(f"vbi: the compiled co-simulation loop is not available ({reason.splitlines()[0]}); "
                  "running the Python reference loop instead, several times slower. Install a C compiler "
                  "and reinstall (pip install -e .) to get it.", file=sys.stderr)
    from orchestrator.cosim.reference_loop import ReferenceLoop

    return ReferenceLoop(master.plan, master.adapters, *args)
