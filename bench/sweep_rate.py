"""Sweep throughput: runs per minute of the HSLM sweep at -j 1 and -j 2.

The sweep of ``scenarios/g_hslm_sweep_20m.toml`` (20 m bridge, n0 = 6 Hz), narrowed to
a few trains and speeds around the first resonances, run by ``vbi sweep``'s own code
(plan, local process pool, atomic records, table, no plots). FMUs are built before
the clock starts; each measurement includes starting the worker pool. Every run of
one job count goes to a fresh output folder; the tables of all job counts must be
identical (checked).

    python -m bench.sweep_rate [--trains A1,A5] [--speeds 104:112:2] [--jobs 1,2] [--record]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from bench.common import machine, record, table  # noqa: E402
from orchestrator.sweep import (ExecutorSpec, SweepOptions, build_fmus, load_sweep_source,  # noqa: E402
                                open_executor, plan_sweep, run_sweep)
from orchestrator.sweep_spec import parse_vary  # noqa: E402

SCENARIO = ROOT / "scenarios" / "g_hslm_sweep_20m.toml"
SECTION = "Sweep rate"


def measure(trains: str, speeds: str, jobs: list[int], cache: Path) -> tuple[list[dict], int]:
    source = load_sweep_source(SCENARIO)
    plan = build_fmus(plan_sweep(source, [parse_vary(f"vehicle.train={trains}"),
                                          parse_vary(f"vehicle.speed={speeds}")], cache, build=False))
    rows, tables = [], []
    for j in jobs:
        with tempfile.TemporaryDirectory(prefix="vbi_sweep_bench_") as tmp:
            out = Path(tmp) / "sweep"
            load0 = os.getloadavg()[0]
            t0 = time.perf_counter()
            with open_executor(ExecutorSpec(jobs=j)) as ex:
                outcome = run_sweep(plan, SweepOptions(out, plot=False, progress=False), ex)
            wall = time.perf_counter() - t0
            assert not outcome.missing and not outcome.failed, outcome
            tables.append((out / "sweep.csv").read_text())
        rows.append({"jobs": j, "runs": plan.n_runs, "wall_s": wall, "runs_per_min": 60 * plan.n_runs / wall,
                     "load": f"{load0:.1f} / {os.getloadavg()[0]:.1f}"})
    assert all(t == tables[0] for t in tables), "the tables of different job counts differ"
    return rows, plan.n_fmu_builds


def markdown(rows: list[dict], trains: str, speeds: str, n_builds: int) -> str:
    base = rows[0]["runs_per_min"]
    body = table(["workers (-j)", "runs", "wall time (s)", "runs/min", "speed-up", "load avg before / after"],
                 [[r["jobs"], r["runs"], f"{r['wall_s']:.1f}", f"{r['runs_per_min']:.1f}",
                   f"{r['runs_per_min'] / base:.2f}", r["load"]] for r in rows])
    return (f"`python -m bench.sweep_rate --record`: `vbi sweep scenarios/g_hslm_sweep_20m.toml "
            f"--vary vehicle.train={trains} --vary vehicle.speed={speeds}` (HSLM trains over the 20 m bridge, "
            f"h = 1 ms, about 3700 to 4300 exchange steps per run), local process pool, {n_builds} FMU pair(s) "
            f"built before timing; pool start-up included; identical tables checked.\n\n{body}\n\n"
            f"Machine: {machine()}. The cores are shared with other work (load average in the table), "
            f"so the speed-up at -j 2 is a lower bound.")


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--trains", default="A1,A5")
    p.add_argument("--speeds", default="104:112:2")
    p.add_argument("--jobs", default="1,2")
    p.add_argument("--record", action="store_true", help=f"write the section '{SECTION}' of BENCHMARKS.md")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="vbi_sweep_bench_fmus_") as cache:
        rows, n_builds = measure(args.trains, args.speeds, [int(j) for j in args.jobs.split(",")], Path(cache))
    text = markdown(rows, args.trains, args.speeds, n_builds)
    print(text)
    if args.record:
        record(SECTION, text)
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)
