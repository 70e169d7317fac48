"""Dask workers that cannot see the client's FMU cache get the FMUs from the client."""

from __future__ import annotations

import concurrent.futures as cf
import shutil

import pytest

from orchestrator.sweeps.plan import SweepOptions, build_fmus, load_sweep_source, plan_sweep
from orchestrator.sweeps.run import run_sweep
from orchestrator.sweeps.spec import parse_vary
from orchestrator.sweeps.table import read_table
from orchestrator.sweeps.worker import ExecutorSpec, ShippingExecutor, open_executor

SPEEDS = "vehicle.speed=15:18:1"


class _CacheGoneOnFirstRun(cf.Executor):
    """Forwards to a shipping Dask executor; the client's FMU cache is deleted before the first run
    is handed out (after the FMUs were shipped), so no worker can read or rebuild into it."""

    def __init__(self, inner: ShippingExecutor, cache):
        self.inner, self.cache, self.shipped = inner, cache, 0

    def ship(self, paths):
        self.shipped = len(paths)
        return self.inner.ship(paths)

    def submit(self, fn, /, *args):
        if self.cache.exists():
            shutil.rmtree(self.cache)
        return self.inner.submit(fn, *args)


def test_workers_without_the_client_cache_run_the_shipped_fmus(sweep_files, tmp_path):
    pytest.importorskip("distributed")
    cache = tmp_path / "client_cache"
    source = load_sweep_source(sweep_files["sprung"])
    plan = build_fmus(plan_sweep(source, [parse_vary(SPEEDS)], cache, build=False))
    assert len(plan.fmu_files) == 2 and all(p.parent == cache.resolve() for p in plan.fmu_files)
    with open_executor(ExecutorSpec(jobs=1)) as ex:
        local = run_sweep(plan, SweepOptions(tmp_path / "local", plot=False, progress=False), ex)
    assert not local.failed and not local.missing
    with open_executor(ExecutorSpec(dask_local=1, ship_fmus=True)) as ex:
        assert isinstance(ex, ShippingExecutor)
        gone = _CacheGoneOnFirstRun(ex, cache)
        outcome = run_sweep(plan, SweepOptions(tmp_path / "dask", plot=False, progress=False), gone)
    assert gone.shipped == 2
    assert not outcome.failed and not outcome.missing and not outcome.errors
    assert not cache.exists()            # nothing was read from, or built into, the client's cache
    assert (tmp_path / "dask" / "sweep.csv").read_text() == (tmp_path / "local" / "sweep.csv").read_text()
    assert len(read_table(tmp_path / "dask" / "sweep.csv")) == 4


def test_a_scheduler_ships_by_default_a_local_cluster_does_not():
    assert ExecutorSpec(scheduler="tcp://host:8786").ships
    assert not ExecutorSpec(dask_local=2).ships
    assert ExecutorSpec(dask_local=2, ship_fmus=True).ships
    assert not ExecutorSpec(jobs=2).ships
