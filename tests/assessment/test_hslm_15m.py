"""The acceptance case of ``vbi assess``: HSLM-A over a 15 m simply supported prestressed bridge.

EI 1.508e10 N m^2, 15 t/m (n0 = 7.00 Hz), ballasted, line speed 300 km/h, no bounds:
damping 1.35 % (Table 6.6) + 0.653 % (additional damping at 15 m) = 2.00 %; modes up to
max(30, 1.5 x 7, 63) = 63 Hz (three); the maximum deck acceleration of HSLM-A1..A10 against an
independent modal solution (exact sine modes, the same damping: tests/assessment/hslm_reference.py).

The default run covers 320 .. 360 km/h on the assessment's default coarse grid (speeds 1 + 2 zeta
apart, one per half-power band of a resonance: 320, 332.8, 346.1, 360 km/h; 65 runs, the 10 km/h
grid took 71) refined to 1.25 km/h: the second resonances n0 D / 2 of A9 and A10 (328, 340 km/h)
lie there, and the slow variant, over the whole range from 40 m/s on that grid, shows that the
maximum over all speeds is there.
"""

from __future__ import annotations

import concurrent.futures as cf
import hashlib
import inspect
import json
from pathlib import Path

import numpy as np
import pytest
from scipy.optimize import minimize_scalar

from orchestrator.assessment.run import assess
from tests.assessment import report_checks
from tests.assessment.hslm_reference import HSLM_A, assessed_beam, envelope

L, EI, MU = 15.0, 1.508e10, 15000.0
BRIDGE = assessed_beam(L, EI, MU)
DECK = np.linspace(0.0, L, 21)[1:-1]       # the reference reads the deck at every L / 20
#: The default run's speeds (km/h), and its reference as scripts/record_hslm_reference.py stored it.
WINDOW_KMH = (320.0, 360.0)
STORED = Path(__file__).parent / "data" / "hslm_15m_window_reference.json"


def reference(zeta: float, lo_kmh: float, hi_kmh: float, trains=tuple(HSLM_A)) -> tuple[float, str, float]:
    """The largest deck acceleration over HSLM-A1..A10 and speeds lo .. hi (km/h): a 2.5 km/h scan of
    every train, then the best speed to 0.02 km/h (bounded scalar search between the scan's
    neighbours) of every train whose scan comes within 10 % of the best one."""
    grid = np.arange(lo_kmh, hi_kmh + 1e-9, 2.5)
    curves = {train: envelope(train, grid / 3.6, L, EI, MU, zeta, 3, DECK, dx=0.02) for train in trains}
    top = max(c.max() for c in curves.values())
    best = (-1.0, "", 0.0)
    for train, curve in curves.items():
        if curve.max() < 0.9 * top:
            continue
        k = int(np.argmax(curve))
        a, b = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        res = minimize_scalar(lambda v, t=train: -envelope(t, np.array([v / 3.6]), L, EI, MU, zeta, 3, DECK, 0.02)[0],
                              bounds=(a, b), method="bounded", options={"xatol": 0.02})
        value, speed = max((-res.fun, res.x), (curve[k], grid[k]))
        if value > best[0]:
            best = (value, train, speed)
    return best


def reference_code_hash() -> str:
    """SHA-256 of the reference's code: tests/assessment/hslm_reference.py and :func:`reference`."""
    code = Path(__file__).with_name("hslm_reference.py").read_bytes() + inspect.getsource(reference).encode()
    return hashlib.sha256(code + repr((L, EI, MU, DECK.tolist())).encode()).hexdigest()


def stored_window_reference(zeta: float) -> tuple[float, str, float]:
    """The window's reference as stored: checked to be of this damping and this reference code."""
    stored = json.loads(STORED.read_text())
    again = "python scripts/record_hslm_reference.py"
    assert stored["code_sha256"] == reference_code_hash(), f"the reference's code changed: {again}"
    assert tuple(stored["speeds_kmh"]) == WINDOW_KMH, f"the window changed: {again}"
    assert zeta == pytest.approx(stored["damping_ratio"], rel=1e-12), f"the damping changed: {again}"
    return stored["value"], stored["train"], stored["speed_kmh"]


