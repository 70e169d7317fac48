"""The Python vehicle runtime's runs that tests/native/test_vehicle_native_core.py holds the C core to.

``python scripts/record_vehicle_runtime.py`` steps the Python runtime
(vehicle_fmu/vehicle_kernels/stepping/runtime.py) of every vehicle of tests/native/vehicle_native_cases.py
under its scripted bridge inputs, as the test does, and writes each case's initial state, substep
counts and output rows to tests/native/data/vehicle_runtime_python.npz, with the SHA-256 of what they
are computed from (test_vehicle_native_core.runtime_inputs_digest: the vehicle table, its assembled
model, the Python kernels, this script, the inputs, the steps and the numpy version). The default
test uses a case's stored run where its digest matches and steps the Python runtime again where it
does not (the file is a cache: 15 s of CPU for all cases); ``pytest --run-slow
tests/native/test_vehicle_native_core.py`` steps it again for every case and compares.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
for p in (ROOT, ROOT / "tests" / "native"):
    if str(p) not in sys.path:
        sys.path.insert(0, str(p))

OUT = ROOT / "tests" / "native" / "data" / "vehicle_runtime_python.npz"


def python_run(case: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The Python runtime of ``case``: initial state (x), substeps of each step, output rows (one a step)."""
    from test_vehicle_native_core import KEYS, H, steps_of
    from vehicle_native_cases import CASES, bridge_inputs

    from vehicle_fmu.spec.irregularity import profile_max_frequency
    from vehicle_fmu.spec.vehicle import load_vehicle
    from vehicle_fmu.vehicle_kernels.irregularity.build import build_contact_profiles
    from vehicle_fmu.vehicle_kernels.stepping.runtime import Motion, VehicleRuntime

    spec = load_vehicle(CASES[case])
    prof = build_contact_profiles(list(spec.irregularity), spec.seed, spec.patch_length, spec.contact_paths,
                                  spec.irregularity_tracks)
    rt = VehicleRuntime(spec.model, prof, Motion(spec.speed, spec.start, spec.acceleration), spec.max_substep,
                        profile_max_frequency(spec.irregularity))
    inputs = bridge_inputs(spec.n_contacts)
    x, v = rt.initial_state(inputs(0.0)["uz"])
    x0 = np.array(x, dtype=float)
    substeps, rows = [], []
    for i in range(steps_of(case)):
        t = i * H
        u = inputs(t)
        substeps.append(rt.substeps(H, t))
        out = rt.outputs(x, v, t, 0.0, u["uz"], u["duz"], u["dduz"])
        rows.append(np.concatenate([out[k] for k in KEYS]))
        x, v = rt.step(x, v, t, H, u["uz"], u["duz"], u["dduz"])
    return x0, np.array(substeps, dtype=np.int64), np.array(rows)


def main() -> int:
    from test_vehicle_native_core import runtime_inputs_digest
    from vehicle_native_cases import CASES

    arrays = {}
    for case in CASES:
        x0, substeps, rows = python_run(case)
        arrays.update({f"{case}.x0": x0, f"{case}.substeps": substeps, f"{case}.rows": rows,
                       f"{case}.inputs_sha256": np.array(runtime_inputs_digest(case))})
        print(f"{case}: {rows.shape[0]} steps, {rows.shape[1]} outputs")
    OUT.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(OUT, **arrays)
    print(f"-> {OUT} ({OUT.stat().st_size} bytes)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
