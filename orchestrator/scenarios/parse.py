"""Scenario files (TOML) validated into frozen dataclasses.

Two kinds of file (``docs/scenarios.md`` documents every key):

* a **domain scenario** with ``[bridge]`` and ``[vehicle]`` tables (validated by
  :func:`bridge_fmu.spec.parse_bridge` and :func:`vehicle_fmu.spec.parse_vehicle`),
  which :func:`orchestrator.scenarios.systems.to_system` turns into built, cached FMUs and the connections of
  INTERFACE.md;
* a **system file** with ``[[fmu]]`` and ``[[connection]]`` tables naming any FMU
  files, their start values and connections.

Both share ``[coupling]``, ``[run]`` and ``[outputs]``. Every problem is reported
with its key path in one :class:`~vbi_common.errors.ScenarioError`, before anything
runs. Never ``eval``, never pickle: the file is data.
"""

from __future__ import annotations

import os
import tomllib
from pathlib import Path
from typing import Any, Mapping

from orchestrator.cosim.energy import ENERGY_LIMIT, ENERGY_WARMUP_TIME, EnergyCheck
from orchestrator.cosim.master import IterationOptions
from orchestrator.cosim.schemes import SCHEMES
from orchestrator.cosim.system import Connection, FmuInstance, Gradient
from orchestrator.scenarios.model import (CONTACT_COUPLINGS, COUPLING_KEYS, OUTPUT_KEYS, RUN_KEYS_DOMAIN,
                                          RUN_KEYS_SYSTEM, SAMPLES, TOP_KEYS_DOMAIN, TOP_KEYS_SYSTEM, AdaptiveStep,
                                          CouplingSpec, DomainScenario, OutputSpec, RunSpec, Scenario,
                                          SystemScenario)
from orchestrator.scenarios.table import Table
from vbi_common.errors import ProblemCollector, ScenarioError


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
    c = Table(table.get("coupling", {}), problems, "coupling", COUPLING_KEYS)
    adaptive = _adaptive(c, problems)
    if isinstance(c.table.get("step"), str) and c.table["step"] != "auto":
        problems.add("coupling.step", f'expected a number in s or "auto", got {c.table["step"]!r}')
        step = 1e-3
    else:
        step = adaptive.max_step if adaptive is not None else c.number("step", 1e-3, positive=True, unit="s")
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
    if "energy_warmup" in c.table:
        problems.add("coupling.energy_warmup", f"{c.table['energy_warmup']!r}: the warm-up in exchange steps is "
                                               "gone (a coarse step outran it); expected energy_warmup_time, the "
                                               "time in s a contact is loaded before its residual is checked "
                                               f"(default {ENERGY_WARMUP_TIME:g} s; docs/coupling.md)")
    energy = EnergyCheck(limit=c.number("energy_limit", ENERGY_LIMIT, nonnegative=True),
                         warmup_time=c.number("energy_warmup_time", ENERGY_WARMUP_TIME, nonnegative=True, unit="s"),
                         error_limit=c.number("error_limit", 0.0, nonnegative=True))
    coupling = CouplingSpec(step, scheme, extrapolation, order, iteration, c.boolean("auto_gradients", True), energy,
                            adaptive, c.string("contacts", "auto", CONTACT_COUPLINGS))
    r = Table(table.get("run", {}), problems, "run", RUN_KEYS_DOMAIN if domain else RUN_KEYS_SYSTEM)
    run = RunSpec(
        start_time=r.number("start_time", 0.0, unit="s"),
        stop_time=r.optional_number("stop_time", positive=True, required=not domain, unit="s"),
        output_interval=r.optional_number("output_interval", positive=True, unit="s"),
        gravity=r.number("gravity", 9.81, nonnegative=True, unit="m/s^2") if domain else 9.81,
        backend=r.string("backend", "native", ("native", "python")) if domain else "native",
    )
    o = Table(table.get("outputs", {}), problems, "outputs", OUTPUT_KEYS)
    outputs = OutputSpec(o.strings("variables"), o.boolean("plot", True))
    if adaptive is not None and run.output_interval is not None and adaptive.min_step > run.output_interval:
        problems.add("coupling.min_step", f"{adaptive.min_step!r} s exceeds run.output_interval = "
                                          f"{run.output_interval!r} s: every interval is cut onto the output times, "
                                          "so the smallest step must not be longer than the output interval")
    return coupling, run, outputs


