"""Speed sweeps and parameter studies: many runs of one scenario.

    plan = plan_sweep(load_sweep_source(path), variations)   # validated, nothing written
    with open_executor(ExecutorSpec(jobs=2)) as executor:     # or dask_local=2, scheduler=...
        outcome = run_sweep(plan, SweepOptions(out_dir), executor)

The runs are the cartesian product of the variations (:mod:`orchestrator.sweep_spec`).
FMUs are built once per structural variant, in this process, before any run: a speed,
start, acceleration or seed is an FMU parameter, so a speed sweep uses one vehicle
FMU. The runs go to a ``concurrent.futures`` executor, either a local process pool or
a Dask cluster's (``distributed.Client.get_executor``): one code path, no scheduler of
our own.

Output folder::

    DIR/sweep.json          what the sweep is (scenario hash, variations): --resume checks it
    DIR/runs/r000042.json   one record per finished run, written atomically (tmp + rename)
    DIR/runs/r000042/       with --keep-runs: the run's results.csv and summary.json
    DIR/sweep.csv           one row per run (and sweep.parquet with pyarrow), when all are done
    DIR/sweep_summary.json  the peaks per curve; envelope.png (and roughness.png) plots

A killed sweep resumes with ``--resume``: runs with a record are not repeated, the
others run, and the table is assembled from the records in run order, so it is the
same table an uninterrupted sweep writes. A worker returns its row to this process,
which writes it: nothing depends on a worker's exit status (pythonfmu FMUs may crash
an interpreter's teardown; pool workers leave through ``os._exit``).
"""

from __future__ import annotations

import concurrent.futures as cf
import contextlib
import csv
import dataclasses
import hashlib
import io
import itertools
import json
import math
import os
import shutil
import tempfile
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Iterator, Mapping, Sequence

import numpy as np

from orchestrator.errors import Problem, ScenarioError, SimulationError
from orchestrator.sweep_spec import SweepSettings, Variation, apply, merge, parse_sweep_table

MANIFEST = "sweep.json"
RUNS = "runs"
TABLE_CSV = "sweep.csv"
TABLE_PARQUET = "sweep.parquet"
SUMMARY = "sweep_summary.json"
#: Per monitor, the figures of a run's summary that go into the table.
FIGURES = ("az_absmax", "uz_min", "uz_max", "uz_absmax", "My_absmax")


# -- the plan -------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepSource:
    """A scenario file read for a sweep: its table (without ``[sweep]``) and settings."""

    path: Path
    table: Mapping[str, Any]
    text_sha256: str
    settings: SweepSettings


