"""Every scenario of the suite runs alike with the native and the pythonfmu FMUs.

Each scenario of ``scenarios/`` is run twice with the same master, once with
``[run] backend = "python"`` (pythonfmu FMUs over the Python kernels, the readable
reference) and once with ``"native"`` (the C runtime); every recorded series must
agree to 1e-10 relative L2. The scenarios with a golden history
(tests/orchestrator/golden.py: ``SCENARIOS``) are held to it: the native runs whole by
default (:func:`test_the_native_scenario_runs_give_their_golden_histories`), the
pythonfmu runs whole when the backends are compared whole.

The pythonfmu runs cost seconds per simulated second, so by default the backends are
compared on the part of a long scenario in which every code path has run (:data:`WINDOW`:
the run-up, the entry, the vehicle on the deck, the irregularity); leaving the deck is
compared on the scenarios that run whole (a_moving_force_alpha03, b4, h_eccentric).
The slow scenarios (:data:`SLOW`: each the model of a default case with other numbers), and
every scenario whole (with both backends' goldens), run with ``--run-slow``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import orchestrator as vbi
from bridge_fmu.routes.modal.native_fmu import resolve_backend
from orchestrator.scenarios.advice import entry_time
from tests.orchestrator import golden
from tests.session_dirs import session_folder


def scenario_fmus(tmp_path_factory) -> Path:
    """The scenario files' FMUs, shared with tests/scenarios/test_scenarios.py (the native ones have the
    same build keys on most windows): each built once a session."""
    return session_folder(tmp_path_factory, "scenario_fmus")


ROOT = Path(__file__).resolve().parents[2]
#: Run with --run-slow only, each repeating the code of a default case: d_hslm_a1..a9 are the moving-force
#: model of d_hslm_a10 (whole, golden) with other axle tables; b1..b3 the sprung mass of b4 (whole, golden:
#: the ramp, damped, and accelerating); a_moving_force_alpha01, 06 and 10 the moving force of
#: a_moving_force_alpha03 (whole: onto, over and off the same beam) at other speeds; g_hslm_sweep_20m
#: HSLM-A1 over d_hslm_a10's beam (d_hslm_a10's window has its first axles on and off the deck; g adds a
#: second monitor, the same bridge code at another point).
SLOW = ({"e2_ice3_eight_coaches_slow", "b1_r2_smooth", "b2_r2_ramp", "b3_r2_ramp_damped", "g_hslm_sweep_20m"}
        | {f"d_hslm_a{k}" for k in range(1, 10)} | {f"a_moving_force_alpha{k}" for k in ("01", "06", "10")})
TOLERANCE = 1e-10
#: By default (not with --run-slow) these scenarios run as ``(stop_time, vehicle.start)`` (s, m; None: the
#: scenario's own): a few metres of run-up (the same code as the scenario's longer one), the entry and
#: the vehicle on the deck. The others run whole: leaving the deck is compared on
#: a_moving_force_alpha03, b4 and h_eccentric; coming to rest (f, j: vehicle kinematics) by
#: test_vehicle_native_core.py and test_vehicle_native_fmu.py (truck_sides). The windowed golden
#: scenarios (d_hslm_a10, k) run whole natively against their goldens by default.
WINDOW = {
    "c_quarter_car_iso8608_B": (0.5, -5.0),      # 5 m of rough run-up (not 80), 5 m onto the deck
    "e_ice3_train_three_span": (0.4, -5.0),      # the first coach on the deck, its first wheelset past the pier
    "f_truck_braking_two_span": (0.8, -2.0),     # braking, all five axles on span 1
    "h_opensees_gap_pier": (0.3, None),          # both axles on the deck (one bridge FMU for both backends)
    "i_full_car_twisting_deck": (0.5, -2.0),     # all four wheels on the twisting deck (the rear from 0.37 s)
    "j_truck_braking_bearing": (0.6, -2.0),      # braking, both axles on the deck, Fx into the bearing
    "d_hslm_a10": (0.2, None),                   # 32 m of train at 162 m/s: the first axles on and off the deck
    "k_grillage_truck_eccentric": (0.45, -2.0),  # both axles on the eccentric path of the grillage
}


def params():
    for p in sorted((ROOT / "scenarios").glob("*.toml")):
        yield pytest.param(p, id=p.stem, marks=[pytest.mark.slow] if p.stem in SLOW else [])


def window(scenario, stem: str):
    """The part of ``scenario`` compared by default: :data:`WINDOW`."""
    if stem not in WINDOW:
        return scenario
    stop, start = WINDOW[stem]
    s = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, stop_time=stop))
    return s if start is None else dataclasses.replace(s, vehicle=dataclasses.replace(s.vehicle, start=start))


def test_the_windows_leave_the_goldens_whole():
    stems = {p.stem for p in (ROOT / "scenarios").glob("*.toml")}
    assert set(WINDOW) <= stems - SLOW and SLOW <= stems
    assert set(golden.SCENARIOS) - set(WINDOW)           # one golden scenario compares both backends whole
    for stem, (stop, start) in WINDOW.items():           # the vehicle on the deck, the run cut short
        whole = vbi.load_scenario(ROOT / "scenarios" / f"{stem}.toml")
        assert entry_time(window(whole, stem).vehicle) + 0.1 < stop < vbi.run_options(whole).stop_time, stem
        assert start is None or whole.vehicle.start < start < 0.0, stem     # a shorter run-up


def run(scenario, backend: str, cache: Path):
    s = golden.backend_variant(scenario, backend)    # on the explicit exchange: see its docstring
    system = vbi.to_system(s, cache)
    return vbi.Orchestrator(system, vbi.run_options(s)).run(), system


@pytest.mark.skipif(resolve_backend("native") != "native", reason="no C compiler: the native backend is not built")
@pytest.mark.parametrize("path", list(params()))
def test_both_backends_give_the_same_histories(path, tmp_path_factory, request):
    cache = scenario_fmus(tmp_path_factory)      # shared by the session: one build per FMU
    scenario = vbi.load_scenario(path)
    if not request.config.getoption("--run-slow"):
        scenario = window(scenario, path.stem)
    ref, ref_system = run(scenario, "python", cache)
    got, got_system = run(scenario, "native", cache)
    for a, b in zip(ref_system.instances, got_system.instances):       # each FMU built with its backend
        if a.name == "bridge" and scenario.bridge.route != "modal":     # full, opensees: no native runtime
            continue
        assert a.path != b.path, f"{a.name}: the same FMU for both backends"
    assert got.columns == ref.columns and np.array_equal(got.time, ref.time)
    worst = {}
    for name in ref.columns:
        a, b = np.asarray(ref[name]), np.asarray(got[name])
        scale = np.linalg.norm(a)
        err = np.linalg.norm(b - a) / scale if scale > 0 else np.linalg.norm(b)
        worst[name] = err
    name = max(worst, key=worst.get)
    assert worst[name] <= TOLERANCE, f"{path.stem}: {name} differs by {worst[name]:.3g} relative L2"
    whole = request.config.getoption("--run-slow") or path.stem not in WINDOW
    if path.stem in golden.SCENARIOS and whole:
        for backend, result in (("python", ref), ("native", got)):
            assert_golden(path.stem, backend, result)


def assert_golden(stem: str, backend: str, result) -> None:
    name = golden.scenario_case(stem, backend)
    bad = golden.differences(golden.load(name), golden.history(result, golden.CASES[name].max_rows))
    assert not bad, f"{name}: " + "; ".join(bad[:8])


@pytest.mark.skipif(resolve_backend("native") != "native", reason="no C compiler: the native backend is not built")
@pytest.mark.parametrize("stem", [s for s in golden.SCENARIOS if s in WINDOW])
def test_the_native_scenario_runs_give_their_golden_histories(stem, tmp_path_factory, request):
    """The golden scenarios the backends compare on a window by default run whole natively."""
    if request.config.getoption("--run-slow"):
        pytest.skip("--run-slow: test_both_backends_give_the_same_histories runs them whole, both goldens")
    cache = scenario_fmus(tmp_path_factory)
    got, _ = run(vbi.load_scenario(ROOT / "scenarios" / f"{stem}.toml"), "native", cache)
    assert_golden(stem, "native", got)
