"""Fuzz the native vehicle FMU: random FMI calls and values (NaN, Inf, huge, negative or
zero steps, wrong times, calls out of order, corrupted states), each FMU in a process of its
own (one driver process forks one for each), so that a crash is a failure and not the end of
the test run. Each call must return what the
standard prescribes: an error comes with a message, an OK output is finite.

By default each case throws :data:`CALLS` calls (already hundreds of OK and refused steps, restored
states and set inputs for each seed); ``--run-slow`` throws :data:`SLOW_CALLS` at the same cases."""

import json
import subprocess
import sys
from pathlib import Path

import pytest
from vehicle_native_cases import CASES

from vbi_common.native.build_native import find_compiler
from vehicle_fmu.build import build_vehicle_fmu
from vehicle_fmu.spec.vehicle import load_vehicle

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the native FMU cannot be built")]

DRIVER = Path(__file__).resolve().parent / "vehicle_fuzz_driver.py"
#: Calls per case by default, and with --run-slow; the counts the fuzz must reach scale with them.
CALLS, SLOW_CALLS = 3000, 10000


#: Native-only vehicles (the Python backend refuses them, so they are not in CASES): a wheelset on
#: S1002/60E1 (the contact table, vv_contact.c) with Polach's creep (vv_polach.c) entering a
#: canted curve (vv_alignment.c).
NATIVE_ONLY = {
    "wheelset_s1002_polach_curve": dict(
        type="wheelset", speed=20.0, mass=1500.0, yaw_inertia=700.0, wheel_radius=0.46, track_width=1.5,
        wheel_profile={"type": "S1002"}, rail_profile={"type": "60E1"}, creep={"type": "polach", "friction": 0.3},
        initial_lateral_displacement=0.001,
        alignment={"radius": 2000.0, "cant": 0.03, "start": 1.0, "transition_length": 20.0}),
    # the rail car in space on the same profiles and curve: four wheelsets' wheel forces (vv_wheels.c), the
    # lateral bump stops (vv_stops.c) and the settling on its Hertz contacts
    "rail_car_space_s1002_polach_curve": dict(
        type="rail_car", preset="ice3", speed=30.0, start=0.0, track_width=1.5, primary_spacing=2.0,
        secondary_spacing=2.0, wheel_radius=0.46, wheel_profile={"type": "S1002"}, rail_profile={"type": "60E1"},
        creep={"type": "polach", "friction": 0.3}, bump_stop_clearance=0.01, bump_stop_stiffness=1.0e6,
        alignment={"radius": 2000.0, "cant": 0.03, "start": 1.0, "transition_length": 20.0}),
}


#: The fuzzed FMUs: (case, seed, implicit contacts).
FUZZED = [("quarter_car_iso", 1, False), ("rail_car_rigid", 2, False), ("hslm", 3, False),
          ("tractor_semitrailer", 4, False), ("truck_sides", 5, False),
          # implicit contacts (vv_implicit.c): C, Cv, C0, Cv0 inputs too
          ("quarter_car_iso", 6, True), ("rail_car_hertz", 7, True),
          ("wheelset_s1002_polach_curve", 8, False), ("rail_car_space_s1002_polach_curve", 11, False)]


class Fuzzed(dict):
    """``calls -> (the driver's reports by case, its stderr)``: every FMU of FUZZED fuzzed with ``calls``
    calls by one driver process (which forks a process for each FMU, so a crash fails that case alone)
    when a test first asks for that count."""

    def __init__(self, folder: Path):
        super().__init__()
        self.folder = folder
        self.fmus = None

    def __missing__(self, calls: int):
        if self.fmus is None:
            self.fmus = [build_vehicle_fmu(load_vehicle({**CASES, **NATIVE_ONLY}[case]),
                                           self.folder / f"{case}_{seed}.fmu", implicit_contacts=implicit)
                         for case, seed, implicit in FUZZED]
        args = [str(a) for fmu, (_, seed, _) in zip(self.fmus, FUZZED) for a in (fmu, seed)]
        proc = subprocess.run([sys.executable, str(DRIVER), str(calls), *args], capture_output=True, text=True,
                              timeout=600)
        reports: dict[int, dict] = {}
        for line in proc.stdout.splitlines():
            if line.startswith("{"):
                row = json.loads(line)
                reports.setdefault(row["case"], {}).update(row)
        self[calls] = (reports, proc.stderr)
        return self[calls]


@pytest.fixture(scope="module")
def fuzzed(tmp_path_factory):
    return Fuzzed(tmp_path_factory.mktemp("fuzzed_vehicles"))


@pytest.mark.parametrize("case,seed,implicit", FUZZED)
@pytest.mark.parametrize("calls", [CALLS, pytest.param(SLOW_CALLS, marks=pytest.mark.slow)])
def test_random_calls_never_crash_nor_return_nan(fuzzed, case, seed, implicit, calls):
    """``calls`` random calls; the 10000-call runs (slow) are the same cases and seeds, longer."""
    reports, stderr = fuzzed[calls]
    report = reports.get(FUZZED.index((case, seed, implicit)), {})
    assert report.get("status") == 0 and "stats" in report, \
        f"the fuzz driver's process died (status {report.get('status')}):\n{stderr[-3000:]}"
    assert report["violations"] == []
    stats = report["stats"]
    # the fuzz reached the interesting places: OK steps, refused steps, restored states (the fewest of
    # the nine cases: 355 OK steps, 211 refused, 119 restored states, 211 OK setReal in 3000 calls;
    # 1211, 723, 444 and 732 in 10000)
    per = calls / 10000
    assert stats.get("doStep:ok", 0) > 500 * per and stats.get("doStep:3", 0) > 100 * per, stats
    assert stats.get("setFMUstate:ok", 0) > 100 * per and stats.get("setReal:ok", 0) > 500 * per, stats
