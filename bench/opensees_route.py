"""Cost per exchange step of the OpenSees route beside the modal and full-order routes.

One OpenSeesPy model file (the R2 beam of tests/opensees/models/ss_beam_25m.py, 40 or
200 elasticBeamColumn elements) through every route, and the nonlinear deck of
scenarios/opensees/gap_pier_25m.py through the OpenSees route. Each exchange step
does what a master does: one fmi2SetReal of the contact inputs (s, v, Fz, dFz; one
contact crossing at 25 m/s), fmi2DoStep (h = 1 ms), one fmi2GetReal of the contact
outputs and a monitor. The FMU is instantiated before the timed loop and freed after
it (the OpenSees route allows one instance per process); cases are interleaved,
medians of ``--repeats`` runs. ``OpenSees alone`` is the bare ``ops.analyze(1, h)`` of
the same model under a constant nodal load, for the floor of the route.

    python -m bench.opensees_route [--steps N] [--repeats R]

Figures are printed, not written into BENCHMARKS.md.
"""

from __future__ import annotations

import argparse
import ctypes
import runpy
import statistics
import tempfile
import time
from pathlib import Path

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from bench.common import machine
from bridge_fmu.build import build_bridge_fmu
from bridge_fmu.spec.bridge import load_bridge_spec

ROOT = Path(__file__).resolve().parents[1]
BEAM = ROOT / "tests" / "opensees" / "models" / "ss_beam_25m.py"
GAP = ROOT / "scenarios" / "opensees" / "gap_pier_25m.py"
H = 1e-3
SPEED = 25.0


def model_file(tmp: Path, n_elements: int) -> Path:
    if n_elements == 40:
        return BEAM
    f = tmp / f"beam_{n_elements}.py"
    f.write_text(BEAM.read_text(encoding="utf-8").replace("N_ELEMENTS = 40", f"N_ELEMENTS = {n_elements}"),
                 encoding="utf-8")
    return f


def build(tmp: Path, name: str, model: Path, route: str, backend: str, extra: str = "") -> Path:
    f = tmp / f"{name}.toml"
    f.write_text(f'[bridge]\ntype = "opensees"\nmodel = "{model}"\nroute = "{route}"\nmodes = 20\ncontact_paths = [1]\n'
                 f'{extra}[[bridge.monitor]]\nname = "mid"\ns = 12.5\n', encoding="utf-8")
    return build_bridge_fmu(load_bridge_spec(f), tmp / name, backend=backend)


def time_fmu(path: Path, steps: int) -> float:
    """Seconds per exchange step of one instance over ``steps`` steps (a contact crossing from s = 0)."""
    md = read_model_description(str(path))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=extract(str(path)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bench")
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    names_in = ["contact[1].s", "contact[1].v", "contact[1].Fz", "contact[1].dFz"]
    names_out = ["contact[1].uz", "contact[1].duz", "contact[1].dduz", "monitor.mid.uz"]
    c_vin = (ctypes.c_uint * 4)(*[vr[n] for n in names_in])
    c_vout = (ctypes.c_uint * 4)(*[vr[n] for n in names_out])
    c_in, c_out = (ctypes.c_double * 4)(), (ctypes.c_double * 4)()
    set_real, do_step, get_real = fmu.fmi2SetReal, fmu.fmi2DoStep, fmu.fmi2GetReal
    comp = fmu.component
    t0 = time.perf_counter()
    for k in range(steps):
        t = k * H
        c_in[0], c_in[1], c_in[2], c_in[3] = SPEED * t, SPEED, -1.0e5, 0.0
        set_real(comp, c_vin, 4, c_in)
        do_step(comp, t, H, 1)
        get_real(comp, c_vout, 4, c_out)
    elapsed = (time.perf_counter() - t0) / steps
    fmu.terminate()
    fmu.freeInstance()
    return elapsed


def time_alone(model: Path, steps: int, algorithm: str) -> float:
    """Seconds per ``ops.analyze(1, h)`` of the model alone under a constant midspan load."""
    import openseespy.opensees as ops

    ns = runpy.run_path(str(model))
    mid = ns["paths"][0][len(ns["paths"][0]) // 2]
    ops.wipeAnalysis()
    ops.constraints("Transformation")
    ops.numberer("RCM")
    ops.system("BandGeneral")
    ops.test("NormDispIncr", 1e-10, 25)
    ops.algorithm(algorithm)
    ops.integrator("Newmark", 0.5, 0.25)
    ops.analysis("Transient")
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    ops.load(mid, 0.0, -1.0e5, 0.0)
    t0 = time.perf_counter()
    for _ in range(steps):
        ops.analyze(1, H)
    elapsed = (time.perf_counter() - t0) / steps
    ops.wipe()
    return elapsed


def run(steps: int = 1000, repeats: int = 5) -> str:
    """Cost per exchange step of every route on 40- and 200-element models, interleaved; a Markdown table."""
    with tempfile.TemporaryDirectory(prefix="vbi_bench_os_") as tmp:
        tmp = Path(tmp)
        cases: dict[str, tuple] = {}
        for n in (40, 200):
            m = model_file(tmp, n)
            cases[f"{n:>3} el  modal, native (20 modes)"] = ("fmu", build(tmp, f"mn{n}", m, "modal", "native"))
            cases[f"{n:>3} el  modal, python (20 modes)"] = ("fmu", build(tmp, f"mp{n}", m, "modal", "python"))
            cases[f"{n:>3} el  full (Newmark)"] = ("fmu", build(tmp, f"f{n}", m, "full", "python"))
            cases[f"{n:>3} el  opensees, Newton"] = ("fmu", build(tmp, f"o{n}", m, "opensees", "python"))
            cases[f"{n:>3} el  opensees, Linear"] = ("fmu", build(tmp, f"ol{n}", m, "opensees", "python",
                                                            '[bridge.opensees]\nalgorithm = "Linear"\n'))
            cases[f"{n:>3} el  OpenSees alone, Newton"] = ("alone", m, "Newton")
            cases[f"{n:>3} el  OpenSees alone, Linear"] = ("alone", m, "Linear")
        cases[" 40 el  opensees, Newton, gap pier (nonlinear)"] = ("fmu", build(tmp, "gap", GAP, "opensees", "python"))
        times: dict[str, list] = {k: [] for k in cases}
        for _ in range(repeats):
            for name, case in cases.items():
                if case[0] == "fmu":
                    times[name].append(time_fmu(case[1], steps))
                else:
                    times[name].append(time_alone(case[1], steps, case[2]))
    return (f"h = 1 ms, 1 contact + 1 monitor, fmpy calls from Python; {steps} steps, median of {repeats}.\n\n"
            "| model, route | µs per step |\n|---|---|\n" +
            "\n".join(f"| {name} | {statistics.median(ts) * 1e6:.0f} |" for name, ts in times.items()))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=1000, help="exchange steps per timed run (default 1000 = 1 s)")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args(argv)
    print(f"# Bridge routes: cost per exchange step\n\n{machine()}\n\n" + run(args.steps, args.repeats))


if __name__ == "__main__":
    main()
