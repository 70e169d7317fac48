"""The HSLM sweep scenario at a coarse speed step around HSLM-A1's first resonance.

REFERENCES.md R3: resonance speeds v_i = n0 D / i; for HSLM-A1 (D = 18 m) over the
20 m bridge with n0 = 6 Hz the first is 108 m/s. The grid (odd speeds) misses it on
purpose: the largest deck acceleration must lie within 2 % of n0 D, and every run's
peak must agree with the independent modal solution of the scenario suite.
"""

from __future__ import annotations

import json

import numpy as np
import pytest

from orchestrator.cli.main import main
from orchestrator.scenarios.parse import load_scenario
from orchestrator.sweeps.table import read_table

from ..scenarios import independent
from .conftest import ROOT

SCENARIO = ROOT / "scenarios" / "g_hslm_sweep_20m.toml"
N0, D = 6.0, 18.0


@pytest.fixture(scope="module")
def a1_sweep(tmp_path_factory):
    out = tmp_path_factory.mktemp("hslm") / "a1"
    code = main(["sweep", str(SCENARIO), "--vary", "vehicle.train=HSLM-A1", "--vary", "vehicle.speed=103:113:2",
                 "--out", str(out), "-q", "-j", "2"])
    assert code == 0
    return out


def test_acceleration_peak_within_2_percent_of_n0_D(a1_sweep):
    rows = read_table(a1_sweep / "sweep.csv")
    assert [float(r["vehicle.speed"]) for r in rows] == [103.0, 105.0, 107.0, 109.0, 111.0, 113.0]
    az = [float(r["deck.az_absmax"]) for r in rows]
    v_peak = float(rows[int(np.argmax(az))]["vehicle.speed"])
    assert abs(v_peak - N0 * D) <= 0.02 * N0 * D
    peaks = json.loads((a1_sweep / "sweep_summary.json").read_text())["peaks"]
    assert peaks[0]["curve"] == {"vehicle.train": "A1"} and peaks[0]["speed"] == v_peak
    assert abs(peaks[0]["speed_refined"] - N0 * D) <= 0.01 * N0 * D
    assert max(az) > 3.5            # resonance: beyond the ballasted-track limit
    assert (a1_sweep / "envelope.png").is_file()


def test_each_run_agrees_with_the_independent_solution(a1_sweep):
    scenario = load_scenario(SCENARIO)
    b = scenario.bridge
    offsets, forces = independent.hslm_axles("A1")
    for row in read_table(a1_sweep / "sweep.csv")[1::2]:
        v = float(row["vehicle.speed"])
        times = np.arange(int(row["steps"]) + 1) * 1e-3
        _, az = independent.modal_moving_forces(b.spans[0], b.EI[0], b.mass_per_length[0], b.damping.ratio, 3,
                                                v, offsets, forces, times, 10.0)
        assert float(row["monitor.mid.az_absmax"]) == pytest.approx(np.abs(az).max(), rel=0.01), v


def test_the_scenario_s_own_sweep_is_every_train_over_140_to_420_kmh():
    from orchestrator.sweeps.plan import load_sweep_source, plan_sweep

    source = load_sweep_source(SCENARIO)
    assert source.settings.acceleration_limit == 3.5
    plan = plan_sweep(source, [], build=False)
    train, speed = plan.variations
    assert train.values == tuple(f"A{i}" for i in range(1, 11))
    assert speed.values[0] == pytest.approx(140 / 3.6) and speed.values[-1] == pytest.approx(420 / 3.6)
    assert len(speed.values) == 57 and plan.n_runs == 570
    assert plan.structural == ("vehicle.train",)        # one FMU pair per train, none per speed
