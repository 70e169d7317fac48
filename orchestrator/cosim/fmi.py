"""The one chokepoint between the orchestrator and the FMUs' FMI functions.

Every FMI call the master makes goes through :class:`FmuAdapter`. A call that returns
a status worse than ``fmi2Warning`` (or that fails to load at all) becomes an
:class:`FmiCallError`, a :class:`~vbi_common.errors.SimulationError` that names the
FMU instance, the FMI function, the status and the simulation time. Only this module
and :mod:`orchestrator.cosim.fmu_info` (which reads model descriptions) import fmpy.
"""

from __future__ import annotations

import ctypes
import shutil
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

import numpy as np

from orchestrator.cosim.fmu_info import FmuInfo
from vbi_common.errors import SimulationError

#: FMI 2.0 status codes, in order.
STATUS_NAMES = ("fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal", "fmi2Pending")


class FmiCallError(SimulationError):
    """An FMI function returned an error status (or could not be called).

    Attributes
    ----------
    status : str
        Status name, e.g. ``fmi2Error``.
    """

    def __init__(self, message: str, *, status: str, time: float | None, fmu: str, function: str):
        self.status = status
        super().__init__(message, time=time, fmu=fmu, function=function)


class FmuAdapter:
    """One instantiated co-simulation FMU; every FMI call of the master goes here.

    Parameters
    ----------
    info : FmuInfo
        From :func:`read_fmu_info`.
    instance_name : str
        The instance name used in errors and in ``fmi2Instantiate``.
    unzip_dir : Path
        Where to extract the FMU (an empty or missing folder).

    Notes
    -----
    ``time`` is the simulation time the adapter reports in errors; the master sets
    it before each call that may fail at a known time.
    """

    def __init__(self, info: FmuInfo, instance_name: str, unzip_dir: Path):
        self.info = info
        self.name = instance_name
        self.time: float | None = None
        self._unzip_dir = Path(unzip_dir)
        self._slave: Any = None
        self._instantiated = False
        # Per value-reference list (by identity; the list is kept alive here): a ctypes
        # array of the references and a value buffer with a numpy view on it, so a
        # repeated get/set with the same list builds nothing.
        self._buffers: dict[int, tuple[Any, ...]] = {}
        # Output cache for the per-step calls (after the first doStep only): a miss reads
        # every Real output in one call; setting inputs makes stale only the outputs that
        # depend on them (ModelStructure), stepping or restoring a state makes all stale.
        out = [v for v in info.variables.values() if v.causality == "output" and v.type == "Real"]
        self._out_vrs = [v.value_reference for v in out]
        self._out_pos = {vr: k for k, vr in enumerate(self._out_vrs)}
        self._known = np.zeros(len(out))
        self._fresh = np.zeros(len(out), dtype=bool)
        self._caching = False
        self._all_fresh = False   # shortcut: every entry of _fresh is True
        self._depends: dict[int, np.ndarray] = {}   # input vr -> positions of the outputs depending on it
        everything = np.arange(len(out))
        inputs = [v for v in info.variables.values() if v.causality in ("input", "parameter")]
        for inp in inputs:
            self._depends[inp.value_reference] = np.array(
                [k for k, v in enumerate(out) if v.depends_on is None or inp.name in v.depends_on], dtype=int)
        self._all_outputs = everything
        self._load()

    # -- the chokepoint --------------------------------------------------------
    def _call(self, function: str, method: str, *args: Any) -> Any:
        if method[:3] != "get":
            self._fresh[:] = False     # anything but a get may change outputs
            self._all_fresh = False
        try:
            return getattr(self._slave, method)(*args)
        except _fmi_call_exception() as exc:
            code = int(getattr(exc, "status", -1))
            status = STATUS_NAMES[code] if 0 <= code < len(STATUS_NAMES) else f"status {code}"
            raise FmiCallError(f"{function} returned {status}", status=status, time=self.time,
                               fmu=self.name, function=function) from exc
        except (OSError, ValueError, TypeError, ArithmeticError) as exc:
            raise FmiCallError(f"{function} failed: {exc}", status="exception", time=self.time,
                               fmu=self.name, function=function) from exc

    def _load(self) -> None:
        from fmpy import extract
        from fmpy.fmi2 import FMU2Slave

        try:
            extract(str(self.info.path), unzipdir=str(self._unzip_dir))
            self._slave = FMU2Slave(guid=self.info.guid, unzipDirectory=str(self._unzip_dir),
                                    modelIdentifier=self.info.model_identifier,
                                    instanceName=self.name)
            # the raw C functions (fmpy set their argtypes), for the per-step calls
            self._c_get_real = getattr(self._slave.dll, "fmi2GetReal")
            self._c_set_real = getattr(self._slave.dll, "fmi2SetReal")
            self._c_do_step = getattr(self._slave.dll, "fmi2DoStep")
        except Exception as exc:  # fmpy raises bare Exception when the binary is missing
            raise FmiCallError(f"cannot load the FMU's shared library: {exc}", status="exception",
                               time=None, fmu=self.name, function="load") from exc

    # -- life cycle --------------------------------------------------------------
    def instantiate(self) -> None:
        try:
            self._slave.instantiate()
        except FmiCallError:
            raise
        except Exception as exc:  # fmpy: "Failed to instantiate model"
            raise FmiCallError(f"fmi2Instantiate failed: {exc}", status="exception", time=self.time,
                               fmu=self.name, function="fmi2Instantiate") from exc
        self._instantiated = True

    def setup_experiment(self, start_time: float, stop_time: float | None) -> None:
        self._call("fmi2SetupExperiment", "setupExperiment", None, start_time, stop_time)

    def enter_initialization_mode(self) -> None:
        self._call("fmi2EnterInitializationMode", "enterInitializationMode")

    def exit_initialization_mode(self) -> None:
        self._call("fmi2ExitInitializationMode", "exitInitializationMode")

    def terminate(self) -> None:
        self._call("fmi2Terminate", "terminate")

    def free(self) -> None:
        """Free the instance and unload the library; safe to call twice."""
        if self._slave is None:
            return
        slave, self._slave = self._slave, None
        try:
            if self._instantiated:
                self._instantiated = False
                fn = slave.fmi2FreeInstance
                fn(slave.component)
            # The shared library stays loaded on purpose: a pythonfmu FMU runs in this
            # very interpreter, and Python objects created through its wrapper can
            # outlive the instance; unloading the library under them is not safe.
        finally:
            shutil.rmtree(self._unzip_dir, ignore_errors=True)

    # -- values --------------------------------------------------------------
    def get_real(self, vrs: Sequence[int]) -> list[float]:
        return self._call("fmi2GetReal", "getReal", vrs)

    def set_real(self, vrs: Sequence[int], values: Sequence[float]) -> None:
        self._call("fmi2SetReal", "setReal", vrs, values)

    def _buffer(self, vrs: Sequence[int]) -> tuple[Any, ...]:
        """(vrs, ctypes vrs, ctypes values, numpy view of the values, output positions, stale-on-set positions)."""
        hit = self._buffers.get(id(vrs))
        if hit is None or hit[0] is not vrs:
            n = len(vrs)
            c_vrs = (ctypes.c_uint * n)(*vrs)
            c_vals = (ctypes.c_double * n)()
            view = np.frombuffer(c_vals, dtype=np.float64, count=n) if n else np.zeros(0)
            pos = (np.array([self._out_pos[vr] for vr in vrs], dtype=int)
                   if all(vr in self._out_pos for vr in vrs) else None)
            stale = [self._depends.get(vr, self._all_outputs) for vr in vrs]
            stale_pos = np.unique(np.concatenate(stale)) if stale else np.zeros(0, dtype=int)
            hit = (vrs, c_vrs, c_vals, view, pos, stale_pos)
            self._buffers[id(vrs)] = hit
        return hit

    def get_real_array(self, vrs: Sequence[int]) -> np.ndarray:
        """The values ``fmi2GetReal`` returns for ``vrs``, in a buffer kept for ``vrs``.

        The returned view is valid until the next call with the same list; ``vrs``
        should be a list the caller keeps (buffers are cached by its identity). After
        the first step, outputs the FMU cannot have changed since they were last read
        (no step, no state restored, no input set they depend on) come from the cache.
        """
        _, c_vrs, c_vals, view, pos, _ = self._buffer(vrs)
        if self._caching and pos is not None:
            if not (self._all_fresh or self._fresh[pos].all()):
                _, c_all, c_all_vals, all_view, _, _ = self._buffer(self._out_vrs)
                self._check(self._c_get_real, "fmi2GetReal", self._slave.component, c_all, len(self._out_vrs),
                            c_all_vals)
                self._known[:] = all_view
                self._fresh[:] = True
                self._all_fresh = True
            self._known.take(pos, out=view)
            return view
        self._check(self._c_get_real, "fmi2GetReal", self._slave.component, c_vrs, len(vrs), c_vals)
        return view

    def set_real_array(self, vrs: Sequence[int], values: np.ndarray) -> None:
        """``fmi2SetReal`` from a float array (same values as :meth:`set_real` with ``values.tolist()``)."""
        _, c_vrs, c_vals, view, _, stale = self._buffer(vrs)
        view[:] = values
        self._fresh[stale] = False
        self._all_fresh = False
        self._check(self._c_set_real, "fmi2SetReal", self._slave.component, c_vrs, len(vrs), c_vals)


    def _check(self, fn: Any, function: str, *args: Any) -> None:
        """Call a raw FMI function; a status worse than fmi2Warning is an FmiCallError (as in :meth:`_call`)."""
        try:
            status = fn(*args)
        except (OSError, ValueError, TypeError, ArithmeticError) as exc:
            raise FmiCallError(f"{function} failed: {exc}", status="exception", time=self.time,
                               fmu=self.name, function=function) from exc
        if status > 1:
            name = STATUS_NAMES[status] if 0 <= status < len(STATUS_NAMES) else f"status {status}"
            raise FmiCallError(f"{function} returned {name}", status=name, time=self.time,
                               fmu=self.name, function=function)

    def get_integer(self, vrs: Sequence[int]) -> list[int]:
        return self._call("fmi2GetInteger", "getInteger", vrs)

    def set_integer(self, vrs: Sequence[int], values: Sequence[int]) -> None:
        self._call("fmi2SetInteger", "setInteger", vrs, values)

    def get_boolean(self, vrs: Sequence[int]) -> list[bool]:
        return self._call("fmi2GetBoolean", "getBoolean", vrs)

    def set_boolean(self, vrs: Sequence[int], values: Sequence[bool]) -> None:
        self._call("fmi2SetBoolean", "setBoolean", vrs, values)

    def set_string(self, vrs: Sequence[int], values: Sequence[str]) -> None:
        self._call("fmi2SetString", "setString", vrs, values)

    def set_real_input_derivatives(self, vrs: Sequence[int], slopes: Sequence[float]) -> None:
        """First time derivatives of Real inputs over the coming step (1/s times unit)."""
        self._call("fmi2SetRealInputDerivatives", "setRealInputDerivatives", vrs, [1] * len(vrs), slopes)

    # -- stepping and state -----------------------------------------------------
    def do_step(self, current_time: float, step_size: float) -> None:
        self.time = current_time
        self._fresh[:] = False
        self._all_fresh = False
        self._caching = True
        self._check(self._c_do_step, "fmi2DoStep", self._slave.component, current_time, step_size, 1)
        self.time = current_time + step_size

    def get_state(self) -> Any:
        return self._call("fmi2GetFMUstate", "getFMUstate")

    def set_state(self, state: Any) -> None:
        self._call("fmi2SetFMUstate", "setFMUstate", state)

    def free_state(self, state: Any) -> None:
        self._call("fmi2FreeFMUstate", "freeFMUstate", state)


_FMI_CALL_EXCEPTION: Any = None


def _fmi_call_exception() -> type[Exception]:
    """fmpy's exception for a failed FMI call, imported once (fmpy loads lazily)."""
    global _FMI_CALL_EXCEPTION
    if _FMI_CALL_EXCEPTION is None:
        from fmpy.fmi1 import FMICallException

        _FMI_CALL_EXCEPTION = FMICallException
    return _FMI_CALL_EXCEPTION


def set_start_values(adapter: FmuAdapter, values: Mapping[str, Any]) -> None:
    """Set start values (parameters, initial inputs) by name, each with its FMI type."""
    by_type: dict[str, tuple[list[int], list[Any]]] = {}
    for name, value in values.items():
        var = adapter.info.variables[name]
        vrs, vals = by_type.setdefault(var.type, ([], []))
        vrs.append(var.value_reference)
        vals.append(value)
    setters: dict[str, Callable[[Sequence[int], Sequence[Any]], None]] = {"Real": adapter.set_real, "Integer": adapter.set_integer,
               "Enumeration": adapter.set_integer, "Boolean": adapter.set_boolean,
               "String": adapter.set_string}
    for kind, (vrs, vals) in by_type.items():
        setters[kind](vrs, vals)
