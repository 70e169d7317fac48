"""Tier 4: every scenario in scenarios/ against the independent references it names.

Each scenario file carries ``[[reference]]`` tables (quantity, expected value or
method, tolerance, source); this test runs the file as ``vbi run`` would and checks
every one. Scenarios listed in SLOW run only with ``--run-slow``: the long ones, and d_hslm_a1..a9,
which are d_hslm_a10's route (the HSLM moving forces over the same 20 m beam against the same
independent modal solution) with the other trains' axle tables. By default d_hslm_a10 and
g_hslm_sweep_20m (HSLM-A1's table) run that route here, and tests/assessment/test_hslm_15m.py runs
every train A1..A10 and holds the largest deck acceleration of them all (value, train, speed) to the
independent solution of tests/assessment/hslm_reference.py. h_opensees_gap_pier is SLOW too: by default
tests/opensees/test_nonlinear.py runs the same file's OpenSees route against the same OpenSees-alone
solution (tests/opensees/reference.py), holding both its [[reference]] minima to their tolerance (and the
whole histories to 1e-6 relative L2), and checks that the file's [[reference]] tables are those.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import orchestrator as vbi
from orchestrator.references.checks import statistic
from orchestrator.references.monolithic import solve_monolithic
from scripts.record_monolithic import CHECK_RTOL, largest_difference, scenario_digest, with_monolithic_references
from tests.session_dirs import session_folder

from . import independent

ROOT = Path(__file__).resolve().parents[2]
SCENARIOS = sorted((ROOT / "scenarios").glob("*.toml"))
#: Too long for CI (minutes each); run with --run-slow, their monolithic references solved in the test.
LONG: set[str] = {"e2_ice3_eight_coaches_slow"}
#: Run with --run-slow only: the long ones, d_hslm_a10's route with the other trains, and the OpenSees
#: scenario that tests/opensees/test_nonlinear.py runs against its references (see above).
SLOW: set[str] = LONG | {f"d_hslm_a{k}" for k in range(1, 10)} | {"h_opensees_gap_pier"}
#: The stored monolithic references (scripts/record_monolithic.py).
DATA = Path(__file__).resolve().parent / "data" / "monolithic"


def params():
    for p in SCENARIOS:
        marks = [pytest.mark.slow] if p.stem in SLOW else []
        yield pytest.param(p, id=p.stem, marks=marks)


def relative_l2(got: np.ndarray, ref: np.ndarray) -> float:
    return float(np.linalg.norm(got - ref) / np.linalg.norm(ref))


def independent_moving_force(scenario, times: np.ndarray, name: str) -> dict[str, np.ndarray]:
    """The analytic-mode solution for a single simply supported span under moving forces: ``uz``
    and ``az`` of monitor ``name``."""
    b, v = scenario.bridge, scenario.vehicle
    assert b.type == "beam" and len(b.spans) == 1, "modal_moving_force needs a single simply supported span"
    mon = next(m for m in b.monitors if m.name == name)
    if v.type == "hslm":
        offsets, forces = independent.hslm_axles(dict(v.parameters)["train"])
    else:
        offsets, forces = np.array(dict(v.parameters)["offsets"]), -np.array(dict(v.parameters)["loads"])
    n_modes = vbi_bridge_modes(b)
    uz, az = independent.modal_moving_forces(b.spans[0], b.EI[0], b.mass_per_length[0], b.damping.ratio, n_modes,
                                             v.speed, offsets, forces, times, mon.s, start=v.start)
    return {"uz": uz, "az": az}


def independent_bending_torsion(scenario, times: np.ndarray, quantity: str) -> np.ndarray:
    """The closed-form bending-torsion solution of a single fork-supported span under moving forces."""
    b, v = scenario.bridge, scenario.vehicle
    assert b.type == "beam" and len(b.spans) == 1 and b.GJ and b.max_frequency, \
        "modal_bending_torsion needs one simply supported span with GJ and max_frequency"
    _, name, what = quantity.split(".")
    mon = next(m for m in b.monitors if m.name == name)
    par = dict(v.parameters)
    offsets, forces = np.array(par["offsets"], dtype=float), np.array(par["loads"], dtype=float)
    lanes = np.array([b.path_offsets[p - 1] for p in v.contact_paths], dtype=float)
    uz, twist = independent.modal_bending_torsion(
        b.spans[0], b.EI[0], b.mass_per_length[0], b.GJ[0], b.polar_mass_moment[0], b.max_frequency, v.speed,
        v.start - offsets, lanes, forces, times, mon.s, b.path_offsets[mon.path - 1])
    return {"uz": uz, "twist": twist}[what]


def monolithic_reference(path: Path, scenario, times: np.ndarray) -> dict[str, np.ndarray]:
    """The monolithic solution at ``times``: stored by scripts/record_monolithic.py, or solved.

    A long scenario solves it here; the others use the stored file, which must be of the
    same scenario file and the same time grid (a stale record fails, naming the script).
    """
    if path.stem in LONG:
        return solve_monolithic(scenario, times)
    record = DATA / f"{path.stem}.npz"
    fix = f"run `python scripts/record_monolithic.py {path.stem}`"
    assert record.is_file(), f"{path.name} has a monolithic reference but no stored solution {record}; {fix}"
    with np.load(record) as ref:
        assert str(ref["scenario_sha256"]) == scenario_digest(path), \
            f"{record.name} was solved for another version of {path.name}; {fix}"
        assert ref["time"].shape == times.shape and np.allclose(ref["time"], times, rtol=0, atol=1e-12), \
            f"{record.name} was solved at other communication times than this run's; {fix}"
        return {q: ref[q] for q in ref.files if q not in ("time", "scenario_sha256")}


def vbi_bridge_modes(spec) -> int:
    from bridge_fmu.build import modal_model
    return modal_model(spec).n_modes


@pytest.mark.parametrize("path", list(params()))
def test_scenario(path: Path, tmp_path: Path, tmp_path_factory):
    scenario = vbi.load_scenario(path)
    assert scenario.reference, f"{path.name} has no [[reference]]"
    if scenario.bridge.type == "opensees":
        from tests.opensees.conftest import _missing
        if _missing():
            pytest.skip(_missing())
    # as `vbi run` would, without the plot (seconds per scenario; test_cli draws plots)
    opts = dataclasses.replace(vbi.run_options(scenario, output_dir=tmp_path), plot=False)
    # the session's FMU folder of the scenario files, shared with tests/native/test_backend_scenarios.py
    fmus = session_folder(tmp_path_factory, "scenario_fmus")
    result = vbi.Orchestrator(vbi.to_system(scenario, fmus), opts, source=scenario.source).run()
    assert (tmp_path / "results.csv").is_file() and (tmp_path / "summary.json").is_file()
    report = []
    mono = alone = None
    moving = {}     # the independent moving-force solution of each monitor (uz and az: one solve)
    for ref in scenario.reference:
        series = result[ref.quantity]
        if ref.method is None:
            got = ref.value(result.time, series)
            report.append((ref.quantity, ref.statistic, got, ref.expected))
            assert ref.holds(got, ref.expected), f"{ref.quantity} {ref.statistic} = {got!r}, " \
                f"expected {ref.expected!r} within {ref.tolerance} ({ref.source})"
        elif ref.method == "monolithic":
            mono = mono or monolithic_reference(path, scenario, result.time)
            err = relative_l2(series, mono[ref.quantity])
            report.append((ref.quantity, "L2 vs monolithic", err, ref.tolerance))
            assert err <= ref.tolerance, f"relative L2 error {err:.3g} > {ref.tolerance} ({ref.source})"
        elif ref.method == "modal_moving_force":
            _, name, what = ref.quantity.split(".")
            if name not in moving:
                moving[name] = independent_moving_force(scenario, result.time, name)
            ind = moving[name][what]
            got, exp = ref.value(result.time, series), statistic(ref.statistic, result.time, ind)
            report.append((ref.quantity, ref.statistic, got, exp))
            assert ref.holds(got, exp), f"{ref.quantity} {ref.statistic} = {got!r}, independent {exp!r}"
            if ref.limit is not None:
                # the verdict on the code limit must agree with the independent solution's
                assert (got <= ref.limit) == (exp <= ref.limit) or abs(exp - ref.limit) <= ref.tolerance * ref.limit
        elif ref.method == "opensees_alone":
            from tests.opensees.reference import scenario_alone
            alone = alone or scenario_alone(scenario, [r.quantity for r in scenario.reference
                                                       if r.method == "opensees_alone"])
            t_ref, ind = alone[0], alone[1][ref.quantity]
            got, exp = ref.value(result.time, series), statistic(ref.statistic, t_ref, ind)
            report.append((ref.quantity, ref.statistic, got, exp))
            assert ref.holds(got, exp), f"{ref.quantity} {ref.statistic} = {got!r}, OpenSees alone {exp!r}"
        elif ref.method == "modal_bending_torsion":
            err = relative_l2(series, independent_bending_torsion(scenario, result.time, ref.quantity))
            report.append((ref.quantity, "L2 vs closed-form bending-torsion", err, ref.tolerance))
            assert err <= ref.tolerance, f"relative L2 error {err:.3g} > {ref.tolerance} ({ref.source})"
        else:
            pytest.fail(f"unknown reference method {ref.method}")
    print(f"\n{path.name}: " + "; ".join(f"{q} {s}: {g:.6g} (ref {e:.6g})" for q, s, g, e in report))


@pytest.mark.slow
@pytest.mark.parametrize("path", [pytest.param(p, id=p.stem) for p in with_monolithic_references()
                                  if p.stem not in LONG])
def test_stored_monolithic_reference_is_the_solution(path: Path):
    """The stored monolithic solution is what solve_monolithic gives today (minutes each: --run-slow)."""
    scenario = vbi.load_scenario(path)
    with np.load(DATA / f"{path.stem}.npz") as ref:
        fresh = solve_monolithic(scenario, ref["time"])
        for q in ref.files:
            if q not in ("time", "scenario_sha256"):
                assert largest_difference(ref[q], np.asarray(fresh[q])) <= CHECK_RTOL, q
