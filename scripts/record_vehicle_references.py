"""References of the vehicle FMU tests, solved by hand with solve_ivp and stored with the digest of their inputs.

1. The ICE 3 coach on Hertz contacts (tests/vehicle/test_vehicle_fmu.py::rail_reference) for the two
   bumps that file's Hertz tests cross (below).
2. The rigid ICE 3 coach riding on the R2 beam, monolithic
   (tests/vehicle/test_vehicle_r2_coupled.py::rigid_coach_on_beam_reference, 2-3 s of CPU): its peak
   midspan deflection and the time of it, all the coupled tests compare, in
   tests/vehicle/data/coach_on_beam_peak.json with test_vehicle_r2_coupled.coach_inputs_digest().

``python scripts/record_vehicle_references.py`` solves rail_reference (solve_ivp, DOP853) on the tests'
1 ms grid for each (speed, bump) of RAIL_CASES and writes the rows the tests read (RAIL_ROWS of the
state, the four wheel forces) to tests/vehicle/data/rail_hertz_references.npz, with the SHA-256 of
what they are computed from (test_vehicle_fmu.rail_inputs_digest: the reference's code and
constants, the case, the grid, the SciPy and NumPy versions). The tests use a stored solution where
its digest matches and solve again where it does not (the file is a cache: the two solves are 3 s of
CPU); ``pytest --run-slow tests/vehicle/test_vehicle_fmu.py`` solves again and compares.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tests" / "vehicle"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

OUT = ROOT / "tests" / "vehicle" / "data" / "rail_hertz_references.npz"
COACH_OUT = ROOT / "tests" / "vehicle" / "data" / "coach_on_beam_peak.json"


def solve(speed: float, bump_args: tuple[float, float, float]) -> tuple[np.ndarray, np.ndarray]:
    """rail_reference on the 1 ms grid to 1 s: (the RAIL_ROWS of the state, shape (rows, 1001); the wheel
    forces, shape (1001, 4))."""
    from test_vehicle_fmu import RAIL_GRID, RAIL_ROWS, rail_reference

    sol, forces = rail_reference(RAIL_GRID, speed, bump_args)
    return sol.y[list(RAIL_ROWS)], forces


def coach_peak() -> dict[str, float]:
    """The monolithic coach on the beam at the coupled tests' speed and modes: the minimum midspan
    deflection (m) and its time (s)."""
    from test_vehicle_r2_coupled import COACH_MODES, COACH_SPEED, rigid_coach_on_beam_reference

    t, w = rigid_coach_on_beam_reference(COACH_SPEED, n_modes=COACH_MODES)
    i = int(np.argmin(w))
    return {"w_min": float(w[i]), "t_min": float(t[i])}


def main() -> int:
    import json

    from test_vehicle_fmu import RAIL_CASES, rail_inputs_digest, rail_name
    from test_vehicle_r2_coupled import coach_inputs_digest

    peak = coach_peak()
    COACH_OUT.parent.mkdir(parents=True, exist_ok=True)
    COACH_OUT.write_text(json.dumps({**peak, "inputs_sha256": coach_inputs_digest()}, indent=1) + "\n",
                         encoding="utf-8")
    print(f"coach on the beam: {peak} -> {COACH_OUT}")

    arrays = {}
    for speed, bump_args in RAIL_CASES:
        y, forces = solve(speed, bump_args)
        name = rail_name(speed, bump_args)
        arrays.update({f"{name}.y": y, f"{name}.forces": forces,
                       f"{name}.inputs_sha256": np.array(rail_inputs_digest(speed, bump_args))})
        print(f"{name}: min body.z {y[0].min():.6g} m, max wheel force {forces.max():.6g} N")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, **arrays)
    print(f"-> {OUT} ({OUT.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
