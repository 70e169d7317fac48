"""The ``vbi`` command line.

    vbi run FILE [--out DIR]          run a scenario or system file
    vbi run --default [--out DIR]     run the built-in default scenario (R2 sprung mass)
    vbi build FILE                    build a scenario's FMUs into the cache
    vbi build bridge FILE -o DIR      build the bridge FMU of a scenario into DIR
    vbi build vehicle FILE -o DIR     build the vehicle FMU of a scenario into DIR
    vbi validate FILE                 check a file, run nothing
    vbi inspect FMU                   variables, causality, units, capabilities
    vbi modes FILE                    the bridge's natural frequencies and modal masses
    vbi export-ssp FILE -o OUT.ssp    an SSP 1.0 package of a scenario (FMUs, connections, parameters)
    vbi run OUT.ssp [--out DIR]       run an SSP package with our master
    vbi sweep FILE --vary KEY=VALUES  speed sweeps and parameter studies (docs/sweeps.md)

Exit codes: 0 success, 1 the simulation failed, 2 bad scenario or arguments. Errors
are printed as one message, never as a traceback.
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Sequence

from orchestrator import __version__
from orchestrator.errors import ScenarioError, SimulationError

EXIT_OK, EXIT_FAILED, EXIT_BAD_INPUT = 0, 1, 2


class _Parser(argparse.ArgumentParser):
    """argparse, but bad arguments raise instead of exiting, so main() owns the exit code."""

    def error(self, message: str):  # type: ignore[override]
        raise _UsageError(f"{self.prog}: {message}\n{self.format_usage().strip()}")


class _UsageError(Exception):
    pass


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="vbi", description="vbi-cosim: FMI 2.0 co-simulation of vehicle-bridge interaction.",
                epilog="Exit codes: 0 ok, 1 simulation failed, 2 bad scenario or arguments. "
                       "See docs/scenarios.md for the file format.")
    p.add_argument("--version", action="version", version=f"vbi-cosim {__version__}")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)

    r = sub.add_parser("run", help="run a scenario or system file",
                       description="Run a scenario (or system file) and write results.csv, summary.json "
                                   "and plot.png into the output folder.")
    r.add_argument("file", nargs="?", type=Path, help="scenario or system file (TOML)")
    r.add_argument("--default", action="store_true",
                   help="run the built-in default scenario (REFERENCES.md R2, smooth sprung mass)")
    r.add_argument("--out", "-o", type=Path, default=None,
                   help="output folder (default: results/<file name without .toml>)")
    r.add_argument("--cache", type=Path, default=None,
                   help="FMU cache folder (default: $VBI_FMU_CACHE or ./fmus)")
    r.add_argument("--no-plot", action="store_true", help="do not write plot.png")
    r.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no summary")

    b = sub.add_parser("build", help="build a scenario's FMUs",
                       usage="vbi build [-h] [bridge|vehicle] FILE [-o DIR] [--cache DIR]",
                       description="vbi build FILE: build the bridge and vehicle FMUs of a scenario into "
                                   "the cache. vbi build bridge FILE -o DIR / vbi build vehicle FILE -o DIR: "
                                   "build one of them into DIR.")
    b.add_argument("what", nargs="+", metavar="ARG", help="FILE, or bridge FILE, or vehicle FILE")
    b.add_argument("-o", "--out", type=Path, default=None, help="output folder (bridge/vehicle)")
    b.add_argument("--cache", type=Path, default=None, help="FMU cache folder (default: $VBI_FMU_CACHE or ./fmus)")

    v = sub.add_parser("validate", help="check a scenario or system file without running it",
                       description="Check a file: every problem is listed with its key path. "
                                   "A system file's FMUs and connections are checked too.")
    v.add_argument("file", type=Path)

    i = sub.add_parser("inspect", help="show an FMU's variables and capabilities",
                       description="List an FMU's variables (causality, type, unit, start) and capabilities.")
    i.add_argument("fmu", type=Path)

    m = sub.add_parser("modes", help="natural frequencies of a scenario's bridge",
                       description="Compute and print the bridge's kept modes (frequency, modal mass).")
    m.add_argument("file", type=Path)

    e = sub.add_parser("export-ssp", help="write an SSP 1.0 package of a scenario",
                       description="Build (or take from the cache) a scenario's FMUs and write an SSP 1.0 "
                                   "package: SystemStructure.ssd with the FMUs, connections and parameter "
                                   "values. Run it with `vbi run OUT.ssp` or any SSP importer.")
    e.add_argument("file", type=Path, help="scenario or system file (TOML)")
    e.add_argument("-o", "--out", type=Path, required=True, help="the .ssp file to write")
    e.add_argument("--cache", type=Path, default=None, help="FMU cache folder (default: $VBI_FMU_CACHE or ./fmus)")

    w = sub.add_parser("sweep", help="run a scenario over a grid of parameter values",
                       description="Run the cartesian product of the variations (--vary, and the scenario's "
                                   "[sweep.vary] table) and write sweep.csv (one row per run), "
                                   "sweep_summary.json and envelope.png into the output folder. "
                                   "See docs/sweeps.md.")
    w.add_argument("file", type=Path, help="domain scenario (TOML)")
    w.add_argument("--vary", action="append", default=[], metavar="KEY=VALUES",
                   help="e.g. vehicle.speed=40:120:1, vehicle.speed=200:360:10kmh, vehicle.train=A1..A10, "
                        "vehicle.irregularity.seed=1:50 (repeat for more keys)")
    w.add_argument("--out", "-o", type=Path, default=None,
                   help="output folder (default: results/<file name without .toml>-sweep)")
    w.add_argument("-j", "--jobs", type=int, default=None, help="local worker processes (default: CPU count)")
    w.add_argument("--scheduler", default=None, metavar="ADDRESS", help="run on this Dask scheduler")
    w.add_argument("--dask-local", type=int, default=None, metavar="N", help="run on a Dask LocalCluster of N workers")
    w.add_argument("--timeout", type=float, default=10.0, help="seconds to wait for a Dask scheduler (default 10)")
    w.add_argument("--resume", action="store_true", help="continue the sweep in the output folder")
    w.add_argument("--keep-runs", action="store_true", help="keep each run's results.csv and summary.json")
    w.add_argument("--cache", type=Path, default=None, help="FMU cache folder (default: $VBI_FMU_CACHE or ./fmus)")
    w.add_argument("--no-plot", action="store_true", help="do not write the plots")
    w.add_argument("--quiet", "-q", action="store_true", help="no progress bar, no summary")
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``vbi``; returns the exit code."""
    console = argv is None
    try:
        args = _parser().parse_args(argv)
    except _UsageError as exc:
        print(exc, file=sys.stderr)
        return EXIT_BAD_INPUT
    except SystemExit as exc:  # --help, --version
        return int(exc.code or 0)
    if args.command is None:
        _parser().print_help()
        return EXIT_BAD_INPUT
    try:
        code = COMMANDS[args.command](args)
    except ScenarioError as exc:
        print(f"error: {exc}", file=sys.stderr)
        code = EXIT_BAD_INPUT
    except SimulationError as exc:
        print(f"simulation failed: {exc}", file=sys.stderr)
        if exc.results_path:
            print(f"results up to that point are in {exc.results_path}", file=sys.stderr)
        code = EXIT_FAILED
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        code = EXIT_FAILED
    except Exception as exc:  # noqa: BLE001 - the CLI promises no tracebacks
        print(f"internal error (please report): {type(exc).__name__}: {exc}", file=sys.stderr)
        code = EXIT_FAILED
    if console:
        # pythonfmu FMUs loaded in this process may crash the interpreter's teardown;
        # everything is written, so leave without it.
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)
    return code