@dataclass(frozen=True)
class RunTask:
    """One run, as sent to a worker (plain data: it pickles to any Dask worker)."""

    index: int
    values: tuple[tuple[str, Any], ...]
    table: Mapping[str, Any]
    source: str
    base_dir: str
    cache_dir: str
    keep_series: bool


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep: the variations, the structural variants and their FMUs."""

    source: SweepSource
    variations: tuple[Variation, ...]
    cache_dir: Path
    structural: tuple[str, ...] = ()    # keys whose values change an FMU
    n_fmu_builds: int = 0

    @property
    def n_runs(self) -> int:
        return math.prod(len(v.values) for v in self.variations)

    def assignments(self) -> Iterator[tuple[int, dict[str, Any]]]:
        keys = [v.key for v in self.variations]
        for i, combo in enumerate(itertools.product(*(v.values for v in self.variations))):
            yield i, dict(zip(keys, combo))

    def task(self, index: int, values: Mapping[str, Any], keep_series: bool) -> RunTask:
        src = self.source
        return RunTask(index, tuple(values.items()), apply(src.table, values), str(src.path),
                       str(src.path.parent), str(self.cache_dir), keep_series)

    def manifest(self) -> dict[str, Any]:
        return {"scenario": str(self.source.path), "scenario_sha256": self.source.text_sha256,
                "variations": [{"key": v.key, "values": list(v.values)} for v in self.variations],
                "runs": self.n_runs}


def load_sweep_source(path: str | Path) -> SweepSource:
    """Read a scenario file for a sweep (its ``[sweep]`` table is taken apart)."""
    import tomllib

    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ScenarioError(f"scenario file not found: {path}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ScenarioError(f"cannot read scenario file {path}: {exc}") from None
    try:
        table = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ScenarioError(f"not valid TOML: {exc}", path) from None
    settings = parse_sweep_table(table.pop("sweep", None), path)
    return SweepSource(path, table, hashlib.sha256(text.encode()).hexdigest(), settings)


def _parse_variant(source: SweepSource, values: Mapping[str, Any], where: str):
    from orchestrator.scenario import DomainScenario, parse_scenario

    try:
        scenario = parse_scenario(apply(source.table, values), source=source.path, base_dir=source.path.parent)
    except ScenarioError as exc:
        shown = ", ".join(f"{k} = {v!r}" for k, v in values.items())
        raise ScenarioError([Problem(p.key, f"{p.message} (with {shown})" if shown else p.message)
                             for p in exc.problems], source.path) from None
    if not isinstance(scenario, DomainScenario):
        raise ScenarioError(f"{source.path} is a system file; vbi sweep runs domain scenarios "
                            f"(with [bridge] and [vehicle])")
    return scenario


def _build_keys(scenario) -> tuple[str, str]:
    from bridge_fmu.build import bridge_build_key
    from vehicle_fmu.build import vehicle_build_key

    return bridge_build_key(scenario.bridge, scenario.vehicle.contact_paths), vehicle_build_key(scenario.vehicle)


def plan_sweep(source: SweepSource, cli_variations: Sequence[Variation], cache_dir: Path | None = None,
               build: bool = True) -> SweepPlan:
    """Validate a sweep and (``build``) build its FMUs into the cache; write nothing else.

    Every value of every variation is applied alone to the scenario and validated, so a
    key that does not exist or a bad value is found before anything runs. A variation
    whose values change no FMU build key is parametric (speed, seed, start); the
    others are structural, and one FMU pair is built per combination of their values.

    Raises
    ------
    ScenarioError
        No variation, a bad key or value, a system file.
    """
    from orchestrator.scenario import default_cache_dir

    variations = merge(source.settings.variations, cli_variations)
    if not variations:
        raise ScenarioError(f"{source.path}: nothing to vary; give --vary KEY=VALUES "
                            f"(e.g. --vary vehicle.speed=40:120:1) or a [sweep.vary] table")
    base = _parse_variant(source, {}, "the scenario")
    base_keys = _build_keys(base)
    structural = []
    problems: list[Problem] = []
    for v in variations:
        keys, bad = set(), []
        for x in v.values:
            try:
                keys.add(_build_keys(_parse_variant(source, {v.key: x}, "varied")))
            except ScenarioError as exc:
                bad.append(exc)
        if bad:
            more = f" (and {len(bad) - 1} more of its values)" if len(bad) > 1 else ""
            problems.extend(Problem(p.key, p.message + more) for p in bad[0].problems)
        elif keys != {base_keys}:
            structural.append(v)
    if problems:
        raise ScenarioError(problems, source.path)
    cache = Path(cache_dir if cache_dir is not None else default_cache_dir()).resolve()
    plan = SweepPlan(source, variations, cache, tuple(v.key for v in structural))
    return build_fmus(plan) if build else plan


def build_fmus(plan: SweepPlan) -> SweepPlan:
    """Build (or find in the cache) one FMU pair per structural variant; the plan with their count."""
    from orchestrator.scenario import build_domain_fmus

    structural = [v for v in plan.variations if v.key in plan.structural]
    seen: set[tuple[str, str]] = set()
    for combo in itertools.product(*(v.values for v in structural)):
        values = dict(zip((v.key for v in structural), combo))
        scenario = _parse_variant(plan.source, values, "structural variant")
        keys = _build_keys(scenario)
        if keys not in seen:
            seen.add(keys)
            build_domain_fmus(scenario, plan.cache_dir)
    return dataclasses.replace(plan, n_fmu_builds=len(seen))


# -- one run (in a worker) ------------------------------------------------------------
def execute_run(task: RunTask) -> dict[str, Any]:
    """Run one variant and return its record (and, when asked, its Result as ``_result``).

    A failed simulation is a record with ``completed`` false and the error; a scenario
    problem of this particular combination too (it is deterministic: rerunning cannot
    help).
    """
    from orchestrator.runner import Orchestrator
    from orchestrator.scenario import parse_scenario, run_options, to_system

    values = dict(task.values)
    record: dict[str, Any] = {"index": task.index, "values": values, "completed": False, "error": None,
                              "steps": 0, "wall_time_s": None, "monitors": {}}
    wall0 = time.perf_counter()
    try:
        scenario = parse_scenario(task.table, source=Path(task.source), base_dir=Path(task.base_dir))
        opts = run_options(scenario)
        system = to_system(scenario, Path(task.cache_dir))
        result = Orchestrator(system, opts, source=task.source).run()
    except ScenarioError as exc:
        record["error"] = f"bad scenario: {exc}"
        result = None
    except SimulationError as exc:
        if exc.message == "interrupted":    # Ctrl-C reached the worker: no record, the run stays to do
            raise RuntimeError(f"run {task.index} interrupted") from None
        record["error"] = str(exc)
        result = getattr(exc, "result", None)
    if result is not None:
        summary = result.summary()
        record["completed"] = bool(summary["completed"])
        record["steps"] = summary["steps"]
        for name, m in summary["monitors"].items():
            entry = {k: m.get(k) for k in ("az_absmax", "uz_min", "uz_max", "My_absmax")}
            if m.get("uz_min") is not None and m.get("uz_max") is not None:
                entry["uz_absmax"] = max(abs(m["uz_min"]), abs(m["uz_max"]))
            record["monitors"][name] = entry
        if task.keep_series:   # plain mappings, so that it pickles back to this process
            record["_result"] = dataclasses.replace(result, series=dict(result.series), extra=dict(result.extra))
    record["wall_time_s"] = time.perf_counter() - wall0
    return record


# -- executors ------------------------------------------------------------------------
@dataclass(frozen=True)
class ExecutorSpec:
    """Where the runs go: ``jobs`` local processes, or Dask (``scheduler`` / ``dask_local``)."""

    jobs: int | None = None
    scheduler: str | None = None
    dask_local: int | None = None
    timeout: float = 10.0     # s to wait for a Dask scheduler

    @property
    def label(self) -> str:
        if self.scheduler:
            return f"Dask scheduler {self.scheduler}"
        if self.dask_local:
            return f"Dask LocalCluster of {self.dask_local} worker(s)"
        return f"{self.jobs or os.cpu_count() or 1} local process(es)"


@contextlib.contextmanager
def open_executor(spec: ExecutorSpec) -> Iterator[cf.Executor]:
    """A ``concurrent.futures.Executor`` for the runs.

    Raises
    ------
    ScenarioError
        Dask asked for but not installed, or the scheduler does not answer.
    """
    if spec.scheduler and spec.dask_local:
        raise ScenarioError("give either --scheduler or --dask-local, not both")
    if spec.scheduler or spec.dask_local:
        with _dask_executor(spec) as ex:
            yield ex
        return
    import multiprocessing

    jobs = spec.jobs or os.cpu_count() or 1
    if jobs < 1:
        raise ScenarioError(f"-j: expected at least 1 process, got {jobs}")
    # forkserver: workers are forked from a clean server process and leave through
    # os._exit, so a pythonfmu teardown crash cannot hit them; nothing of the parent's
    # threads is inherited.
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["orchestrator.sweep"])
    ex = cf.ProcessPoolExecutor(max_workers=jobs, mp_context=ctx, initializer=_ignore_sigint)
    try:
        yield ex
    finally:
        ex.shutdown(wait=True, cancel_futures=True)


def _ignore_sigint() -> None:
    """Pool workers leave Ctrl-C to the main process, which stops the sweep cleanly."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_IGN)