def _assess(tmp_path, fmu_cache, extra: str):
    path = tmp_path / "hslm15.toml"
    path.write_text(BRIDGE + extra)
    with cf.ThreadPoolExecutor(1) as executor:     # in-process: the sweep's worker function, one at a time
        report = assess(path, tmp_path / "out", executor, fmu_cache)
    assert json.loads((tmp_path / "out" / "assessment.json").read_text()) == json.loads(json.dumps(report))
    return report


def _check_against_reference(report: dict, lo_kmh: float, hi_kmh: float, stored: bool = False) -> None:
    assert report["damping_ratio"] == pytest.approx(0.0135 + 0.006527, abs=2e-6)
    assert round(100 * report["damping_ratio"], 2) == 2.00
    bound = report["bounds"][0]
    assert bound["frequencies_hz"][0] == pytest.approx(7.00, abs=0.005)
    assert bound["cutoff_hz"] == pytest.approx(bound["frequencies_hz"][2])      # n3 = 63 Hz governs
    assert bound["kept_modes"] == 3 and bound["frequencies_hz"][3] > bound["cutoff_hz"]
    acc = next(c for c in report["checks"] if "acceleration" in c["name"])
    value, train, speed = (stored_window_reference(report["damping_ratio"]) if stored
                           else reference(report["damping_ratio"], lo_kmh, hi_kmh))
    assert acc["value"] == pytest.approx(value, rel=0.02)
    assert acc["train"] == train
    assert abs(acc["speed_kmh"] - speed) <= report["speeds"]["refined_step_kmh"] + 1e-9
    assert acc["limit"] == 3.5
    assert acc["verdict"] == ("fail" if value > 3.5 else "pass") == "fail"
    assert report["figure_6_9"]["dynamic_analysis_required"] is True


@pytest.fixture(scope="module")
def window(tmp_path_factory, fmu_cache):
    """The default run's assessment (also the page tests/assessment/report_checks.py opens in Chromium)."""
    d = tmp_path_factory.mktemp("hslm15")
    report = _assess(d, fmu_cache, 'min_speed = "320kmh"\nrefined_step = "1.25kmh"\ntrains = ["FT3"]\n')
    assert report["speeds"]["coarse_ratio"] is not None           # the default grid, 1 + 2 zeta
    return report, d / "out" / "report.html"


def test_hslm_a_15m_window(window):
    """Against the independent maximum over the window as scripts/record_hslm_reference.py stored it
    (test_the_stored_window_reference_is_the_reference computes it again, --run-slow)."""
    _check_against_reference(window[0], *WINDOW_KMH, stored=True)


@pytest.mark.slow
def test_the_stored_window_reference_is_the_reference():
    stored = json.loads(STORED.read_text())
    value, train, speed = reference(stored["damping_ratio"], *WINDOW_KMH)
    assert stored_window_reference(stored["damping_ratio"]) == (pytest.approx(value, rel=1e-9), train,
                                                                pytest.approx(speed, abs=1e-6))


def test_a_named_train_runs_beside_hslm(window):
    """Fatigue train type 3 (a high-speed train of EN 1991-2 Annex D) as moving forces: its largest deck
    acceleration on its own coarse grid against the modal solution (same axles, independent dynamics);
    within 2 %, of which the reference's sampling at the product's monitors and step is 0.2 .. 0.4 %."""
    report = window[0]
    assert report["trains"][-1] == "FT3"
    curve = np.array(report["bounds"][0]["curves"]["FT3"])            # km/h, m/s^2
    coarse = curve[np.isin(np.round(curve[:, 0], 6), np.round(report["speeds"]["coarse_grid_kmh"], 6))]
    ref = envelope("FT3", coarse[:, 0] / 3.6, L, EI, MU, report["damping_ratio"], 3, DECK, dx=0.02)
    assert np.allclose(coarse[:, 1], ref, rtol=0.02)


def test_report_is_self_contained(window):
    report_checks.self_contained(*window)


def test_report_renders_in_chromium(window):
    report_checks.renders_in_chromium(*window)


@pytest.mark.slow
def test_hslm_a_15m_whole_range(tmp_path, fmu_cache):
    report = _assess(tmp_path, fmu_cache, "")
    assert report["speeds"]["min_kmh"] == pytest.approx(144.0)
    _check_against_reference(report, 144.0, 360.0)      # solved here
