"""Scenario files (TOML) validated into frozen dataclasses.

Two kinds of file (``docs/scenarios.md`` documents every key):

* a **domain scenario** with ``[bridge]`` and ``[vehicle]`` tables (validated by
  :func:`bridge_fmu.spec.parse_bridge` and :func:`vehicle_fmu.spec.parse_vehicle`),
  which :func:`to_system` turns into built, cached FMUs and the connections of
  INTERFACE.md;
* a **system file** with ``[[fmu]]`` and ``[[connection]]`` tables naming any FMU
  files, their start values and connections.

Both share ``[coupling]``, ``[run]`` and ``[outputs]``. Every problem is reported
with its key path in one :class:`~orchestrator.errors.ScenarioError`, before anything
runs. Never ``eval``, never pickle: the file is data.
"""

from __future__ import annotations

import hashlib
import math
import os
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping, Union

from orchestrator.errors import ProblemCollector, ScenarioError
from orchestrator.master import SCHEMES, IterationOptions
from orchestrator.runner import RunOptions
from orchestrator.system import Connection, FmuInstance, Gradient, Recorded, System

SAMPLES = ("interval", "start")

#: ``sweep``: the defaults of ``vbi sweep`` (validated by orchestrator.sweep_spec; ``vbi run`` ignores it).
TOP_KEYS_DOMAIN = {"name", "bridge", "vehicle", "coupling", "run", "outputs", "reference", "sweep"}
TOP_KEYS_SYSTEM = {"name", "fmu", "connection", "gradient", "coupling", "run", "outputs", "reference"}
COUPLING_KEYS = {"step", "scheme", "extrapolation", "order", "tolerance", "max_iterations", "relaxation",
                 "auto_gradients"}
RUN_KEYS_DOMAIN = {"start_time", "stop_time", "output_interval", "gravity"}
RUN_KEYS_SYSTEM = {"start_time", "stop_time", "output_interval"}
OUTPUT_KEYS = {"variables", "plot"}


@dataclass(frozen=True)
class CouplingSpec:
    """``[coupling]``: exchange step (s), scheme, default extrapolation order, iteration."""

    step: float = 1e-3
    scheme: str = "gauss-seidel"
    extrapolation: int = 1
    order: tuple[str, ...] = ()
    iteration: IterationOptions = field(default_factory=IterationOptions)
    auto_gradients: bool = True


@dataclass(frozen=True)
class RunSpec:
    """``[run]``: times in s, gravity in m/s^2. ``stop_time`` None: derived (domain only)."""

    start_time: float = 0.0
    stop_time: float | None = None
    output_interval: float | None = None
    gravity: float = 9.81


@dataclass(frozen=True)
class OutputSpec:
    """``[outputs]``: variables to record (empty: the defaults) and whether to plot."""

    variables: tuple[str, ...] = ()
    plot: bool = True


@dataclass(frozen=True)
class DomainScenario:
    name: str
    bridge: Any  # bridge_fmu.spec.BridgeSpec
    vehicle: Any  # vehicle_fmu.spec.VehicleSpec
    coupling: CouplingSpec
    run: RunSpec
    outputs: OutputSpec
    source: Path | None = None
    reference: tuple = ()   # ReferenceCheck entries of [[reference]] (orchestrator.reference)


@dataclass(frozen=True)
class SystemScenario:
    name: str
    fmus: tuple[FmuInstance, ...]
    connections: tuple[Connection, ...]
    gradients: tuple[Gradient, ...]
    coupling: CouplingSpec
    run: RunSpec
    outputs: OutputSpec
    source: Path | None = None
    reference: tuple = ()


Scenario = Union[DomainScenario, SystemScenario]