@contextlib.contextmanager
def _dask_executor(spec: ExecutorSpec) -> Iterator[cf.Executor]:
    try:
        import distributed
    except ImportError:
        raise ScenarioError("--scheduler and --dask-local need Dask: pip install 'vbi-cosim[dask]' "
                            "(dask[distributed])") from None
    import logging

    cluster = None
    if spec.scheduler:
        try:
            client = distributed.Client(spec.scheduler, timeout=f"{spec.timeout}s")
        except (OSError, TimeoutError, ValueError) as exc:
            raise ScenarioError(f"--scheduler {spec.scheduler}: no Dask scheduler answered within "
                                f"{spec.timeout:g} s ({type(exc).__name__}: {exc})") from None
    else:
        if spec.dask_local is None or spec.dask_local < 1:
            raise ScenarioError(f"--dask-local: expected at least 1 worker, got {spec.dask_local}")
        cluster = distributed.LocalCluster(n_workers=spec.dask_local, threads_per_worker=1, processes=True,
                                           dashboard_address=None, silence_logs=logging.ERROR)
        client = distributed.Client(cluster)
    try:
        yield client.get_executor(pure=False)
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


# -- running --------------------------------------------------------------------------
@dataclass(frozen=True)
class SweepOptions:
    """Output folder, resume, per-run results, plots and progress bar."""

    out_dir: Path
    resume: bool = False
    keep_runs: bool = False
    plot: bool = True
    progress: bool = True
    in_flight: int = 256     # runs handed to the executor at a time


