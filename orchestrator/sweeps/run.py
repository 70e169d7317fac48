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
from orchestrator.sweeps.records import (
    MANIFEST,
    RUNS,
    SUMMARY,
    done_records,
    prepare_out_dir,
    store_record,
    write_atomic,
)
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
    dispatch = _Dispatch(plan, opts, executor, runs, _progress_bar(plan.n_runs, len(done), opts.progress))
    dispatch.run(todo, len(done))
    records = done_records(plan, runs)
    missing = tuple(i for i, _ in plan.assignments() if i not in records)
    failed = tuple(sorted(i for i, r in records.items() if not r["completed"]))
    table = None
    plots: tuple[Path, ...] = ()
    peaks: tuple[dict, ...] = ()
    if not missing:
        table, plots, peaks = _write_outputs(plan, opts, records, failed)
    return SweepOutcome(out, plan.n_runs, len(done), dispatch.ran, failed, missing, tuple(dispatch.errors), table,
                        plots, peaks, time.perf_counter() - t0)


class _Dispatch:
    """Hands the runs to the executor, at most ``opts.in_flight`` at a time, and stores each record.

    A sweep of 10^5 runs does not hold 10^5 tasks, and Ctrl-C has few started runs to wait
    for. A worker that died leaves its run missing (``errors`` says why); an executor that
    broke stops the submitting.
    """

    def __init__(self, plan: SweepPlan, opts: SweepOptions, executor: cf.Executor, runs: Path, bar):
        self.plan, self.opts, self.executor, self.runs, self.bar = plan, opts, executor, runs, bar
        self.futures: dict[cf.Future, int] = {}
        self.errors: list[str] = []
        self.ran = 0
        self.collected: set[cf.Future] = set()
        self.active: set[cf.Future] = set()
        self.broken = False
        self.extra: tuple = ()

    def collect(self, fut: cf.Future) -> None:
        self.collected.add(fut)
        i = self.futures[fut]
        try:
            record = fut.result()
        except Exception as exc:  # noqa: BLE001 - a worker that died: the run stays missing
            self.errors.append(f"run {i}: worker failed ({type(exc).__name__}: {exc})")
            return
        store_record(record, self.runs, self.opts.keep_runs)
        self.ran += 1
        if self.bar is not None:
            self.bar.update(1)

    def top_up(self, pending) -> None:
        while not self.broken and len(self.active) < self.opts.in_flight:
            item = next(pending, None)
            if item is None:
                return
            try:
                fut = self.executor.submit(execute_run, self.plan.task(item[0], item[1], self.opts.keep_runs),
                                           *self.extra)
            except cf.BrokenExecutor as exc:     # e.g. a pool whose worker died: stop submitting
                self.errors.append(f"run {item[0]} and later: not submitted ({type(exc).__name__}: {exc})")
                self.broken = True
                return
            self.futures[fut] = item[0]
            self.active.add(fut)

    def run(self, todo: list, n_done: int) -> None:
        """Every run of ``todo``; Ctrl-C waits for the started ones (a second one abandons them)."""
        pending = iter(todo)
        # a remote Dask cluster's workers cannot see this machine's FMU cache: the FMUs go
        # to every worker once (scattered), and each run is given them
        ship = getattr(self.executor, "ship", None)
        plan = self.plan
        shipped = ship(plan.fmu_files or build_fmus(plan).fmu_files) if callable(ship) and todo else None
        self.extra = (shipped,) if shipped is not None else ()
        try:
            self.top_up(pending)
            while self.active:
                finished, _ = cf.wait(self.active, return_when=cf.FIRST_COMPLETED)
                for fut in finished:
                    self.active.discard(fut)
                    self.collect(fut)
                self.top_up(pending)
        except KeyboardInterrupt:
            running = [f for f in self.active if f not in self.collected and not f.cancel()]
            import sys

            print(f"\ninterrupted: {n_done + self.ran} of {plan.n_runs} run(s) done; waiting for the {len(running)} "
                  f"started one(s) (Ctrl-C again to abandon them); `--resume` continues", file=sys.stderr)
            for fut in cf.as_completed(running):
                self.collect(fut)
            raise
        finally:
            if self.bar is not None:
                self.bar.close()


def _write_outputs(plan: SweepPlan, opts: SweepOptions, records: dict, failed: tuple[int, ...]
                   ) -> tuple[Path, tuple[Path, ...], tuple[dict, ...]]:
    """The table, the plots and the summary of a sweep whose every run has a record."""
    out = opts.out_dir
    rows = table_rows(plan, [records[i] for i in sorted(records)], static_deflections_by_variant(plan))
    table = write_table(rows, out)
    peaks = tuple(curve_peaks(plan, rows))
    plots: tuple[Path, ...] = ()
    if opts.plot:
        from orchestrator.sweeps.plots import write_sweep_plots

        plots = tuple(write_sweep_plots(plan, rows, out))
    summary = {"scenario": str(plan.source.path), "runs": plan.n_runs, "failed": list(failed),
               "structural_keys": list(plan.structural), "peaks": list(peaks),
               "run_wall_time_s": sum(r["wall_time_s"] or 0.0 for r in records.values())}
    write_atomic(out / SUMMARY, json.dumps(summary, indent=1) + "\n")
    return table, plots, peaks


def _progress_bar(total: int, initial: int, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm

    return tqdm(total=total, initial=initial, unit="run", dynamic_ncols=True, desc="sweep")
