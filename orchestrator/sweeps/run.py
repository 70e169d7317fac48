"""Running a planned sweep: records written as runs finish, then the table and plots.

A killed sweep resumes with ``--resume``: runs with a record are not repeated, the
others run, and the table is assembled from the records in run order, so it is the
same table an uninterrupted sweep writes. Nothing depends on a worker's exit status
(pythonfmu FMUs may crash an interpreter's teardown; pool workers leave through
``os._exit``).
"""

from __future__ import annotations

import concurrent.futures as cf
import json
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path

from orchestrator.sweeps.plan import SweepOptions, SweepPlan, build_fmus
from orchestrator.sweeps.records import (MANIFEST, RUNS, SUMMARY, done_records, prepare_out_dir, store_record,
                                         write_atomic)
from orchestrator.sweeps.table import curve_peaks, static_deflections_by_variant, table_rows, write_table
from orchestrator.sweeps.worker import execute_run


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
        write_atomic(out / MANIFEST, json.dumps(plan.manifest(), indent=1) + "\n")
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
        store_record(record, runs, opts.keep_runs)
        ran += 1
        if bar is not None:
            bar.update(1)

    # at most opts.in_flight runs handed to the executor at a time: a sweep of 10^5 runs
    # does not hold 10^5 tasks, and Ctrl-C has few started runs to wait for
    pending = iter(todo)
    active: set[cf.Future] = set()
    broken = False
    # a remote Dask cluster's workers cannot see this machine's FMU cache: the FMUs go
    # to every worker once (scattered), and each run is given them
    ship = getattr(executor, "ship", None)
    shipped = ship(plan.fmu_files or build_fmus(plan).fmu_files) if callable(ship) and todo else None
    extra = (shipped,) if shipped is not None else ()

    def top_up() -> None:
        nonlocal broken
        while not broken and len(active) < opts.in_flight:
            item = next(pending, None)
            if item is None:
                return
            try:
                fut = executor.submit(execute_run, plan.task(item[0], item[1], opts.keep_runs), *extra)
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
    records = done_records(plan, runs)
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
            from orchestrator.sweeps.plots import write_sweep_plots

            plots = tuple(write_sweep_plots(plan, rows, out))
        summary = {"scenario": str(plan.source.path), "runs": plan.n_runs, "failed": list(failed),
                   "structural_keys": list(plan.structural), "peaks": list(peaks),
                   "run_wall_time_s": sum(r["wall_time_s"] or 0.0 for r in records.values())}
        write_atomic(out / SUMMARY, json.dumps(summary, indent=1) + "\n")
    return SweepOutcome(out, plan.n_runs, len(done), ran, failed, missing, tuple(errors), table, plots, peaks,
                        time.perf_counter() - t0)


def _progress_bar(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, desc="sweep")
