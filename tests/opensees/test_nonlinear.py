"""The nonlinear scenario: a deck that sags into a pier bearing with a clearance.

Acceptance: the OpenSees route within 0.5 % of OpenSees run alone with the same
moving forces (tests/opensees/reference.py; stored by scripts/record_opensees_alone.py, computed
again with --run-slow); the linear routes on the same model file
(modal, full: the gap open) visibly differ. These are the scenario file's [[reference]] tables
(checked here), which tests/scenarios/test_scenarios.py runs the file against only with --run-slow.
"""

from __future__ import annotations

import hashlib
from pathlib import Path

import numpy as np
import pytest

import orchestrator as vbi

ROOT = Path(__file__).resolve().parents[2]
SCENARIO = ROOT / "scenarios" / "h_opensees_gap_pier.toml"
POINTS = {"mid": 12.5, "quarter": 6.25}
#: OpenSees alone at POINTS, stored by scripts/record_opensees_alone.py.
ALONE = Path(__file__).resolve().parent / "data" / "gap_pier_alone.npz"


def alone_inputs_digest() -> str:
    """SHA-256 of what the OpenSees-alone histories are computed from: the scenario file, its model
    file, tests/opensees/reference.py, the points and the OpenSeesPy version."""
    from importlib.metadata import version

    model = vbi.load_scenario(SCENARIO).bridge.model
    parts = [SCENARIO.read_bytes(), Path(model).read_bytes(), Path(__file__).with_name("reference.py").read_bytes(),
             repr(sorted(POINTS.items())).encode(), version("openseespy").encode()]
    return hashlib.sha256(b"\0".join(parts)).hexdigest()


def stored_alone(strict: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """The stored histories; where they were computed from other inputs (another OpenSeesPy release
    installed, say) the strict check fails, else OpenSees alone runs again (the file is a cache)."""
    with np.load(ALONE) as z:
        if str(z["inputs_sha256"]) == alone_inputs_digest():
            return z["time"], z["uz"]
    assert not strict, f"{ALONE.name} was computed from other inputs: python scripts/record_opensees_alone.py"
    return _recorder().solve()


def _recorder():
    import importlib.util

    script = ROOT / "scripts" / "record_opensees_alone.py"
    spec = importlib.util.spec_from_file_location("record_opensees_alone", script)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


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
    out["alone"] = stored_alone(strict=False)   # OpenSees alone (test_the_stored_alone_run_is_opensees_alone)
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


@pytest.mark.slow
def test_the_stored_alone_run_is_opensees_alone():
    """data/gap_pier_alone.npz against OpenSees alone now (the default tests use the file)."""
    time, uz = _recorder().solve()
    stored_time, stored_uz = stored_alone()
    assert np.array_equal(time, stored_time)
    assert np.abs(uz - stored_uz).max() <= 1e-10 * np.abs(stored_uz).max()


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