@dataclass(frozen=True)
class SweepOutcome:
    """What a sweep did: runs in total, already done before, run now, failed, missing."""

    out_dir: Path
    n_runs: int
    n_resumed: int
    n_ran: int
    failed: tuple[int, ...] = ()
    missing: tuple[int, ...] = ()
    errors: tuple[str, ...] = ()
    table: Path | None = None
    plots: tuple[Path, ...] = ()
    peaks: tuple[dict, ...] = field(default_factory=tuple)
    wall_time_s: float = 0.0


def prepare_out_dir(plan: SweepPlan, opts: SweepOptions) -> set[int]:
    """Check the output folder against the plan; return the indices already done.

    Raises
    ------
    ScenarioError
        The folder holds another sweep, or a sweep and --resume was not given.
    """
    out = opts.out_dir
    manifest_path = out / MANIFEST
    manifest = plan.manifest()
    if manifest_path.exists():
        try:
            old = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ScenarioError(f"{manifest_path}: unreadable sweep manifest ({exc})") from None
        if not opts.resume:
            raise ScenarioError(f"{out} already holds a sweep; --resume continues it, or choose another --out")
        if {k: v for k, v in old.items() if k != "scenario"} != {k: v for k, v in manifest.items() if k != "scenario"}:
            raise ScenarioError(f"{out} holds a different sweep (another scenario file, or other variations); "
                                f"--resume continues only the same sweep")
    return set(_done_records(plan, out / RUNS))


def _record_name(index: int) -> str:
    return f"r{index:06d}"


def _done_records(plan: SweepPlan, runs: Path) -> dict[int, dict]:
    expected = {i: v for i, v in plan.assignments()}
    done: dict[int, dict] = {}
    if not runs.is_dir():
        return done
    for p in runs.glob("r*.json"):
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue     # cannot happen with atomic writes; a foreign file is not a run
        i = rec.get("index")
        if isinstance(i, int) and p.stem == _record_name(i) and expected.get(i) == rec.get("values"):
            done[i] = rec
    return done


def _write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _store(record: dict, runs: Path, keep_runs: bool) -> None:
    """Write a run's own results (--keep-runs) and then its record, each atomically."""
    result = record.pop("_result", None)
    name = _record_name(record["index"])
    if keep_runs and result is not None:
        from orchestrator.results import write_results

        final = runs / name
        tmp = Path(tempfile.mkdtemp(dir=runs, prefix=f".{name}."))
        write_results(result, tmp, plot=False)
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    _write_atomic(runs / f"{name}.json", json.dumps(record, indent=1) + "\n")