def _load(args_file: Path | None, default: bool = False):
    from orchestrator.builtin import DEFAULT
    from orchestrator.scenario import load_scenario, parse_scenario_text

    if default:
        if args_file is not None:
            raise ScenarioError("give either FILE or --default, not both")
        return parse_scenario_text(DEFAULT, source=None, base_dir=Path.cwd()), "default"
    if args_file is None:
        raise ScenarioError("no scenario file given (vbi run FILE, or vbi run --default)")
    return load_scenario(args_file), args_file.stem


def cmd_run(args) -> int:
    from orchestrator.runner import Orchestrator
    from orchestrator.scenario import run_options, to_system

    if args.file is not None and args.file.suffix.lower() == ".ssp" and not args.default:
        return _run_ssp(args)
    scenario, stem = _load(args.file, args.default)
    out = args.out if args.out is not None else Path("results") / stem
    opts = run_options(scenario, output_dir=out, progress=not args.quiet)
    if args.no_plot:
        import dataclasses

        opts = dataclasses.replace(opts, plot=False)
    system = to_system(scenario, args.cache)
    result = Orchestrator(system, opts, source=scenario.source).run()
    if not args.quiet:
        print(f"{scenario.name}: {result.steps} steps of {opts.step:g} s ({opts.scheme}) "
              f"in {result.wall_time_s:.2f} s")
        for name, m in result.summary()["monitors"].items():
            if m.get("uz_min") is not None:
                print(f"  monitor {name}: uz min {m['uz_min'] * 1e3:.5g} mm at {m['uz_min_time']:.4g} s, "
                      f"max {m['uz_max'] * 1e3:.5g} mm" +
                      (f", |az| max {m['az_absmax']:.4g} m/s2" if m.get("az_absmax") is not None else ""))
        if result.iterations is not None:
            print(f"  iterations per step: mean {result.iterations.mean():.2f}, max {result.iterations.max()}")
    if scenario.reference:
        from orchestrator.reference import add_to_summary, reference_figures

        figures = reference_figures(scenario.reference, result)
        add_to_summary(out, figures)
        if not args.quiet:
            for f in figures:
                print("  reference: " + f["text"])
    if not args.quiet:
        print(f"results in {out}")
    return EXIT_OK


