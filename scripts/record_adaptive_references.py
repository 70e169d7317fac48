"""The monolithic references of the adaptive-step runs (tests/orchestrator/test_adaptive.py).

``python scripts/record_adaptive_references.py`` solves, with ``solve_monolithic`` (DOP853,
rtol 1e-10: one ODE system of the bridge modes and the sprung mass, no exchange), the two
cases of ``test_auto_peaks_agree_with_the_monolithic_solution`` (k = 1e6 N/m Gauss-Seidel,
k = 1e8 N/m Jacobi: the sprung mass at 30 m/s over the 20 m beam of tests/orchestrator/issue14.py)
at the adaptive run's output times, and writes to tests/orchestrator/data/adaptive_monolithic.json,
per case, the SHA-256 of its scenario text, those times and the peak |monitor.mid.uz|. The test
compares the co-simulation with the stored peak (a solve is 4 s of CPU, most of what the test
cost) after checking that its scenario text and output times are the recorded ones;
``pytest --run-slow tests/orchestrator/test_adaptive.py`` solves both again and checks the file.
"""

from __future__ import annotations

import hashlib
import json
import sys
from datetime import date
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from orchestrator.cosim.coupling.step_control import output_times  # noqa: E402
from orchestrator.references.monolithic import solve_monolithic  # noqa: E402
from orchestrator.scenarios.parse import parse_scenario_text  # noqa: E402
from orchestrator.scenarios.systems import run_options  # noqa: E402

OUT = ROOT / "tests" / "orchestrator" / "data" / "adaptive_monolithic.json"
#: (contact stiffness N/m, scheme) of the test's cases.
CASES = ((1e6, "gauss-seidel"), (1e8, "jacobi"))


def case_key(k: float, scheme: str) -> str:
    return f"{k:g}-{scheme}"


def case_text(k: float, scheme: str) -> str:
    """The test's scenario text of a case (tests/orchestrator/test_adaptive.case)."""
    from tests.orchestrator.test_adaptive import case

    return case(f"mono_{k:g}_{scheme}", k=k, scheme=scheme, run="output_interval = 1e-2")


def solve_case(k: float, scheme: str) -> dict:
    """The case's scenario hash, the adaptive run's output times and the monolithic peak |uz| at midspan."""
    text = case_text(k, scheme)
    sc = parse_scenario_text(text)
    opts = run_options(sc)
    times = output_times(opts.start_time, opts.stop_time, opts.output_interval or sc.coupling.adaptive.max_step)
    uz = solve_monolithic(sc, times)["monitor.mid.uz"]
    return {"scenario_sha256": hashlib.sha256(text.encode()).hexdigest(), "times": times.tolist(),
            "peak_abs_mid_uz": float(np.abs(uz).max())}


def main() -> int:
    out = {"method": "orchestrator.references.monolithic.solve_monolithic, DOP853, rtol 1e-10",
           "made": date.today().isoformat(), "cases": {}}
    for k, scheme in CASES:
        out["cases"][case_key(k, scheme)] = solve_case(k, scheme)
        print(f"{case_key(k, scheme)}: peak |uz| {out['cases'][case_key(k, scheme)]['peak_abs_mid_uz']:.9e} m",
              flush=True)
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(OUT)
    return 0


if __name__ == "__main__":
    sys.exit(main())