def run_sweep(plan: SweepPlan, opts: SweepOptions, executor: cf.Executor) -> SweepOutcome:
    """Run the runs not yet done, write each record as it arrives, then the table and plots."""
    t0 = time.perf_counter()
    done = prepare_out_dir(plan, opts)
    out, runs = opts.out_dir, opts.out_dir / RUNS
    runs.mkdir(parents=True, exist_ok=True)
    for stale in runs.glob(".r*"):   # temporary files and folders of a killed sweep
        if stale.is_dir():
            shutil.rmtree(stale, ignore_errors=True)
        else:
            stale.unlink(missing_ok=True)
    if not (out / MANIFEST).exists():
        _write_atomic(out / MANIFEST, json.dumps(plan.manifest(), indent=1) + "\n")
    todo = [(i, v) for i, v in plan.assignments() if i not in done]
    bar = _progress_bar(plan.n_runs, len(done), opts.progress)
    futures: dict[cf.Future, int] = {}
    errors: list[str] = []
    ran = 0

    collected: set[cf.Future] = set()

    def collect(fut: cf.Future) -> None:
        nonlocal ran
        collected.add(fut)
        i = futures[fut]
        try:
            record = fut.result()
        except Exception as exc:  # noqa: BLE001 - a worker that died: the run stays missing
            errors.append(f"run {i}: worker failed ({type(exc).__name__}: {exc})")
            return
        _store(record, runs, opts.keep_runs)
        ran += 1
        if bar is not None:
            bar.update(1)

    # at most opts.in_flight runs handed to the executor at a time: a sweep of 10^5 runs
    # does not hold 10^5 tasks, and Ctrl-C has few started runs to wait for
    pending = iter(todo)
    active: set[cf.Future] = set()
    broken = False

    def top_up() -> None:
        nonlocal broken
        while not broken and len(active) < opts.in_flight:
            item = next(pending, None)
            if item is None:
                return
            try:
                fut = executor.submit(execute_run, plan.task(item[0], item[1], opts.keep_runs))
            except cf.BrokenExecutor as exc:     # e.g. a pool whose worker died: stop submitting
                errors.append(f"run {item[0]} and later: not submitted ({type(exc).__name__}: {exc})")
                broken = True
                return
            futures[fut] = item[0]
            active.add(fut)

    try:
        top_up()
        while active:
            finished, _ = cf.wait(active, return_when=cf.FIRST_COMPLETED)
            for fut in finished:
                active.discard(fut)
                collect(fut)
            top_up()
    except KeyboardInterrupt:
        running = [f for f in active if f not in collected and not f.cancel()]
        import sys

        print(f"\ninterrupted: {len(done) + ran} of {plan.n_runs} run(s) done; waiting for the {len(running)} "
              f"started one(s) (Ctrl-C again to abandon them); `--resume` continues", file=sys.stderr)
        for fut in cf.as_completed(running):
            collect(fut)
        raise
    finally:
        if bar is not None:
            bar.close()
    records = _done_records(plan, runs)
    missing = tuple(i for i, _ in plan.assignments() if i not in records)
    failed = tuple(sorted(i for i, r in records.items() if not r["completed"]))
    table = None
    plots: tuple[Path, ...] = ()
    peaks: tuple[dict, ...] = ()
    if not missing:
        rows = table_rows(plan, [records[i] for i in sorted(records)], static_deflections_by_variant(plan))
        table = write_table(rows, out)
        peaks = tuple(curve_peaks(plan, rows))
        if opts.plot:
            from orchestrator.sweep_plots import write_sweep_plots

            plots = tuple(write_sweep_plots(plan, rows, out))
        summary = {"scenario": str(plan.source.path), "runs": plan.n_runs, "failed": list(failed),
                   "structural_keys": list(plan.structural), "peaks": list(peaks),
                   "run_wall_time_s": sum(r["wall_time_s"] or 0.0 for r in records.values())}
        _write_atomic(out / SUMMARY, json.dumps(summary, indent=1) + "\n")
    return SweepOutcome(out, plan.n_runs, len(done), ran, failed, missing, tuple(errors), table, plots, peaks,
                        time.perf_counter() - t0)


def _progress_bar(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, desc="sweep")