def _run_ssp(args) -> int:
    import dataclasses

    from orchestrator.runner import Orchestrator
    from orchestrator.ssp import read_ssp

    if not args.file.is_file():
        raise ScenarioError(f"file not found: {args.file}")
    system, opts = read_ssp(args.file)
    out = args.out if args.out is not None else Path("results") / args.file.stem
    opts = dataclasses.replace(opts, output_dir=out, plot=not args.no_plot, progress=not args.quiet)
    result = Orchestrator(system, opts, source=args.file).run()
    if not args.quiet:
        print(f"{args.file}: {result.steps} steps of {opts.step:g} s ({opts.scheme}) in {result.wall_time_s:.2f} s")
        print(f"results in {out}")
    return EXIT_OK


def cmd_export_ssp(args) -> int:
    from orchestrator.ssp import export_ssp

    print(export_ssp(args.file, args.out, args.cache))
    return EXIT_OK


def cmd_build(args) -> int:
    from orchestrator.scenario import DomainScenario, build_domain_fmus, load_scenario

    what = list(args.what)
    kind = what.pop(0) if what and what[0] in ("bridge", "vehicle") else None
    if len(what) != 1:
        raise ScenarioError("usage: vbi build FILE | vbi build bridge FILE -o DIR | vbi build vehicle FILE -o DIR")
    path = Path(what[0])
    if kind is not None:
        return _build_one(kind, path, args.out)
    scenario = load_scenario(path)
    if not isinstance(scenario, DomainScenario):
        raise ScenarioError(f"{path} is a system file; its FMUs are already built")
    bridge, vehicle = build_domain_fmus(scenario, args.cache)
    print(f"bridge FMU:  {bridge}\nvehicle FMU: {vehicle}")
    return EXIT_OK


def _read_toml(path: Path) -> dict:
    import tomllib

    try:
        return tomllib.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ScenarioError(f"file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read {path}: {exc}") from None
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"not valid TOML: {exc}", path) from None


def _bridge_spec(path: Path, table: dict):
    from bridge_fmu.spec import parse_bridge

    from orchestrator.errors import ProblemCollector

    problems = ProblemCollector(path)
    if "bridge" not in table:
        problems.add("bridge", "required table [bridge] missing")
        problems.raise_if_any()
    spec = parse_bridge(table["bridge"], problems, "bridge", path.parent)
    problems.raise_if_any()
    return spec


