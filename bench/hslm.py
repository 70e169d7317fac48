"""HSLM-A1 (50 moving axle forces) over a 20 m simply supported bridge at 300 km/h, end to end.

The bridge of ``scenarios/d_hslm_a1.toml`` (L = 20 m, mu = 40 t/m, n0 = 6 Hz, 40
elements, modes up to 55 Hz: three, 1.5 % damping), the train at 300 km/h (83.33 m/s)
from the first axle entering to the last one leaving, 1 ms steps.

* vbi: ``vehicle.type = "hslm"`` (the vehicle FMU's own train), end to end: the FMU
  build with the modal reduction into an empty cache, then ``Orchestrator.run()``;
  both timed, every repeat.
* monolithic: the same three FE modes, all 50 forces, ``solve_ivp`` DOP853 rtol 1e-10.
* OpenSeesPy: the full FE model (:mod:`bench.opensees_beam`), Rayleigh damping of
  1.5 % at the first and third frequency (6 and 54 Hz; 0.9 % at 24 Hz), all FE modes.

Accuracy: peak midspan deflection and acceleration against an independent modal
solution with the analytic modes sin(j pi x / L) (three modes, the EN 1991-2 rule
used for vbi; tests/scenarios/independent.py), axles from REFERENCES.md R3.

    python -m bench.hslm [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np

from bench import opensees_beam
from bench.common import machine, record, table
from bench.moving_force import Monolithic, Vbi, n_steps_for

L, EI, MU, ZETA = 20.0, 9.337760e10, 40000.0, 0.015
SPEED = 300 / 3.6
ELEMENTS = 40
MAX_FREQUENCY = 55.0
N_MODES = 3


def axles():
    from tests.scenarios.independent import hslm_axles
    return hslm_axles("A1")


def n_steps(step: float) -> int:
    offsets, _ = axles()
    return n_steps_for(L + offsets[-1], SPEED, step)


def scenario_text(step: float) -> str:
    return f"""
