"""Master overhead per exchange step: the orchestrator against a bare fmpy loop.

Two trivial pythonfmu FMUs (y = k u, plus a clock t) coupled as ``a.t -> b.u`` and
``b.y -> a.u`` (b.y feeds through from b.u, so the master settles in two levels).
The bare loop does, per step, exactly the FMI traffic a master needs: get a.t, set
b.u, get b.y, set a.u, doStep both, read the four outputs for recording. The
orchestrator runs the same FMUs with every output recorded every step.

Per-step cost is taken from the difference of a long and a short run, so instantiation
and initialisation drop out. Cases are interleaved; medians of ``--repeats`` runs.

    python -m bench.master_overhead [--steps N] [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from orchestrator.cosim.runner import Orchestrator, RunOptions  # noqa: E402
from orchestrator.cosim.system import Connection, FmuInstance, System  # noqa: E402
from vbi_common.fmu_ports import Port  # noqa: E402
from vbi_common.packaging.pythonfmu_build import build_fmu  # noqa: E402

GAIN_PORTS = [
    Port("u", "input", "1", "input", start=0.0),
    Port("k", "parameter", "1", "gain", variability="fixed", start=0.5),
    Port("y", "output", "1", "k u", depends_on=("u",)),
    Port("t", "output", "1", "clock"),
]
SCHEMES = (("jacobi", 0), ("jacobi", 1), ("gauss-seidel", 1), ("iterative", 1))


def build_gains(dest: Path) -> Path:
    return build_fmu(ROOT / "tests" / "fmu_sources" / "gain_slave.py", dest, GAIN_PORTS)


def system(fmu: Path) -> System:
    return System(instances=(FmuInstance("a", fmu), FmuInstance("b", fmu)),
                  connections=(Connection("a.t", "b.u"), Connection("b.y", "a.u")))


def run_master(fmu: Path, steps: int, scheme: str, order: int, h: float = 1e-3) -> float:
    t = time.perf_counter()
    Orchestrator(system(fmu), RunOptions(step=h, stop_time=steps * h, scheme=scheme, extrapolation=order)).run()
    return time.perf_counter() - t


def run_bare(fmu: Path, steps: int, h: float = 1e-3, raw: bool = False) -> float:
    """The same FMUs and FMI traffic, hand-written against fmpy.

    ``raw``: call the C functions fmpy loaded directly, with the value-reference and
    value arrays built once (the lowest cost a Python master can have per FMI call);
    otherwise through fmpy's ``FMU2Slave.getReal``/``setReal``/``doStep``.
    """
    import ctypes

    import numpy as np
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    t0 = time.perf_counter()
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    dirs, slaves = [], []
    for name in ("a", "b"):
        d = extract(str(fmu))
        s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=name)
        s.instantiate()
        s.setupExperiment(startTime=0.0, stopTime=steps * h)
        s.enterInitializationMode()
        s.exitInitializationMode()
        dirs.append(d)
        slaves.append(s)
    a, b = slaves
    out = np.empty((steps + 1, 4))
    yt = [vr["y"], vr["t"]]
    if raw:
        u1, t1, y1 = ((ctypes.c_uint * 1)(vr[k]) for k in ("u", "t", "y"))
        c_yt = (ctypes.c_uint * 2)(*yt)
        v1, v2 = (ctypes.c_double * 1)(), (ctypes.c_double * 2)()
        ca, cb = a.component, b.component
        ga, sa, da = a.dll.fmi2GetReal, a.dll.fmi2SetReal, a.dll.fmi2DoStep
        gb, sb, db = b.dll.fmi2GetReal, b.dll.fmi2SetReal, b.dll.fmi2DoStep
        for n in range(steps):
            t = n * h
            dt = (n + 1) * h - t
            if ga(ca, t1, 1, v1) > 1 or sb(cb, u1, 1, v1) > 1 or gb(cb, y1, 1, v1) > 1 or sa(ca, u1, 1, v1) > 1:
                raise RuntimeError("FMI call failed")
            if da(ca, t, dt, 1) > 1 or db(cb, t, dt, 1) > 1:
                raise RuntimeError("fmi2DoStep failed")
            ga(ca, c_yt, 2, v2)
            out[n + 1, :2] = v2
            gb(cb, c_yt, 2, v2)
            out[n + 1, 2:] = v2
    for n in range(0 if raw else steps):
        t = n * h
        b.setReal([vr["u"]], a.getReal([vr["t"]]))
        a.setReal([vr["u"]], b.getReal([vr["y"]]))
        a.doStep(t, (n + 1) * h - t)
        b.doStep(t, (n + 1) * h - t)
        out[n + 1, :2] = a.getReal(yt)
        out[n + 1, 2:] = b.getReal(yt)
    for s in slaves:
        s.terminate()
        s.fmi2FreeInstance(s.component)  # keep the library loaded, as the orchestrator does
    for d in dirs:
        shutil.rmtree(d, ignore_errors=True)
    return time.perf_counter() - t0


def measure(steps: int, repeats: int, fmu: Path) -> list[tuple]:
    """Rows (case, µs per step) with medians over ``repeats`` interleaved runs."""
    short = max(1, steps // 4)
    cases = [("bare loop, raw FMI C calls (floor)", lambda n: run_bare(fmu, n, raw=True)),
             ("bare loop through fmpy's FMU2Slave API", lambda n: run_bare(fmu, n))]
    cases += [(f"orchestrator {s}, extrapolation {o}", lambda n, s=s, o=o: run_master(fmu, n, s, o))
              for s, o in SCHEMES]
    per_step: dict[str, list[float]] = {name: [] for name, _ in cases}
    for _ in range(repeats):
        for name, fn in cases:
            long_t, short_t = fn(steps), fn(short)
            per_step[name].append((long_t - short_t) / (steps - short) * 1e6)
    return [(name, statistics.median(v)) for name, v in per_step.items()]


def format_rows(rows: list[tuple]) -> tuple[list[str], list[list[str]]]:
    floor = rows[0][1]
    header = ["case", "µs per exchange step (median)", "over the floor, µs", "× floor"]
    body = [[name, f"{us:.1f}", "-" if k == 0 else f"{us - floor:.1f}", f"{us / floor:.2f}"]
            for k, (name, us) in enumerate(rows)]
    return header, body


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=4000, help="exchange steps of the long run")
    p.add_argument("--repeats", type=int, default=5, help="runs per case (median), at least 5 for the record")
    p.add_argument("--record", action="store_true", help="write the table into BENCHMARKS.md")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="vbi_bench_") as tmp:
        fmu = build_gains(Path(tmp))
        rows = measure(args.steps, args.repeats, fmu)
    from bench.common import machine, table

    header, body = format_rows(rows)
    text = table(header, body)
    print(text)
    if args.record:
        from bench.common import record

        record("Master overhead per exchange step",
               f"Machine: {machine()}\n\nTwo trivial pythonfmu FMUs (y = k u and a clock) coupled both ways; "
               f"every output recorded every step. Per-step cost from the difference of a {args.steps}-step "
               f"and a {max(1, args.steps // 4)}-step run (setup drops out), median of {args.repeats} "
               f"interleaved runs; load average {os.getloadavg()[0]:.1f} when recorded (other jobs on the "
               f"machine make these figures noisy). Command: `python -m bench.master_overhead --record`.\n\n{text}")
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)  # pythonfmu's wrapper may crash the interpreter's teardown
