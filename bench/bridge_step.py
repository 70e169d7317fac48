"""Bridge FMU cost per exchange step under fmpy, next to the bare fmpy + pythonfmu floor.

Each exchange step does what a master does: set the contact inputs (s, v, Fz, dFz of
every contact), doStep, read the contact outputs (uz, duz, dduz) and one monitor.
The floor is the same loop over a trivial pythonfmu FMU (y = k u, one set, one get).
Cases are interleaved, medians of ``--repeats`` runs.

    python -m bench.bridge_step [--steps N] [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from bench.common import machine, median_time, record, table
from bridge_fmu.build import build_bridge_fmu
from bridge_fmu.spec import parse_bridge
from orchestrator.errors import ProblemCollector
from orchestrator.fmu_ports import Port
from orchestrator.packaging import build_fmu

ROOT = Path(__file__).resolve().parents[1]
CASES = ((10, 1), (50, 10), (200, 50))


def bridge_spec(modes: int):
    problems = ProblemCollector()
    spec = parse_bridge({"type": "beam", "spans": [25.0], "EI": 4.8654e10, "mass_per_length": 18358.0,
                         "elements_per_span": max(40, modes), "modes": modes, "damping_ratio": 0.01,
                         "monitor": [{"name": "mid", "s": 12.5}]}, problems)
    problems.raise_if_any()
    return spec


def gain_fmu(dest: Path) -> Path:
    ports = [Port("u", "input", "N", start=0.0), Port("k", "parameter", "1", variability="fixed", start=2.0),
             Port("y", "output", "N", depends_on=("u",)), Port("t", "output", "s")]
    return build_fmu(ROOT / "tests" / "fmu_sources" / "gain_slave.py", dest, ports)


class Loop:
    """An instantiated FMU and the value references one exchange step touches."""

    def __init__(self, path: Path, inputs: list[str], outputs: list[str]):
        md = read_model_description(str(path))
        self.dir = extract(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.vin = [vr[n] for n in inputs]
        self.vout = [vr[n] for n in outputs]
        self.n_in = len(inputs)
        self.t = 0

    def steps(self, n: int, h: float = 1e-3) -> None:
        fmu, vin, vout = self.fmu, self.vin, self.vout
        values = [0.0] * self.n_in
        for _ in range(n):
            t = self.t * h
            values[::4] = [1.0 + 10.0 * t] * len(values[::4])  # contacts move along the bridge
            fmu.setReal(vin, values)
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            fmu.getReal(vout)
            self.t += 1

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def run(steps: int = 2000, repeats: int = 5, cases=CASES) -> list[dict]:
    """Measure; returns one row per case (times in microseconds per exchange step)."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        floor = Loop(gain_fmu(tmp / "gain"), ["u"], ["y"])
        loops = {}
        for modes, contacts in cases:
            path = build_bridge_fmu(bridge_spec(modes), tmp / f"b{modes}_{contacts}", (1,) * contacts)
            ins = [f"contact[{k}].{q}" for k in range(1, contacts + 1) for q in ("s", "v", "Fz", "dFz")]
            outs = [f"contact[{k}].{q}" for k in range(1, contacts + 1) for q in ("uz", "duz", "dduz")] + ["monitor.mid.uz"]
            loops[(modes, contacts)] = Loop(path, ins, outs)
        times: dict = {"floor": []}
        times.update({c: [] for c in loops})
        for _ in range(repeats):              # interleaved: one run of each per round
            times["floor"].append(median_time(lambda: floor.steps(steps), 1) / steps)
            for c, loop in loops.items():
                times[c].append(median_time(lambda: loop.steps(steps), 1) / steps)
        floor_us = float(np.median(times["floor"])) * 1e6
        rows = [{"modes": 0, "contacts": 0, "us_per_step": floor_us, "ratio": 1.0, "case": "bare fmpy + pythonfmu floor"}]
        for (modes, contacts), ts in ((c, times[c]) for c in loops):
            us = float(np.median(ts)) * 1e6
            rows.append({"modes": modes, "contacts": contacts, "us_per_step": us, "ratio": us / floor_us,
                         "case": "bridge FMU"})
        floor.close()
        for loop in loops.values():
            loop.close()
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=2000, help="exchange steps per timed run (default 2000)")
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per case, median reported (default 7)")
    ap.add_argument("--record", action="store_true", help="write the table into BENCHMARKS.md")
    args = ap.parse_args(argv)
    rows = run(args.steps, args.repeats)
    body = table(["case", "modes", "contacts", "µs per exchange step (median)", "× floor"],
                 [[r["case"], r["modes"] or "-", r["contacts"] or "-", f"{r['us_per_step']:.1f}", f"{r['ratio']:.2f}"]
                  for r in rows])
    text = (f"Machine: {machine()}\n\nOne exchange step = set 4 inputs per contact, doStep, get 3 outputs per "
            f"contact and one monitor, through fmpy's FMU2Slave. {args.steps} steps per run, median of "
            f"{args.repeats} interleaved runs. Command: `python -m bench.bridge_step --record`.\n\n{body}")
    print(text)
    if args.record:
        record("Bridge FMU cost per exchange step", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