# -- reading ------------------------------------------------------------------------
class _Table:
    """Typed access to one TOML table; every problem goes to the collector."""

    def __init__(self, table: Any, problems: ProblemCollector, key: str, allowed: set[str]):
        self.problems = problems
        self.key = key
        if not isinstance(table, Mapping):
            problems.add(key, f"expected a table, got {table!r}")
            table = {}
        self.table = table
        for k in sorted(set(table) - allowed):
            problems.add(self._k(k), f"unknown key; allowed here: {sorted(allowed)}")

    def _k(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def number(self, name: str, default: float, *, positive: bool = False, nonnegative: bool = False,
               unit: str = "") -> float:
        """A number with a default (returned when the key is absent or wrong)."""
        v = self.optional_number(name, positive=positive, nonnegative=nonnegative, unit=unit)
        return default if v is None else v

    def optional_number(self, name: str, *, positive: bool = False, nonnegative: bool = False,
                        required: bool = False, unit: str = "") -> float | None:
        """A number, or None when absent (a problem when ``required``) or wrong."""
        default = None
        if name not in self.table:
            if required:
                self.problems.add(self._k(name), f"required key missing ({unit or 'a number'})")
            return default
        v = self.table[name]
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.problems.add(self._k(name), f"expected a number{f' in {unit}' if unit else ''}, got {v!r}")
            return default
        if positive and not v > 0:
            self.problems.add(self._k(name), f"must be > 0{f' {unit}' if unit else ''}, got {v!r}")
            return default
        if nonnegative and v < 0:
            self.problems.add(self._k(name), f"must be >= 0{f' {unit}' if unit else ''}, got {v!r}")
            return default
        return float(v)

    def integer(self, name: str, default: int, lo: int, hi: int | None = None) -> int:
        if name not in self.table:
            return default
        v = self.table[name]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
            rng = f"{lo}..{hi}" if hi is not None else f">= {lo}"
            self.problems.add(self._k(name), f"expected an integer {rng}, got {v!r}")
            return default
        return v

    def string(self, name: str, default: str, choices: tuple[str, ...] | None = None) -> str:
        """A string with a default (returned when the key is absent or wrong)."""
        v = self.optional_string(name, choices)
        return default if v is None else v

    def optional_string(self, name: str, choices: tuple[str, ...] | None = None,
                        required: bool = False) -> str | None:
        """A string, or None when absent (a problem when ``required``) or wrong."""
        default = None
        if name not in self.table:
            if required:
                self.problems.add(self._k(name), "required key missing (a string)")
            return default
        v = self.table[name]
        if not isinstance(v, str):
            self.problems.add(self._k(name), f"expected a string, got {v!r}")
            return default
        if choices is not None and v not in choices:
            self.problems.add(self._k(name), f"expected one of {list(choices)}, got {v!r}")
            return default
        return v

    def boolean(self, name: str, default: bool) -> bool:
        v = self.table.get(name, default)
        if not isinstance(v, bool):
            self.problems.add(self._k(name), f"expected true or false, got {v!r}")
            return default
        return v

    def strings(self, name: str) -> tuple[str, ...]:
        v = self.table.get(name, [])
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            self.problems.add(self._k(name), f"expected a list of strings, got {v!r}")
            return ()
        return tuple(v)

    def tables(self, name: str) -> list[Any]:
        v = self.table.get(name, [])
        if not isinstance(v, list):
            self.problems.add(self._k(name), f"expected an array of tables ([[{name}]]), got {v!r}")
            return []
        return v


def load_scenario(path: str | Path) -> Scenario:
    """Read and validate a scenario file.

    Raises
    ------
    ScenarioError
        The file is missing, is not valid TOML, or has any problem; every problem is
        listed with its key path.
    """
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read scenario file {path}: {exc}") from None
    return parse_scenario_text(text, source=path)


def parse_scenario_text(text: str, source: Path | None = None, base_dir: Path | None = None) -> Scenario:
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"not valid TOML: {exc}", source) from None
    if base_dir is None:
        base_dir = source.parent if source is not None else Path.cwd()
    return parse_scenario(table, source=source, base_dir=base_dir)


def parse_scenario(table: Mapping[str, Any], source: Path | None = None, base_dir: Path = Path(".")) -> Scenario:
    """Validate a parsed scenario table (domain scenario or system file)."""
    problems = ProblemCollector(source)
    if "fmu" in table:
        scenario: Scenario | None = _parse_system(table, problems, source, base_dir)
    elif "bridge" in table or "vehicle" in table:
        scenario = _parse_domain(table, problems, source, base_dir)
    else:
        problems.add("", "a scenario needs [bridge] and [vehicle] tables, or [[fmu]] tables (a system file)")
        scenario = None
    problems.raise_if_any()
    assert scenario is not None
    return scenario


