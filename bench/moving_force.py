"""A moving constant force over a simply supported beam: vbi-cosim vs OpenSeesPy vs solve_ivp.

Case (issue 6): 25 m beam, alpha = 0.3, exchange/time step 1 ms, 100 and 400 elements.

* vbi: the bridge FMU and a moving-force vehicle FMU under our orchestrator
  (Gauss-Seidel, extrapolation 1); FMUs built once (build and modal reduction timed
  apart), each timed run instantiates, initialises and runs them.
* OpenSeesPy: the full FE time history (:mod:`bench.opensees_beam`).
* monolithic: the same modes as vbi in one ODE system, ``solve_ivp`` DOP853, rtol 1e-10.

Each row gives the median wall time of ``--repeats`` interleaved runs and the DAF
error against the Fryba series (../shared/REFERENCES.md R1: 1.411 at alpha = 0.3).

    python -m bench.moving_force [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.integrate import solve_ivp

from bench import opensees_beam
from bench.common import machine, record, table

L, EI, MU = 25.0, 4.8654e10, 18358.0
FORCE = -1.0e5
ALPHA = 0.3
R1_DAF = 1.411
MODES = 10
F1 = np.pi / (2 * L**2) * np.sqrt(EI / MU)
SPEED = ALPHA * 2 * F1 * L


def scenario_text(n_el: int, step: float) -> str:
    return f"""
name = "moving force, alpha = {ALPHA}, {n_el} elements"
[bridge]
type = "beam"
spans = [{L}]
EI = {EI}
mass_per_length = {MU}
elements_per_span = {n_el}
modes = {MODES}
damping_ratio = 0.0
[[bridge.monitor]]
name = "mid"
s = {L / 2}
[vehicle]
type = "moving_force"
speed = {SPEED}
start = 0.0
loads = [{FORCE}]
offsets = [0.0]
[coupling]
step = {step}
scheme = "gauss-seidel"
extrapolation = 1
[run]
stop_time = {np.ceil(L / SPEED / step) * step}
output_interval = {step}
"""


def static_deflection() -> float:
    return FORCE * L**3 / (48 * EI)


class Vbi:
    def __init__(self, n_el: int, step: float, cache: Path):
        import orchestrator as vbi
        self.vbi = vbi
        self.scenario = vbi.parse_scenario_text(scenario_text(n_el, step))
        t = time.perf_counter()
        self.system = vbi.to_system(self.scenario, cache)
        self.build_s = time.perf_counter() - t

    def run(self) -> float:
        opts = self.vbi.run_options(self.scenario)
        res = self.vbi.Orchestrator(self.system, opts).run()
        return float(np.min(res["monitor.mid.uz"])) / static_deflection()


class Monolithic:
    def __init__(self, n_el: int, step: float):
        from bridge_fmu.build import modal_model
        from bridge_fmu.bridge_kernels import shape_values
        from bridge_fmu.spec import parse_bridge
        from orchestrator.errors import ProblemCollector
        pc = ProblemCollector()
        spec = parse_bridge({"type": "beam", "spans": [L], "EI": EI, "mass_per_length": MU,
                             "elements_per_span": n_el, "modes": MODES}, pc)
        pc.raise_if_any()
        t = time.perf_counter()
        self.model = modal_model(spec)
        self.build_s = time.perf_counter() - t
        self.shape_values = shape_values
        self.phi_mid = shape_values(self.model.paths[0], np.array([L / 2]))[0]
        self.step = step

    def run(self) -> float:
        w2 = self.model.omega**2
        path = self.model.paths[0]
        n = self.model.n_modes

        def rhs(t, y):
            p = self.shape_values(path, np.array([SPEED * t]))[0] * FORCE
            return np.concatenate([y[n:], p - w2 * y[:n]])

        t_end = L / SPEED
        t_eval = np.arange(0.0, t_end, self.step)
        sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n), method="DOP853", rtol=1e-10,
                        atol=1e-12 * abs(static_deflection()) * 1e-3, t_eval=t_eval)
        return float(np.min(sol.y[:n].T @ self.phi_mid)) / static_deflection()


class OpenSees:
    build_s = 0.0

    def __init__(self, n_el: int, step: float):
        self.n_el, self.step = n_el, step

    def run(self) -> float:
        _, u = opensees_beam.moving_force_midspan(L, EI, MU, self.n_el, SPEED, FORCE, self.step)
        return float(np.min(u)) / static_deflection()


def run(elements=(100, 400), step: float = 1e-3, repeats: int = 5, opensees: bool | None = None) -> list[dict]:
    """Measure every tool on every mesh; one row per (tool, mesh)."""
    if opensees is None:
        opensees = opensees_beam.available()
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        for n_el in elements:
            tools = {"vbi-cosim (orchestrator + 2 FMUs)": Vbi(n_el, step, Path(cache)),
                     "monolithic solve_ivp (same modes)": Monolithic(n_el, step)}
            if opensees:
                tools["OpenSeesPy full FE"] = OpenSees(n_el, step)
            times = {k: [] for k in tools}
            daf = {}
            for _ in range(repeats):                       # interleaved
                for name, tool in tools.items():
                    t = time.perf_counter()
                    daf[name] = tool.run()
                    times[name].append(time.perf_counter() - t)
            vbi_t = statistics.median(times["vbi-cosim (orchestrator + 2 FMUs)"])
            for name, tool in tools.items():
                med = statistics.median(times[name])
                rows.append({"elements": n_el, "tool": name, "run_s": med, "build_s": tool.build_s,
                             "daf": daf[name], "daf_error": daf[name] / R1_DAF - 1, "vs_vbi": med / vbi_t})
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--record", action="store_true", help="write the table into BENCHMARKS.md")
    args = ap.parse_args(argv)
    rows = run(repeats=args.repeats)
    body = table(["elements", "tool", "run time (median, s)", "build/reduction (s)", "DAF", "DAF error vs R1",
                  "time / vbi"],
                 [[r["elements"], r["tool"], f"{r['run_s']:.4f}", f"{r['build_s']:.3f}" if r["build_s"] else "-",
                   f"{r['daf']:.4f}", f"{100 * r['daf_error']:+.2f} %", f"{r['vs_vbi']:.2f}"] for r in rows])
    text = (f"Machine: {machine()}\n\n25 m simply supported beam, alpha = {ALPHA} (v = {SPEED:.2f} m/s), step 1 ms, "
            f"{MODES} modes for vbi and the monolithic solve; median of {args.repeats} interleaved runs. "
            f"Command: `python -m bench.moving_force --record`.\n\n{body}")
    print(text)
    if args.record:
        record("Moving force: vbi-cosim vs OpenSeesPy vs monolithic", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