def _build_one(kind: str, path: Path, out: Path | None) -> int:
    if out is None:
        raise ScenarioError(f"vbi build {kind} FILE -o DIR: the output folder -o is required")
    table = _read_toml(path)
    if kind == "bridge":
        from bridge_fmu.build import build_bridge_fmu

        spec = _bridge_spec(path, table)
        contact_paths = spec.contact_paths
        if "vehicle" in table:
            from orchestrator.scenario import DomainScenario, load_scenario

            scenario = load_scenario(path)
            if isinstance(scenario, DomainScenario):
                contact_paths = scenario.vehicle.contact_paths
        out.mkdir(parents=True, exist_ok=True)
        fmu = build_bridge_fmu(spec, out, contact_paths)
    else:
        from vehicle_fmu.build import build_vehicle_fmu
        from vehicle_fmu.spec import parse_vehicle

        from orchestrator.errors import ProblemCollector

        problems = ProblemCollector(path)
        if "vehicle" not in table:
            problems.add("vehicle", "required table [vehicle] missing")
            problems.raise_if_any()
        gravity = table.get("run", {}).get("gravity", 9.81) if isinstance(table.get("run"), dict) else 9.81
        spec = parse_vehicle(table["vehicle"], problems, "vehicle", path.parent, gravity=gravity)
        problems.raise_if_any()
        assert spec is not None
        out.mkdir(parents=True, exist_ok=True)
        fmu = build_vehicle_fmu(spec, out)
    print(fmu)
    return EXIT_OK


def cmd_validate(args) -> int:
    from orchestrator.scenario import DomainScenario, load_scenario, run_options
    from orchestrator.system import System, assemble

    scenario = load_scenario(args.file)
    if scenario.source is not None and Path(scenario.source).is_file():
        from orchestrator.sweep_spec import parse_sweep_table

        parse_sweep_table(_read_toml(Path(scenario.source)).get("sweep"), scenario.source)
    opts = run_options(scenario)
    problems = opts.problems()
    problems.source = scenario.source
    problems.raise_if_any()
    if isinstance(scenario, DomainScenario):
        print(f"{args.file}: OK - {scenario.name}: bridge {scenario.bridge.type}, vehicle {scenario.vehicle.type} "
              f"({scenario.vehicle.n_contacts} contact(s)), {opts.scheme}, h = {opts.step:g} s, "
              f"{opts.n_steps} steps to {opts.stop_time:g} s")
    else:
        from orchestrator.scenario import to_system

        system: System = to_system(scenario)
        assembly = assemble(system, opts.extrapolation, scenario.source)
        print(f"{args.file}: OK - {scenario.name}: {len(assembly.infos)} FMU(s), "
              f"{len(assembly.connections)} connection(s), {opts.scheme}, h = {opts.step:g} s, "
              f"{opts.n_steps} steps to {opts.stop_time:g} s")
    return EXIT_OK


def cmd_inspect(args) -> int:
    from orchestrator.fmi import read_fmu_info

    info = read_fmu_info(args.fmu)
    print(f"{info.path}\n  model: {info.model_name} ({info.model_identifier}), FMI {info.fmi_version}, "
          f"co-simulation\n  generated by: {info.generation_tool or '-'}")
    if info.description:
        print(f"  description: {info.description}")
    caps = {"canGetAndSetFMUstate": info.can_get_and_set_state, "canInterpolateInputs": info.can_interpolate_inputs,
            "canHandleVariableCommunicationStepSize": info.can_handle_variable_step,
            "maxOutputDerivativeOrder": info.max_output_derivative_order}
    print("  capabilities: " + ", ".join(f"{k}={v}" for k, v in caps.items()))
    if info.default_step is not None or info.default_stop is not None:
        print(f"  default experiment: step {info.default_step} s, stop {info.default_stop} s")
    rows = [("name", "causality", "variability", "type", "unit", "start", "depends on")]
    order = {"parameter": 0, "input": 1, "output": 2}
    for v in sorted(info.variables.values(), key=lambda v: (order.get(v.causality, 3), v.value_reference)):
        deps = "-" if v.causality != "output" else ("all inputs" if v.depends_on is None else
                                                     (" ".join(v.depends_on) or "none"))
        rows.append((v.name, v.causality, v.variability, v.type, v.unit,
                     "" if v.start is None else str(v.start), deps))
    widths = [max(len(r[k]) for r in rows) for k in range(len(rows[0]))]
    print(f"  variables ({len(info.variables)}):")
    for r in rows:
        print("    " + "  ".join(c.ljust(w) for c, w in zip(r, widths)).rstrip())
    return EXIT_OK


