"""The OpenSees-alone reference of scenarios/h_opensees_gap_pier.toml (tests/opensees/test_nonlinear.py).

``python scripts/record_opensees_alone.py`` runs the scenario's deck in OpenSees alone under its
moving forces (tests/opensees/reference.py: consistent nodal loads, Newmark, no co-simulation) and
writes the deflection histories at the test's points to tests/opensees/data/gap_pier_alone.npz,
with the SHA-256 of what they are computed from (the scenario file, its model file,
tests/opensees/reference.py, the points and the OpenSeesPy version). The test checks that digest
and compares the OpenSees route with the stored histories (the solve is 2.5 s of CPU);
``pytest --run-slow tests/opensees/test_nonlinear.py`` runs OpenSees alone again and compares.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

OUT = ROOT / "tests" / "opensees" / "data" / "gap_pier_alone.npz"


def solve() -> tuple[np.ndarray, np.ndarray]:
    """Time (s) and deflections (m, one column per point of the test's POINTS) from OpenSees alone."""
    import orchestrator as vbi
    from tests.opensees.reference import moving_forces_alone
    from tests.opensees.test_nonlinear import POINTS, SCENARIO

    sc = vbi.load_scenario(SCENARIO)
    p = dict(sc.vehicle.parameters)
    return moving_forces_alone(sc.bridge.model, p["loads"], p["offsets"], sc.vehicle.speed, sc.vehicle.start,
                               sc.coupling.step, sc.run.stop_time, list(POINTS.values()))


def main() -> int:
    from tests.opensees.test_nonlinear import alone_inputs_digest

    time, uz = solve()
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, time=time, uz=uz, inputs_sha256=np.array(alone_inputs_digest()))
    print(f"{time.size} times, min uz {uz.min(axis=0)} m -> {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
