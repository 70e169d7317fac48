"""Bridge FMU cost per exchange step under fmpy, next to the bare fmpy + pythonfmu floor.

Each exchange step does what a master does: set the contact inputs (s, v, Fz, dFz of
every contact) in one fmi2SetReal, doStep, read the contact outputs (uz, duz, dduz)
and one monitor in one fmi2GetReal. The contacts are spread over the span (distinct
elements, all on the bridge) and move at 10 m/s. The floor is the same loop over a
trivial pythonfmu FMU (y = k u, one set, one get).
Cases are interleaved, medians of ``--repeats`` runs.

    python -m bench.bridge_step [--steps N] [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import ctypes
import shutil
import tempfile
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from bench.common import machine, median_time, record, table
from bridge_fmu.build import build_bridge_fmu
from bridge_fmu.spec.bridge import parse_bridge
from vbi_common.errors import ProblemCollector
from vbi_common.fmu_ports import Port
from vbi_common.packaging.pythonfmu_build import build_fmu

ROOT = Path(__file__).resolve().parents[1]
MODES = (10, 50, 200, 800)
CONTACTS = (1, 10, 50, 100)
CASES = tuple((m, c) for m in MODES for c in CONTACTS)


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
    """An instantiated FMU and the value references one exchange step touches.

    The FMI calls go straight to the C functions fmpy loaded, with the value
    reference and value arrays built once (what the orchestrator's FmuAdapter does),
    so the harness adds as little as possible to the FMU's own cost.
    """

    def __init__(self, path: Path, inputs: list[str], outputs: list[str], n_contacts: int = 0):
        md = read_model_description(str(path))
        self.dir = extract(str(path))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()
        self.n_in, self.n_out = len(inputs), len(outputs)
        self.c_vin = (ctypes.c_uint * self.n_in)(*[vr[n] for n in inputs])
        self.c_vout = (ctypes.c_uint * self.n_out)(*[vr[n] for n in outputs])
        self.c_in = (ctypes.c_double * self.n_in)()
        self.c_out = (ctypes.c_double * self.n_out)()
        self.inp = np.frombuffer(self.c_in, dtype=np.float64)
        self.n_contacts = n_contacts
        # contacts spread over the first 23 m of the 25 m span (distinct elements), all moving at 10 m/s
        self.s0 = 1.0 + 23.0 * np.arange(n_contacts) / max(n_contacts, 1)
        self.t = 0

    def steps(self, n: int, h: float = 1e-3) -> None:
        dll, comp = self.fmu.dll, self.fmu.component
        set_real, get_real, do_step = dll.fmi2SetReal, dll.fmi2GetReal, dll.fmi2DoStep
        c_vin, c_vout, c_in, c_out, n_in, n_out = self.c_vin, self.c_vout, self.c_in, self.c_out, self.n_in, self.n_out
        inp, nc = self.inp, self.n_contacts
        if nc:
            inp[1::4] = 10.0                                   # v
            inp[2::4] = -1.0e5                                 # Fz
        for _ in range(n):
            t = self.t * h
            if nc:
                inp[0::4] = 1.0 + (self.s0 - 1.0 + 10.0 * t) % 23.0
            else:
                inp[:] = t
            assert set_real(comp, c_vin, n_in, c_in) <= 1
            assert do_step(comp, t, h, 1) <= 1
            assert get_real(comp, c_vout, n_out, c_out) <= 1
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
        specs = {}
        for modes, contacts in cases:
            spec = specs.setdefault(modes, bridge_spec(modes))
            path = build_bridge_fmu(spec, tmp / f"b{modes}_{contacts}", (1,) * contacts)
            ins = [f"contact[{k}].{q}" for k in range(1, contacts + 1) for q in ("s", "v", "Fz", "dFz")]
            outs = [f"contact[{k}].{q}" for k in range(1, contacts + 1) for q in ("uz", "duz", "dduz")]
            outs.append("monitor.mid.uz")
            loops[(modes, contacts)] = Loop(path, ins, outs, contacts)
        times: dict = {"floor": []}
        times.update({c: [] for c in loops})
        for _ in range(repeats):              # interleaved: one run of each per round
            times["floor"].append(median_time(lambda: floor.steps(steps), 1) / steps)
            for c, loop in loops.items():
                times[c].append(median_time(lambda loop=loop: loop.steps(steps), 1) / steps)
        floor_us = float(np.median(times["floor"])) * 1e6
        rows = [{"modes": 0, "contacts": 0, "us_per_step": floor_us, "ratio": 1.0,
                 "case": "bare fmpy + pythonfmu floor"}]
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
