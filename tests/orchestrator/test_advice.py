"""Warnings of issue 14, item 4: modes beyond the model, a vehicle that never reaches the bridge."""

from __future__ import annotations

from pathlib import Path

from orchestrator.scenarios.advice import entry_time, scenario_warnings
from orchestrator.scenarios.parse import load_scenario
from orchestrator.scenarios.systems import run_options
from tests.orchestrator.issue14 import issue14_case


def case(modes, start, acc, stop) -> str:
    return issue14_case("advice", "1e6", modes=modes, vehicle=f"start = {start}\nacceleration = {acc}", run=stop)


def load(tmp_path: Path, modes=5, start=0.0, acc=0.0, stop=""):
    p = tmp_path / "a.toml"
    p.write_text(case(modes, start, acc, stop))
    return load_scenario(p)


def test_a_plain_scenario_has_no_warning(tmp_path):
    sc = load(tmp_path)
    assert scenario_warnings(sc, run_options(sc).stop_time) == []


def test_modes_beyond_the_model_are_warned_with_the_count_kept(tmp_path, capsys):
    sc = load(tmp_path, modes=500)
    (w,) = scenario_warnings(sc, run_options(sc).stop_time)  # run_options also prints it
    assert "bridge.modes = 500" in w and "20 degrees of freedom" in w and "elements_per_span" in w
    assert "vbi: warning: bridge.modes = 500" in capsys.readouterr().err


def test_a_vehicle_that_never_reaches_the_bridge_is_warned(tmp_path):
    sc = load(tmp_path, start=-100.0, stop="stop_time = 0.5")
    assert entry_time(sc.vehicle) == 100.0 / 30.0
    (w,) = scenario_warnings(sc, 0.5)
    assert "reaches the bridge at t = 3.33333 s" in w and "run.stop_time = 0.5 s" in w
    sc = load(tmp_path, start=-500.0, acc=-1.0, stop="stop_time = 0.5")  # stops after 450 m: never
    assert entry_time(sc.vehicle) is None and "never" in scenario_warnings(sc, 0.5)[0]
    assert scenario_warnings(load(tmp_path, start=-10.0, stop="stop_time = 0.5"), 0.5) == []


def test_a_bad_stop_time_is_reported_once_not_also_as_missing(tmp_path):
    import pytest

    from vbi_common.errors import ScenarioError

    with pytest.raises(ScenarioError) as e:  # brakes to rest on the deck: no default stop time exists
        load(tmp_path, acc=-100.0, stop="stop_time = -1")
    assert "must be > 0 s, got -1" in str(e.value) and "required here" not in str(e.value)
    with pytest.raises(ScenarioError, match="required here"):
        load(tmp_path, acc=-100.0)