def _name(table: Mapping[str, Any], problems: ProblemCollector, source: Path | None) -> str:
    name = table.get("name", source.stem if source is not None else "scenario")
    if not isinstance(name, str):
        problems.add("name", f"expected a string, got {name!r}")
        return "scenario"
    return name


def _parse_common(table, problems, domain: bool) -> tuple[CouplingSpec, RunSpec, OutputSpec]:
    c = _Table(table.get("coupling", {}), problems, "coupling", COUPLING_KEYS)
    step = c.number("step", 1e-3, positive=True, unit="s")
    scheme = c.string("scheme", "gauss-seidel", tuple(SCHEMES))
    extrapolation = c.integer("extrapolation", 1, 0, 2)
    order = c.strings("order")
    iteration = IterationOptions(
        tolerance=c.number("tolerance", 1e-10, positive=True),
        max_iterations=c.integer("max_iterations", 50, 1),
        relaxation=c.number("relaxation", 1.0, positive=True),
    )
    if iteration.relaxation > 2:
        problems.add("coupling.relaxation", f"must be in (0, 2], got {iteration.relaxation!r}")
    coupling = CouplingSpec(step, scheme, extrapolation, order, iteration, c.boolean("auto_gradients", True))
    r = _Table(table.get("run", {}), problems, "run", RUN_KEYS_DOMAIN if domain else RUN_KEYS_SYSTEM)
    run = RunSpec(
        start_time=r.number("start_time", 0.0, unit="s"),
        stop_time=r.optional_number("stop_time", positive=True, required=not domain, unit="s"),
        output_interval=r.optional_number("output_interval", positive=True, unit="s"),
        gravity=r.number("gravity", 9.81, nonnegative=True, unit="m/s^2") if domain else 9.81,
    )
    o = _Table(table.get("outputs", {}), problems, "outputs", OUTPUT_KEYS)
    outputs = OutputSpec(o.strings("variables"), o.boolean("plot", True))
    return coupling, run, outputs


def _parse_domain(table, problems, source, base_dir) -> DomainScenario | None:
    for k in sorted(set(table) - TOP_KEYS_DOMAIN):
        hint = " ([[fmu]] tables make a system file; they cannot be mixed with [bridge])" if k in TOP_KEYS_SYSTEM else ""
        problems.add(k, f"unknown key; allowed at the top of a scenario: {sorted(TOP_KEYS_DOMAIN)}{hint}")
    for k in ("bridge", "vehicle"):
        if k not in table:
            problems.add(k, f"required table [{k}] missing")
    name = _name(table, problems, source)
    coupling, run, outputs = _parse_common(table, problems, domain=True)
    from bridge_fmu.spec import parse_bridge
    from vehicle_fmu.spec import check_contact_paths, parse_vehicle

    bridge = parse_bridge(table["bridge"], problems, "bridge", base_dir) if "bridge" in table else None
    vehicle = (parse_vehicle(table["vehicle"], problems, "vehicle", base_dir, gravity=run.gravity)
               if "vehicle" in table else None)
    if bridge is not None and vehicle is not None:
        check_contact_paths(vehicle, bridge.n_paths, problems)
        if run.stop_time is None and _exit_time(bridge, vehicle) is None:
            problems.add("run.stop_time", "required here: the vehicle never leaves the bridge "
                                          "(or the bridge has no length), so no default stop time exists")
    from orchestrator.reference import parse_reference
    reference = parse_reference(table["reference"], problems) if "reference" in table else ()
    if problems:
        return None
    return DomainScenario(name, bridge, vehicle, coupling, run, outputs, source, reference)


def _exit_time(bridge, vehicle) -> float | None:
    """Time in s at which the last contact leaves the bridge, or None."""
    length = bridge.length
    if length is None:
        return None
    distance = length - (vehicle.start - max(vehicle.contact_offsets, default=0.0))
    v, a = vehicle.speed, vehicle.acceleration
    if distance <= 0:
        return None
    if abs(a) < 1e-15:
        return distance / v if v > 0 else None
    disc = v * v + 2 * a * distance
    if disc < 0:
        return None  # brakes to rest on the bridge
    return (-v + math.sqrt(disc)) / a


