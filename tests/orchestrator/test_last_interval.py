"""stop_time need not be a whole number of steps: the last interval is shorter, ends exactly
at stop_time and is recorded (the iterative run's history is held to its golden record:
test_golden.py, last_interval_iterative)."""

from __future__ import annotations

from pathlib import Path

import pytest

import orchestrator as vbi
from orchestrator.scenarios.parse import load_scenario
from tests.orchestrator.issue14 import issue14_case


def case(scheme: str, stop: str) -> str:
    return issue14_case("last interval", "1e6", coupling=f'step = 1e-3\nscheme = "{scheme}"',
                        run=f"stop_time = {stop}\noutput_interval = 2e-3")


def run(tmp_path: Path, stop: str, scheme: str):
    p = tmp_path / f"{stop}_{scheme}.toml"
    p.write_text(case(scheme, stop))
    return vbi.run_scenario(load_scenario(p))


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel", "iterative"])
def test_the_run_ends_exactly_at_stop_time(tmp_path, scheme):
    r = run(tmp_path, "0.3675", scheme)
    assert r.steps == 368 and r.time[-1] == 0.3675 and r.summary()["end_time"] == 0.3675
    assert r.time[-2] == pytest.approx(0.366) and r.time.size == 184 + 1
    assert r["contact[1].s"][-1] == pytest.approx(30.0 * 0.3675, rel=1e-14)  # the vehicle's clock landed there
    # up to the last whole step, the same history as a run that stops at 0.366 s
    whole = run(tmp_path, "0.366", scheme)
    assert whole.time.size == r.time.size - 1
    for c in whole.columns:
        assert whole[c].tobytes() == r[c][:-1].tobytes(), c