name = "HSLM-A1 at 300 km/h over a 20 m bridge"
[bridge]
type = "beam"
spans = [{L}]
EI = {EI}
mass_per_length = {MU}
elements_per_span = {ELEMENTS}
max_frequency = {MAX_FREQUENCY}
damping_ratio = {ZETA}
[[bridge.monitor]]
name = "mid"
s = {L / 2}
[vehicle]
type = "hslm"
train = "A1"
speed = {SPEED!r}
start = 0.0
[coupling]
step = {step}
scheme = "jacobi"
extrapolation = 1
{"energy_limit = 0.0   # a smoke-test step: the interface-energy check would stop it" if step > 5e-3 else ""}
[run]
stop_time = {n_steps(step) * step!r}
output_interval = {step}
"""


class VbiEndToEnd:
    def __init__(self, step: float):
        self.step = step
        self.build_s = self.run_s = 0.0

    def run(self):
        with tempfile.TemporaryDirectory() as cache:
            t = time.perf_counter()
            tool = Vbi(scenario_text(self.step), Path(cache))      # builds both FMUs into the empty cache
            t1 = time.perf_counter()
            res = tool.run()
            t2 = time.perf_counter()
        self.build_s, self.run_s = t1 - t, t2 - t1
        return float(np.min(res["monitor.mid.uz"])), float(np.max(np.abs(res["monitor.mid.az"])))


class MonolithicHslm(Monolithic):
    def __init__(self, step: float):
        offsets, down = axles()
        bridge = {"type": "beam", "spans": [L], "EI": EI, "mass_per_length": MU, "elements_per_span": ELEMENTS,
                  "max_frequency": MAX_FREQUENCY, "damping_ratio": ZETA}
        super().__init__(bridge, SPEED, -down, offsets, step, n_steps(step), L / 2)

    def run(self):
        u, a = self.solve()
        return float(np.min(u)), float(np.max(np.abs(a)))


class OpenSeesHslm:
    build_s = 0.0

    def __init__(self, step: float):
        self.step = step
        f = [(j * np.pi / L) ** 2 * np.sqrt(EI / MU) / (2 * np.pi) for j in (1, 3)]
        self.rayleigh = opensees_beam.rayleigh_for(ZETA, *f)

    def run(self):
        offsets, down = axles()
        _, u, a = opensees_beam.moving_forces([L], EI, MU, ELEMENTS, SPEED, -down, offsets, self.step,
                                              n_steps(self.step), L / 2, rayleigh=self.rayleigh, accel=True)
        return float(np.min(u)), float(np.max(np.abs(a)))


def reference(step: float) -> tuple[float, float]:
    from tests.scenarios.independent import modal_moving_forces
    offsets, down = axles()
    times = np.arange(n_steps(step) + 1) * step
    u, a = modal_moving_forces(L, EI, MU, ZETA, N_MODES, SPEED, offsets, down, times, L / 2)
    return float(np.min(u)), float(np.max(np.abs(a)))


def run(step: float = 1e-3, repeats: int = 5, opensees: bool | None = None, monolithic: bool = True) -> list[dict]:
    if opensees is None:
        opensees = opensees_beam.available()
    u_ref, a_ref = reference(step)
    vbi = VbiEndToEnd(step)
    tools: dict = {"vbi-cosim end to end (build + run)": vbi}
    if monolithic:
        tools["monolithic solve_ivp (same 3 modes)"] = MonolithicHslm(step)
    if opensees:
        tools["OpenSeesPy full FE"] = OpenSeesHslm(step)
    times: dict[str, list[float]] = {k: [] for k in tools}
    parts: list[tuple[float, float]] = []
    out = {}
    for _ in range(repeats):
        for name, tool in tools.items():
            t = time.perf_counter()
            out[name] = tool.run()
            times[name].append(time.perf_counter() - t)
            if tool is vbi:
                parts.append((vbi.build_s, vbi.run_s))
    vbi_t = statistics.median(times["vbi-cosim end to end (build + run)"])
    rows = []
    for name in tools:
        u, a = out[name]
        med = statistics.median(times[name])
        row = {"tool": name, "total_s": med, "u_min": u, "a_max": a, "u_error": u / u_ref - 1,
               "a_error": a / a_ref - 1, "vs_vbi": med / vbi_t, "build_s": None, "run_s": None}
        if tools[name] is vbi:
            row["build_s"] = statistics.median(p[0] for p in parts)
            row["run_s"] = statistics.median(p[1] for p in parts)
        rows.append(row)
    rows.append({"tool": "reference (analytic modes, 3)", "u_min": u_ref, "a_max": a_ref})
    return rows


def markdown(rows: list[dict], repeats: int, step: float = 1e-3) -> str:
    offsets, _ = axles()
    body = table(["tool", "time (median, s)", "of which build / run (s)", "min u_mid (mm)", "error",
                  "max |a_mid| (m/s²)", "error", "time / vbi"],
                 [[r["tool"], f"{r['total_s']:.3f}" if "total_s" in r else "-",
                   f"{r['build_s']:.3f} / {r['run_s']:.3f}" if r.get("build_s") is not None else "-",
                   f"{1e3 * r['u_min']:.4f}", f"{100 * r['u_error']:+.3f} %" if "u_error" in r else "-",
                   f"{r['a_max']:.4f}", f"{100 * r['a_error']:+.2f} %" if "a_error" in r else "-",
                   f"{r['vs_vbi']:.2f}" if "vs_vbi" in r else "-"] for r in rows])
    return (f"HSLM-A1 ({offsets.size} axles of 170 kN) at 300 km/h over a 20 m simply supported bridge "
            f"(n0 = 6 Hz, 40 elements, 3 modes up to 55 Hz, 1.5 % damping), 1 ms steps ({n_steps(step)} steps, "
            f"{n_steps(step) * step:.2f} s). vbi end to end = FMU build with modal reduction into an empty cache "
            f"+ `Orchestrator.run()`. OpenSees: Rayleigh 1.5 % at 6 and 54 Hz and all FE modes, so its "
            f"acceleration contains modes the 3-mode reference leaves out. Median of {repeats} interleaved runs.\n\n"
            + body)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--record", action="store_true")
    args = ap.parse_args(argv)
    rows = run(repeats=args.repeats)
    text = f"Machine: {machine()}\n\n" + markdown(rows, args.repeats)
    print(text)
    if args.record:
        record("HSLM-A1 at 300 km/h, end to end", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