# -- the table ------------------------------------------------------------------------
def static_deflections_by_variant(plan: SweepPlan) -> dict[tuple, dict[str, float]]:
    """Structural values -> monitor -> static sag (m), for the DAF (:mod:`orchestrator.sweep_static`).

    A variant whose static deflection cannot be computed gets none (its DAF stays
    empty) and a warning: the sweep's runs are not lost over it.
    """
    import sys

    from orchestrator.sweep_static import static_deflections

    structural = [v for v in plan.variations if v.key in plan.structural]
    out: dict[tuple, dict[str, float]] = {}
    for combo in itertools.product(*(v.values for v in structural)):
        scenario = _parse_variant(plan.source, dict(zip(plan.structural, combo)), "structural variant")
        try:
            out[combo] = static_deflections(scenario)
        except (ScenarioError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            print(f"warning: no static deflection (DAF) for {dict(zip(plan.structural, combo))}: {exc}",
                  file=sys.stderr)
            out[combo] = {}
    return out


def table_rows(plan: SweepPlan, records: Sequence[dict],
               static: Mapping[tuple, Mapping[str, float]] | None = None) -> list[dict[str, Any]]:
    """One row per run, in run order: ``run``, the varied values, the figures.

    Per monitor ``monitor.NAME.az_absmax`` (m/s^2), ``uz_min``, ``uz_max``,
    ``uz_absmax`` (m), ``My_absmax`` (N m) where recorded, and with ``static``
    (structural values -> monitor -> static sag) ``uz_static`` (m) and
    ``DAF = uz_min / uz_static``; ``deck.az_absmax``, ``deck.uz_absmax`` and
    ``deck.DAF`` are the largest over the monitors. No wall times: the table is the
    same whichever executor ran it.
    """
    monitors: list[str] = []
    for r in records:
        for m in r["monitors"]:
            if m not in monitors:
                monitors.append(m)
    rows = []
    for r in records:
        row: dict[str, Any] = {"run": r["index"]}
        row.update({v.key: r["values"][v.key] for v in plan.variations})
        row["completed"] = r["completed"]
        row["steps"] = r["steps"]
        az, uz, dafs = [], [], []
        for m in monitors:
            entry = r["monitors"].get(m, {})
            for q in FIGURES:
                if any(rr["monitors"].get(m, {}).get(q) is not None for rr in records):
                    row[f"monitor.{m}.{q}"] = entry.get(q)
            if static is not None:
                u_static = static.get(tuple(r["values"][k] for k in plan.structural), {}).get(m)
                daf = (entry["uz_min"] / u_static if u_static and entry.get("uz_min") is not None else None)
                row[f"monitor.{m}.uz_static"] = u_static
                row[f"monitor.{m}.DAF"] = daf
                if daf is not None:
                    dafs.append(daf)
            if entry.get("az_absmax") is not None:
                az.append(entry["az_absmax"])
            if entry.get("uz_absmax") is not None:
                uz.append(entry["uz_absmax"])
        row["deck.az_absmax"] = max(az) if az else None
        row["deck.uz_absmax"] = max(uz) if uz else None
        if static is not None:
            row["deck.DAF"] = max(dafs) if dafs else None
        row["error"] = r["error"] or ""
        rows.append(row)
    return rows


def write_table(rows: Sequence[dict[str, Any]], out: Path) -> Path:
    """``sweep.csv`` (floats in full precision) and, with pyarrow, ``sweep.parquet``."""
    columns = list(rows[0]) if rows else ["run"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow(["" if row.get(c) is None else repr(row[c]) if isinstance(row[c], float) else row[c]
                    for c in columns])
    path = out / TABLE_CSV
    _write_atomic(path, buf.getvalue())
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return path
    data = {c: [row.get(c) for row in rows] for c in columns}
    for c, vals in data.items():
        kinds = {type(v) for v in vals if v is not None}
        if kinds == {int, float}:       # a column of ints and floats is a float column
            data[c] = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:            # e.g. --vary KEY=A1,5: a column of text
            data[c] = [None if v is None else str(v) for v in vals]
    fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{TABLE_PARQUET}.", suffix=".tmp")
    os.close(fd)
    pq.write_table(pa.Table.from_pydict(data), tmp)
    os.replace(tmp, out / TABLE_PARQUET)
    return path


def read_table(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``sweep.csv`` as strings (for tests and scripts)."""
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# -- peaks ----------------------------------------------------------------------------
def curve_peaks(plan: SweepPlan, rows: Sequence[dict[str, Any]], quantity: str = "deck.az_absmax") -> list[dict]:
    """Per curve (the values of every varied key but speed and seed), the speed of the largest ``quantity``.

    ``speed_refined`` is the vertex of the parabola through the largest grid value and
    its two neighbours (the grid speed when the largest is at an end). Seeds: the
    largest over all seeds at each speed.
    """
    speed = next((v.key for v in plan.variations if v.is_speed), None)
    if speed is None:
        return []
    group_keys = [v.key for v in plan.variations if not v.is_speed and not v.is_seed]
    curves: dict[tuple, dict[float, float]] = {}
    for row in rows:
        if row.get(quantity) is None:
            continue
        g = tuple(row[k] for k in group_keys)
        s = float(row[speed])
        cur = curves.setdefault(g, {})
        cur[s] = max(cur.get(s, -math.inf), float(row[quantity]))
    peaks = []
    for g, cur in curves.items():
        xs = sorted(cur)
        k = max(range(len(xs)), key=lambda j: cur[xs[j]])
        refined = xs[k]
        if 0 < k < len(xs) - 1:
            refined = _parabola_vertex(xs[k - 1:k + 2], [cur[x] for x in xs[k - 1:k + 2]])
        peaks.append({"curve": dict(zip(group_keys, g)), "quantity": quantity, "speed": xs[k],
                      "speed_refined": refined, "value": cur[xs[k]]})
    return peaks


def _parabola_vertex(x: Sequence[float], y: Sequence[float]) -> float:
    (x0, x1, x2), (y0, y1, y2) = x, y
    d = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d
    if a >= 0:
        return x1
    return min(max(-b / (2 * a), x0), x2)
