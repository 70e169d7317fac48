"""Sweep throughput: runs per minute of the HSLM sweep at -j 1 and -j 2.

The sweep of ``scenarios/g_hslm_sweep_20m.toml`` (20 m bridge, n0 = 6 Hz), narrowed to
a few trains and speeds around the first resonances, run by ``vbi sweep``'s own code
(plan, local process pool, atomic records, table, no plots). FMUs are built before
the clock starts; each measurement includes starting the worker pool. Every run of
one job count goes to a fresh output folder; the tables of all job counts must be
identical (checked). Next to each figure, the speed-up the same process pool gets on
a pure-Python loop at that moment: on shared cores it is the ceiling.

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
from orchestrator.sweeps.plan import SweepOptions, build_fmus, load_sweep_source, plan_sweep  # noqa: E402
from orchestrator.sweeps.run import run_sweep  # noqa: E402
from orchestrator.sweeps.spec import parse_vary  # noqa: E402
from orchestrator.sweeps.worker import ExecutorSpec, open_executor  # noqa: E402

SCENARIO = ROOT / "scenarios" / "g_hslm_sweep_20m.toml"
SECTION = "Sweep rate"


def _burn(n: int) -> float:
    t = time.perf_counter()
    x = 0
    for i in range(n):
        x += i * i
    return time.perf_counter() - t


def available_speedup(jobs: int, n: int = 4_000_000) -> float:
    """What ``jobs`` processes gain over one on this machine right now, for pure Python work."""
    times = []
    for j in (1, jobs):
        with open_executor(ExecutorSpec(jobs=j)) as ex:
            list(ex.map(_burn, [10] * j))                   # start the workers
            t = time.perf_counter()
            list(ex.map(_burn, [n] * (2 * jobs)))
            times.append(time.perf_counter() - t)
    return times[0] / times[1]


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
                     "load": f"{load0:.1f} / {os.getloadavg()[0]:.1f}",
                     "available": available_speedup(j) if j > 1 else 1.0})
    assert all(t == tables[0] for t in tables), "the tables of different job counts differ"
    return rows, plan.n_fmu_builds


def markdown(rows: list[dict], trains: str, speeds: str, n_builds: int) -> str:
    base = rows[0]["runs_per_min"]
    body = table(["workers (-j)", "runs", "wall time (s)", "runs/min", "speed-up",
                  "speed-up the machine offers (pure Python)", "load avg before / after"],
                 [[r["jobs"], r["runs"], f"{r['wall_s']:.1f}", f"{r['runs_per_min']:.1f}",
                   f"{r['runs_per_min'] / base:.2f}", f"{r['available']:.2f}", r["load"]] for r in rows])
    return (f"`python -m bench.sweep_rate --record`: `vbi sweep scenarios/g_hslm_sweep_20m.toml "
            f"--vary vehicle.train={trains} --vary vehicle.speed={speeds}` (HSLM trains over the 20 m bridge, "
            f"h = 1 ms, about 3700 to 4300 exchange steps per run), local process pool, {n_builds} FMU pair(s) "
            f"built before timing; pool start-up included; identical tables checked.\n\n{body}\n\n"
            f"Machine: {machine()}. The cores are shared with other work (load average in the table); "
            f"the column 'speed-up the machine offers' is what the same pool gains on a pure-Python loop "
            f"at that moment, the ceiling for the sweep's speed-up.")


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
