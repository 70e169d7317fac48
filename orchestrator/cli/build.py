"""``vbi build``: a scenario's FMUs into the cache or a folder, or one of them into a folder.

    vbi build FILE [--cache DIR]          both FMUs into the cache (default $VBI_FMU_CACHE or ./fmus)
    vbi build FILE -o DIR [--cache C]     both FMUs into DIR (through the cache C when given)
    vbi build bridge FILE -o DIR [--cache C]
    vbi build vehicle FILE -o DIR [--cache C]

``--backend native|python`` (default: the file's ``[run] backend``, else native) chooses
compiled C FMUs or pythonfmu FMUs.

In a folder the FMUs are named by their model identifier (``VbiBridge.fmu``,
``VbiVehicle.fmu``); every written path is printed.
"""

from __future__ import annotations

import shutil
from collections.abc import Callable
from pathlib import Path

from orchestrator.cli.common import EXIT_OK, bridge_spec, read_toml
from vbi_common.errors import ProblemCollector, ScenarioError

USAGE = "usage: vbi build FILE [-o DIR] | vbi build bridge FILE -o DIR | vbi build vehicle FILE -o DIR"


def cmd_build(args) -> int:
    from orchestrator.scenarios.model import DomainScenario
    from orchestrator.scenarios.parse import load_scenario
    from orchestrator.scenarios.systems import build_domain_fmus, default_cache_dir

    what = list(args.what)
    kind = what.pop(0) if what and what[0] in ("bridge", "vehicle") else None
    if len(what) != 1:
        raise ScenarioError(USAGE)
    path = Path(what[0])
    if kind is not None:
        if args.out is None:
            raise ScenarioError(f"vbi build {kind} FILE -o DIR: the output folder -o is required")
        fmu = _build_one(kind, path, args.out, args.cache, args.backend)
        print(f"{kind} FMU: {fmu}")
        return EXIT_OK
    from orchestrator.cli.run import with_backend

    scenario = with_backend(load_scenario(path), args.backend)
    if not isinstance(scenario, DomainScenario):
        raise ScenarioError(f"{path} is a system file; its FMUs are already built")
    if args.out is None:
        bridge, vehicle = build_domain_fmus(scenario, args.cache)
        where = f" (cache {args.cache if args.cache is not None else default_cache_dir()})"
    else:
        bridge = _deliver("bridge", *_bridge_build(scenario.bridge, scenario.vehicle.contact_paths,
                                                   scenario.run.backend), args.out, args.cache)
        vehicle = _deliver("vehicle", *_vehicle_build(scenario.vehicle, scenario.run.backend), args.out, args.cache)
        where = ""
    print(f"bridge FMU:  {bridge}\nvehicle FMU: {vehicle}{where}")
    return EXIT_OK


def _bridge_build(spec, contact_paths, backend: str = "native") -> tuple[str, Callable[[Path], Path]]:
    from bridge_fmu.build_key import bridge_build_key

    return (bridge_build_key(spec, contact_paths, backend),
            lambda dest: _build_bridge_fmu(spec, dest, contact_paths, backend))


def _vehicle_build(spec, backend: str = "native") -> tuple[str, Callable[[Path], Path]]:
    from vehicle_fmu.build import build_vehicle_fmu, vehicle_build_key

    return vehicle_build_key(spec, backend), lambda dest: build_vehicle_fmu(spec, dest, backend)


def _deliver(stem: str, key: str, build: Callable[[Path], Path], out: Path, cache: Path | None) -> Path:
    """Build into ``out`` directly, or take the FMU from (or build it into) ``cache`` and copy it to ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    if cache is None:
        return Path(build(out))
    from orchestrator.cosim.fmi.fmu_info import read_fmu_info
    from orchestrator.scenarios.systems import cached_fmu

    cached = cached_fmu(Path(cache), stem, key, build)
    target = out / f"{read_fmu_info(cached).model_identifier}.fmu"
    shutil.copyfile(cached, target)
    return target


def _build_one(kind: str, path: Path, out: Path, cache: Path | None, backend: str | None = None) -> Path:
    table = read_toml(path)
    if backend is None:
        run = table.get("run", {})
        backend = run.get("backend", "native") if isinstance(run, dict) else "native"
    if kind == "bridge":
        spec = bridge_spec(path, table)
        contact_paths = spec.contact_paths
        if "vehicle" in table:
            from orchestrator.scenarios.model import DomainScenario
            from orchestrator.scenarios.parse import load_scenario

            scenario = load_scenario(path)
            if isinstance(scenario, DomainScenario):
                contact_paths = scenario.vehicle.contact_paths
        return _deliver("bridge", *_bridge_build(spec, contact_paths, backend), out, cache)
    from vehicle_fmu.spec.vehicle import parse_vehicle

    problems = ProblemCollector(path)
    if "vehicle" not in table:
        problems.add("vehicle", "required table [vehicle] missing")
        problems.raise_if_any()
    gravity = table.get("run", {}).get("gravity", 9.81) if isinstance(table.get("run"), dict) else 9.81
    spec = parse_vehicle(table["vehicle"], problems, "vehicle", path.parent, gravity=gravity)
    problems.raise_if_any()
    assert spec is not None
    return _deliver("vehicle", *_vehicle_build(spec, backend), out, cache)


def _build_bridge_fmu(*args):
    # the FE assembly and the reduction (scipy) are imported only when the FMU is not cached
    from bridge_fmu.build import build_bridge_fmu

    return build_bridge_fmu(*args)
