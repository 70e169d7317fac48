"""The monolithic references of the stiff-contact set (docs/coupling.md, "Choosing the contact coupling").

``python scripts/stiff_set_reference.py`` solves, with ``solve_monolithic`` (DOP853, rtol
1e-10: one ODE system of the bridge modes and the vehicle, no exchange), the case of
tests/orchestrator/stiff_set.py at every contact stiffness, and scenario e, and writes the
peaks to tests/orchestrator/data/stiff_monolithic.json, which the tests compare the
co-simulation with. Each solve takes 0.5 to 2 minutes (the stiff contacts ring at up to
5 kHz), too long for the suite: ``pytest --run-slow tests/orchestrator/test_contact_choice.py``
recomputes one of them and checks the file against it.
"""

from __future__ import annotations

import json
import sys
import time
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator.references.monolithic import solve_monolithic  # noqa: E402
from orchestrator.scenarios.parse import parse_scenario_text  # noqa: E402
from tests.orchestrator.stiff_set import E_STEP, STIFFNESSES, scenario_e_text, stiff_case  # noqa: E402

OUT = ROOT / "tests" / "orchestrator" / "data" / "stiff_monolithic.json"


def stiff_peak(k: str) -> float:
    """Peak midspan deflection (m) of the stiff set's case at contact stiffness ``k``."""
    sc = parse_scenario_text(stiff_case(k, "1e-3", "gauss-seidel"))
    r = solve_monolithic(sc, np.linspace(0.0, 0.5, 5001))
    return float(np.min(r["monitor.mid.uz"]))


def scenario_e_peaks() -> dict[str, float]:
    """Scenario e's deck-deflection and wheel-load peaks at its 5 ms communication points."""
    sc = parse_scenario_text(scenario_e_text(E_STEP), base_dir=ROOT / "scenarios")
    from orchestrator.scenarios.systems import run_options

    opts = run_options(sc)
    times = np.arange(opts.n_steps + 1) * opts.step
    r = solve_monolithic(sc, times)
    load = -r.contact_force
    return {"monitor.mid.uz": float(np.min(r["monitor.mid.uz"])),
            "monitor.span1.uz": float(np.min(r["monitor.span1.uz"])),
            "wheel_load_max": float(load.max()), "wheel_load_min": float(load.min())}


def stiff_contacts_peak(k: str) -> float:
    """Peak midspan deflection (m) of tests/orchestrator/test_stiff_contacts.py's case (0.667 s)."""
    from tests.orchestrator.test_energy import case

    sc = parse_scenario_text(case(k, "1e-3", "gauss-seidel", ""))
    return float(solve_monolithic(sc, np.arange(0.0, 0.667, 1e-3)).monitors["monitor.mid.uz"].min())


def main() -> int:
    if sys.argv[1:] == ["stiff_contacts"]:   # only the test_stiff_contacts peaks, merged into the file
        out = json.loads(OUT.read_text())
        out["stiff_contacts_peak_mid_uz"] = {}
        for k in STIFFNESSES:
            t = time.perf_counter()
            out["stiff_contacts_peak_mid_uz"][k] = stiff_contacts_peak(k)
            print(f"k = {k} N/m: {out['stiff_contacts_peak_mid_uz'][k]:.9e} m ({time.perf_counter() - t:.0f} s)",
                  flush=True)
        OUT.write_text(json.dumps(out, indent=2) + "\n")
        return 0
    out = {"method": "orchestrator.references.monolithic.solve_monolithic, DOP853, rtol 1e-10",
           "made": date.today().isoformat(), "stiff_set_peak_mid_uz": {}, "scenario_e_5ms": {}}
    for k in STIFFNESSES:
        t = time.perf_counter()
        out["stiff_set_peak_mid_uz"][k] = stiff_peak(k)
        print(f"k = {k} N/m: {out['stiff_set_peak_mid_uz'][k]:.9e} m ({time.perf_counter() - t:.0f} s)", flush=True)
    t = time.perf_counter()
    out["scenario_e_5ms"] = scenario_e_peaks()
    out["stiff_contacts_peak_mid_uz"] = {k: stiff_contacts_peak(k) for k in STIFFNESSES}
    print(f"scenario e: {out['scenario_e_5ms']} ({time.perf_counter() - t:.0f} s)", flush=True)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=2) + "\n")
    print(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