def _parse_system(table, problems, source, base_dir) -> SystemScenario | None:
    for k in sorted(set(table) - TOP_KEYS_SYSTEM):
        hint = " (a system file names its FMUs in [[fmu]]; [bridge]/[vehicle] belong to domain scenarios)" \
            if k in TOP_KEYS_DOMAIN else ""
        problems.add(k, f"unknown key; allowed at the top of a system file: {sorted(TOP_KEYS_SYSTEM)}{hint}")
    name = _name(table, problems, source)
    coupling, run, outputs = _parse_common(table, problems, domain=False)
    top = _Table(table, ProblemCollector(), "", set(table))
    fmus = []
    for i, t in enumerate(top.tables("fmu")):
        key = f"fmu[{i + 1}]"
        f = _Table(t, problems, key, {"name", "path", "parameters"})
        inst = f.optional_string("name", required=True)
        path = f.optional_string("path", required=True)
        params = f.table.get("parameters", {})
        if not isinstance(params, Mapping):
            problems.add(f"{key}.parameters", f"expected a table of start values, got {params!r}")
            params = {}
        if inst is not None and path is not None:
            p = Path(os.path.expanduser(path))
            fmus.append(FmuInstance(inst, p if p.is_absolute() else base_dir / p, dict(params), key=key))
    if not fmus:
        problems.add("fmu", "a system file needs at least one [[fmu]] table")
    connections = []
    for j, t in enumerate(top.tables("connection")):
        key = f"connection[{j + 1}]"
        c = _Table(t, problems, key, {"from", "to", "extrapolation", "sample"})
        src, dst = c.optional_string("from", required=True), c.optional_string("to", required=True)
        order = c.integer("extrapolation", -1, 0, 2)
        sample = c.string("sample", "interval", SAMPLES)
        if src is not None and dst is not None:
            connections.append(Connection(src, dst, None if order < 0 else order, sample=sample, key=key))
    gradients = []
    for j, t in enumerate(top.tables("gradient")):
        key = f"gradient[{j + 1}]"
        g = _Table(t, problems, key, {"value", "slope"})
        val, slope = g.optional_string("value", required=True), g.optional_string("slope", required=True)
        if val is not None and slope is not None:
            gradients.append(Gradient(val, slope, key=key))
    from orchestrator.reference import parse_reference
    reference = parse_reference(table["reference"], problems) if "reference" in table else ()
    if problems:
        return None
    return SystemScenario(name, tuple(fmus), tuple(connections), tuple(gradients), coupling, run, outputs, source,
                          reference)


# -- from scenario to system --------------------------------------------------------
def default_cache_dir() -> Path:
    """``$VBI_FMU_CACHE`` or ``./fmus``: where built FMUs are cached by content hash."""
    return Path(os.environ.get("VBI_FMU_CACHE", "fmus"))


def run_options(scenario: Scenario, output_dir: Path | None = None, progress: bool = False) -> RunOptions:
    """The RunOptions of a scenario (stop time derived for domain scenarios if not given)."""
    c, r = scenario.coupling, scenario.run
    stop = r.stop_time
    if stop is None:
        assert isinstance(scenario, DomainScenario)
        t_exit = _exit_time(scenario.bridge, scenario.vehicle)
        assert t_exit is not None
        n = math.ceil(t_exit / c.step - 1e-9)
        stop = r.start_time + n * c.step
    return RunOptions(step=c.step, stop_time=stop, start_time=r.start_time, scheme=c.scheme,
                      extrapolation=c.extrapolation, output_interval=r.output_interval, iteration=c.iteration,
                      output_dir=output_dir, plot=scenario.outputs.plot, progress=progress, name=scenario.name)


def _cached(cache_dir: Path, stem: str, key: str, build) -> Path:
    digest = hashlib.sha256(key.encode("utf-8")).hexdigest()[:20]
    target = cache_dir / f"{stem}-{digest}.fmu"
    if target.is_file():
        return target
    cache_dir.mkdir(parents=True, exist_ok=True)
    part = cache_dir / f".{stem}-{digest}.{os.getpid()}.fmu"
    built = Path(build(part))
    os.replace(built, target)
    return target


