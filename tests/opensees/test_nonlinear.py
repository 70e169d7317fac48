"""The nonlinear scenario: a deck that sags into a pier bearing with a clearance.

Acceptance: the OpenSees route within 0.5 % of OpenSees run alone with the same
moving forces (tests/opensees/reference.py); the linear routes on the same model file
(modal, full: the gap open) visibly differ. These are the scenario file's [[reference]] tables
(checked here), which tests/scenarios/test_scenarios.py runs the file against only with --run-slow.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import orchestrator as vbi

from .reference import moving_forces_alone

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "h_opensees_gap_pier.toml"
POINTS = {"mid": 12.5, "quarter": 6.25}


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("gap")
    text = SCENARIO.read_text(encoding="utf-8").replace('model = "opensees/', f'model = "{SCENARIO.parent}/opensees/')
    out = {}
    for route in ("opensees", "modal", "full"):
        t = text.replace('route = "opensees"', f'route = "{route}"')
        if route != "opensees":
            t = t.replace("[bridge.opensees]\n", "").replace('integrator = "newmark"\n', "").replace(
                'algorithm = "Newton"\n', "").replace("tolerance = 1e-12\n", "", 1)
        f = tmp / f"{route}.toml"
        f.write_text(t, encoding="utf-8")
        out[route] = vbi.run_scenario(f, cache_dir=tmp / "fmus")      # no result files: the test reads the arrays
    sc = vbi.load_scenario(SCENARIO)
    p = dict(sc.vehicle.parameters)
    out["alone"] = moving_forces_alone(sc.bridge.model, p["loads"], p["offsets"], sc.vehicle.speed, sc.vehicle.start,
                                       sc.coupling.step, sc.run.stop_time, list(POINTS.values()))
    return out


def test_opensees_route_matches_opensees_alone(runs):
    time, alone = runs["alone"]
    res = runs["opensees"]
    assert np.allclose(res.time, time, rtol=0, atol=1e-12)
    for j, name in enumerate(POINTS):
        got, ref = res[f"monitor.{name}.uz"], alone[:, j]
        assert abs(got.min() - ref.min()) <= 5e-3 * abs(ref.min()), (name, got.min(), ref.min())
        assert np.linalg.norm(got - ref) <= 1e-6 * np.linalg.norm(ref), name
    assert alone[:, 0].min() < -0.5e-3          # the deck did close the 0.5 mm gap to the pier


def test_the_scenario_file_s_references_are_the_ones_checked_here():
    """Its [[reference]] tables: the minima of the POINTS' deflections against OpenSees alone, at most
    the 0.5 % of test_opensees_route_matches_opensees_alone (so that its default run holds them)."""
    refs = vbi.load_scenario(SCENARIO).reference
    assert sorted(r.quantity for r in refs) == sorted(f"monitor.{name}.uz" for name in POINTS)
    for r in refs:
        assert (r.method, r.statistic, r.tolerance_kind) == ("opensees_alone", "min", "relative"), r
        assert r.tolerance >= 5e-3, r


def test_the_linear_routes_visibly_differ(runs):
    nonlinear = runs["opensees"]["monitor.mid.uz"].min()
    modal, full = runs["modal"]["monitor.mid.uz"].min(), runs["full"]["monitor.mid.uz"].min()
    assert full == pytest.approx(modal, rel=5e-3)                    # the two linear routes agree
    assert modal < 2.5 * nonlinear                                  # and sag far more: the gap stays open to them