def _adaptive(c: Table, problems: ProblemCollector) -> AdaptiveStep | None:
    """``step = "auto"`` with ``step_tolerance``, ``min_step``, ``max_step``; None for a fixed step."""
    keys = ("step_tolerance", "min_step", "max_step")
    if c.table.get("step") != "auto":
        for k in keys:
            if k in c.table:
                problems.add(f"coupling.{k}", f"applies only to step = \"auto\" (step is {c.table.get('step', 1e-3)!r})")
        return None
    d = AdaptiveStep()
    a = AdaptiveStep(tolerance=c.number("step_tolerance", d.tolerance, positive=True),
                     min_step=c.number("min_step", d.min_step, positive=True, unit="s"),
                     max_step=c.number("max_step", d.max_step, positive=True, unit="s"))
    if not a.tolerance < 1.0:
        problems.add("coupling.step_tolerance", f"expected a relative error < 1, got {a.tolerance!r}")
    if not a.min_step <= a.max_step:
        problems.add("coupling.min_step", f"must not exceed max_step = {a.max_step!r} s, got {a.min_step!r} s")
    return a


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
        vehicle = resolve_path_names(vehicle, bridge, problems)
        if vehicle is not None and bridge.n_paths is not None:  # an OpenSees model's paths are checked at build
            check_contact_paths(vehicle, bridge.n_paths, problems)
        given = isinstance(table.get("run"), Mapping) and "stop_time" in table["run"]  # a bad one is reported
        if vehicle is not None and run.stop_time is None and not given and exit_time(bridge, vehicle) is None:
            problems.add("run.stop_time", "required here: the vehicle never leaves the bridge "
                                          "(or the bridge has no length), so no default stop time exists")
    from orchestrator.references.checks import parse_reference
    reference = parse_reference(table["reference"], problems) if "reference" in table else ()
    if problems:
        return None
    return DomainScenario(name, bridge, vehicle, coupling, run, outputs, source, reference)


def resolve_path_names(vehicle, bridge, problems: ProblemCollector):
    """The vehicle spec with every contact's path as a 1-based index: path names (``paths =
    ["left", ...]``) resolved against the bridge's (``[[bridge.path]] name``, default
    ``path1``, ``path2``, ...). None after a problem."""
    import dataclasses

    from vehicle_fmu.contact_paths import resolve_paths

    if not any(isinstance(p, str) for p in vehicle.contact_paths):
        return vehicle
    names = tuple(getattr(bridge, "names_of_paths", ()) or
                  tuple(f"path{i + 1}" for i in range(bridge.n_paths or 0)))
    paths = resolve_paths(vehicle.contact_paths, names, problems)
    return None if paths is None else dataclasses.replace(vehicle, contact_paths=paths)


def exit_time(bridge, vehicle) -> float | None:
    """Time in s at which the last contact leaves the bridge, or None."""
    length = bridge.length
    if length is None:
        return None
    distance = length - (vehicle.start - max(vehicle.contact_offsets, default=0.0))
    if distance <= 0:
        return None
    from vehicle_fmu.vehicle_kernels.kinematics import time_to_travel

    return time_to_travel(distance, vehicle.speed, vehicle.acceleration)


def _parse_system(table, problems, source, base_dir) -> SystemScenario | None:
    for k in sorted(set(table) - TOP_KEYS_SYSTEM):
        hint = " (a system file names its FMUs in [[fmu]]; [bridge]/[vehicle] belong to domain scenarios)" \
            if k in TOP_KEYS_DOMAIN else ""
        problems.add(k, f"unknown key; allowed at the top of a system file: {sorted(TOP_KEYS_SYSTEM)}{hint}")
    name = _name(table, problems, source)
    coupling, run, outputs = _parse_common(table, problems, domain=False)
    top = Table(table, ProblemCollector(), "", set(table))
    fmus = []
    for i, t in enumerate(top.tables("fmu")):
        key = f"fmu[{i + 1}]"
        f = Table(t, problems, key, {"name", "path", "parameters"})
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
        c = Table(t, problems, key, {"from", "to", "extrapolation", "sample"})
        src, dst = c.optional_string("from", required=True), c.optional_string("to", required=True)
        order = c.integer("extrapolation", -1, 0, 2)
        sample = c.string("sample", "interval", SAMPLES)
        if src is not None and dst is not None:
            connections.append(Connection(src, dst, None if order < 0 else order, sample=sample, key=key))
    gradients = []
    for j, t in enumerate(top.tables("gradient")):
        key = f"gradient[{j + 1}]"
        g = Table(t, problems, key, {"value", "slope"})
        val, slope = g.optional_string("value", required=True), g.optional_string("slope", required=True)
        if val is not None and slope is not None:
            gradients.append(Gradient(val, slope, key=key))
    from orchestrator.references.checks import parse_reference
    reference = parse_reference(table["reference"], problems) if "reference" in table else ()
    if problems:
        return None
    return SystemScenario(name, tuple(fmus), tuple(connections), tuple(gradients), coupling, run, outputs, source,
                          reference)