def build_domain_fmus(scenario: DomainScenario, cache_dir: Path | None = None) -> tuple[Path, Path]:
    """Build (or reuse from the cache) the bridge and vehicle FMUs; return their paths."""
    from bridge_fmu.build import bridge_build_key, build_bridge_fmu
    from vehicle_fmu.build import build_vehicle_fmu, vehicle_build_key

    cache = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    paths = scenario.vehicle.contact_paths
    bridge = _cached(cache, "bridge", bridge_build_key(scenario.bridge, paths),
                     lambda dest: build_bridge_fmu(scenario.bridge, dest, paths))
    vehicle = _cached(cache, "vehicle", vehicle_build_key(scenario.vehicle),
                      lambda dest: build_vehicle_fmu(scenario.vehicle, dest))
    return bridge, vehicle


#: Domain connections (INTERFACE.md): vehicle -> bridge, bridge -> vehicle, per contact.
#: Kinematics are sampled at t_n: the bridge predicts s + v h and the vehicle
#: uz + duz tau + dduz tau^2 / 2 themselves; Fz follows the coupling's extrapolation
#: and passes its slope on as dFz.
VEHICLE_TO_BRIDGE = (("s", "start"), ("v", "start"), ("Fz", "interval"))
BRIDGE_TO_VEHICLE = (("uz", "start"), ("duz", "start"), ("dduz", "start"))


def to_system(scenario: Scenario, cache_dir: Path | None = None) -> System:
    """The System of a scenario; a domain scenario's FMUs are built or taken from the cache."""
    if isinstance(scenario, SystemScenario):
        record = tuple(Recorded(v, v) for v in scenario.outputs.variables)
        return System(scenario.fmus, scenario.connections, scenario.gradients, record,
                      scenario.coupling.order, scenario.coupling.auto_gradients)
    from vehicle_fmu.build import vehicle_parameters

    bridge_fmu, vehicle_fmu = build_domain_fmus(scenario, cache_dir)
    n = scenario.vehicle.n_contacts
    conns = []
    for k in range(1, n + 1):
        for q, sample in VEHICLE_TO_BRIDGE:
            conns.append(Connection(f"vehicle.contact[{k}].{q}", f"bridge.contact[{k}].{q}", sample=sample))
        for q, sample in BRIDGE_TO_VEHICLE:
            conns.append(Connection(f"bridge.contact[{k}].{q}", f"vehicle.contact[{k}].{q}", sample=sample))
    gradients = tuple(Gradient(f"bridge.contact[{k}].Fz", f"bridge.contact[{k}].dFz") for k in range(1, n + 1))
    instances = (FmuInstance("vehicle", vehicle_fmu, vehicle_parameters(scenario.vehicle)),
                 FmuInstance("bridge", bridge_fmu))
    record = _domain_record(scenario, n)
    order = scenario.coupling.order or ("vehicle", "bridge")
    return System(instances, tuple(conns), gradients, record, gauss_seidel_order=order, auto_gradients=False)


def _domain_record(scenario: DomainScenario, n: int) -> tuple[Recorded, ...]:
    if scenario.outputs.variables:
        out = []
        for v in scenario.outputs.variables:
            if v.startswith(("bridge.", "vehicle.")):
                out.append(Recorded(v, v))
            elif v.startswith("monitor.") or v.endswith((".uz", ".duz", ".dduz")) and v.startswith("contact["):
                out.append(Recorded(f"bridge.{v}", v))
            else:
                out.append(Recorded(f"vehicle.{v}", v))
        return tuple(out)
    rec = []
    for m in scenario.bridge.monitors:
        for q in ("uz", "az"):
            rec.append(Recorded(f"bridge.monitor.{m.name}.{q}", f"monitor.{m.name}.{q}"))
        if scenario.bridge.type == "beam":
            rec.append(Recorded(f"bridge.monitor.{m.name}.My", f"monitor.{m.name}.My"))
    for k in range(1, n + 1):
        rec.append(Recorded(f"vehicle.contact[{k}].s", f"contact[{k}].s"))
        rec.append(Recorded(f"vehicle.contact[{k}].Fz", f"contact[{k}].Fz"))
        rec.append(Recorded(f"bridge.contact[{k}].uz", f"contact[{k}].uz"))
    return tuple(rec)
