"""The one chokepoint between the orchestrator and fmpy.

Every FMI call the master makes goes through :class:`FmuAdapter`. A call that returns
a status worse than ``fmi2Warning`` (or that fails to load at all) becomes an
:class:`FmiCallError`, a :class:`~orchestrator.errors.SimulationError` that names the
FMU instance, the FMI function, the status and the simulation time. No other module
imports fmpy.

Reading a model description (:func:`read_fmu_info`) turns a missing file, a file that
is not a zip, or a zip without a readable ``modelDescription.xml`` into a
:class:`~orchestrator.errors.ScenarioError`, because that happens before anything runs.
"""

from __future__ import annotations

import shutil
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Mapping, Sequence

from orchestrator.errors import Problem, ScenarioError, SimulationError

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


@dataclass(frozen=True)
class VariableInfo:
    """One scalar variable as an FMU's model description declares it.

    ``depends_on`` lists the inputs an output depends on directly; ``None`` means
    the FMU did not say, which FMI 2.0 reads as "all inputs".
    """

    name: str
    value_reference: int
    type: str
    causality: str
    variability: str
    unit: str
    start: Any
    description: str
    depends_on: tuple[str, ...] | None = None


@dataclass(frozen=True)
class FmuInfo:
    """What the master needs to know about an FMU file before instantiating it."""

    path: Path
    model_name: str
    model_identifier: str
    fmi_version: str
    guid: str
    generation_tool: str
    description: str
    variables: Mapping[str, VariableInfo]
    can_get_and_set_state: bool
    can_interpolate_inputs: bool
    max_output_derivative_order: int
    can_handle_variable_step: bool
    default_step: float | None
    default_stop: float | None

    def by_causality(self, causality: str) -> list[VariableInfo]:
        return [v for v in self.variables.values() if v.causality == causality]


def _unit_of(variable: Any) -> str:
    if getattr(variable, "unit", None):
        return variable.unit
    declared = getattr(variable, "declaredType", None)
    if declared is not None and getattr(declared, "unit", None):
        return declared.unit
    return "1"


def read_fmu_info(path: str | Path, key: str = "") -> FmuInfo:
    """Read and summarise an FMU's model description.

    Parameters
    ----------
    path : str or Path
        The ``.fmu`` file.
    key : str
        Key path to name in a :class:`ScenarioError` (e.g. ``fmu[1].path``).

    Raises
    ------
    ScenarioError
        The file is missing, is not a zip archive, or has no valid FMI 2.0
        co-simulation model description.
    """
    from fmpy import read_model_description

    path = Path(path)
    if not path.is_file():
        raise ScenarioError([_problem(key, f"FMU file not found: {path}")])
    if not zipfile.is_zipfile(path):
        raise ScenarioError([_problem(key, f"not an FMU (not a zip archive): {path}")])
    try:
        md = read_model_description(str(path), validate=False)
    except Exception as exc:  # fmpy raises bare Exception, KeyError, XML errors ...
        raise ScenarioError([_problem(key, f"cannot read the model description of {path}: {exc}")]) from exc
    if md.fmiVersion != "2.0":
        raise ScenarioError([_problem(key, f"{path} is an FMI {md.fmiVersion} FMU; only FMI 2.0 is supported")])
    cs = md.coSimulation
    if cs is None:
        raise ScenarioError([_problem(key, f"{path} does not support co-simulation")])
    _check_binary(path, cs.modelIdentifier, key)
    deps: dict[str, tuple[str, ...] | None] = {}
    for unknown in md.outputs:
        deps[unknown.variable.name] = (None if unknown.dependencies is None
                                       else tuple(v.name for v in unknown.dependencies))
    variables = {}
    for v in md.modelVariables:
        variables[v.name] = VariableInfo(
            name=v.name, value_reference=int(v.valueReference), type=v.type,
            causality=v.causality, variability=v.variability, unit=_unit_of(v),
            start=v.start, description=v.description or "", depends_on=deps.get(v.name),
        )
    de = md.defaultExperiment
    return FmuInfo(
        path=path, model_name=md.modelName, model_identifier=cs.modelIdentifier,
        fmi_version=md.fmiVersion, guid=md.guid, generation_tool=md.generationTool or "",
        description=md.description or "", variables=variables,
        can_get_and_set_state=bool(cs.canGetAndSetFMUstate),
        can_interpolate_inputs=bool(cs.canInterpolateInputs),
        max_output_derivative_order=int(cs.maxOutputDerivativeOrder or 0),
        can_handle_variable_step=bool(cs.canHandleVariableCommunicationStepSize),
        default_step=float(de.stepSize) if de is not None and de.stepSize is not None else None,
        default_stop=float(de.stopTime) if de is not None and de.stopTime is not None else None,
    )


def _check_binary(path: Path, model_identifier: str, key: str) -> None:
    """The FMU must carry a shared library for this platform (checked before running)."""
    from fmpy import platform, sharedLibraryExtension

    wanted = f"binaries/{platform}/{model_identifier}{sharedLibraryExtension}"
    with zipfile.ZipFile(path) as z:
        names = z.namelist()
    if wanted not in names:
        have = sorted({n.split("/")[1] for n in names if n.startswith("binaries/") and n.count("/") >= 2})
        raise ScenarioError([_problem(key, f"{path} has no binary for this platform ({wanted} is missing; "
                                           f"it has binaries for {have or 'no platform'})")])


def _problem(key: str, message: str) -> Problem:
    return Problem(key, message)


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
        self._load()

    # -- the chokepoint --------------------------------------------------------
    def _call(self, function: str, method: str, *args: Any) -> Any:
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
        self._call("fmi2DoStep", "doStep", current_time, step_size, True)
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