def cmd_modes(args) -> int:
    from bridge_fmu.modal import modes_table

    spec = _bridge_spec(args.file, _read_toml(args.file))
    print(modes_table(spec))
    return EXIT_OK


def cmd_sweep(args) -> int:
    from orchestrator.sweep import (ExecutorSpec, SweepOptions, build_fmus, load_sweep_source, open_executor,
                                    plan_sweep, prepare_out_dir, run_sweep)
    from orchestrator.sweep_spec import parse_vary

    if args.jobs is not None and args.jobs < 1:
        raise ScenarioError(f"-j: expected at least 1 process, got {args.jobs}")
    if args.jobs is not None and (args.scheduler or args.dask_local):
        raise ScenarioError("-j sets local processes; with --scheduler or --dask-local the Dask workers run the sweep")
    variations = [parse_vary(v) for v in args.vary]
    source = load_sweep_source(args.file)
    plan = plan_sweep(source, variations, args.cache, build=False)     # validate before anything else
    spec = ExecutorSpec(args.jobs, args.scheduler, args.dask_local, args.timeout)
    out = args.out if args.out is not None else Path("results") / f"{args.file.stem}-sweep"
    opts = SweepOptions(out, resume=args.resume, keep_runs=args.keep_runs, plot=not args.no_plot,
                        progress=not args.quiet)
    prepare_out_dir(plan, opts)                                         # another sweep there: stop now
    with open_executor(spec) as executor:                               # a silent scheduler: stop now
        plan = build_fmus(plan)                                         # once per structural variant
        if not args.quiet:
            print(f"{source.path}: {plan.n_runs} runs (" +
                  " x ".join(f"{len(v.values)} {v.key}" for v in plan.variations) +
                  f"), {plan.n_fmu_builds} FMU pair(s), on {spec.label}")
        outcome = run_sweep(plan, opts, executor)
    if not args.quiet:
        if outcome.n_resumed:
            print(f"resumed: {outcome.n_resumed} run(s) already done, {outcome.n_ran} run now")
        for p in outcome.peaks:
            curve = ", ".join(f"{k} = {v}" for k, v in p["curve"].items()) or "all runs"
            print(f"  {curve}: peak {p['quantity']} {p['value']:.4g} at {p['speed']:g} m/s "
                  f"({p['speed'] * 3.6:.4g} km/h; parabola {p['speed_refined']:.5g} m/s)")
        print(f"{outcome.n_ran} run(s) in {outcome.wall_time_s:.1f} s"
              + (f" ({60 * outcome.n_ran / outcome.wall_time_s:.1f} runs/min)" if outcome.wall_time_s > 0 else ""))
    for e in outcome.errors[:5]:
        print(f"error: {e}", file=sys.stderr)
    if len(outcome.errors) > 5:
        print(f"... and {len(outcome.errors) - 5} more worker failures", file=sys.stderr)
    if outcome.failed:
        print(f"{len(outcome.failed)} run(s) failed (see the error column of sweep.csv): {list(outcome.failed)[:20]}",
              file=sys.stderr)
    if outcome.missing:
        print(f"{len(outcome.missing)} of {outcome.n_runs} run(s) missing; `vbi sweep ... --resume` runs them",
              file=sys.stderr)
        return EXIT_FAILED
    if not args.quiet:
        print(f"table in {outcome.table}")
    return EXIT_FAILED if outcome.failed else EXIT_OK


COMMANDS = {"run": cmd_run, "build": cmd_build, "validate": cmd_validate, "inspect": cmd_inspect,
            "modes": cmd_modes, "export-ssp": cmd_export_ssp, "sweep": cmd_sweep}


if __name__ == "__main__":  # python -m orchestrator.cli
    main()
