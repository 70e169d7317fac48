"""Issue 14, item 5: stop_time need not be a whole number of steps; the last interval is
shorter, ends exactly at stop_time and is recorded, in the compiled and the reference loop."""

from __future__ import annotations

from pathlib import Path

import pytest

import orchestrator as vbi
from orchestrator.cosim import native
from orchestrator.scenarios.parse import load_scenario

CASE = """name = "last interval"
[bridge]
type = "beam"
spans = [20.0]
EI = 1e10
mass_per_length = 8000.0
elements_per_span = 10
modes = 5
[[bridge.monitor]]
name = "mid"
s = 10.0
[vehicle]
type = "sprung_mass"
speed = 30.0
mass = 10000.0
stiffness = 1e6
[coupling]
step = 1e-3
scheme = "{scheme}"
[run]
stop_time = {stop}
output_interval = 2e-3
"""


def run(tmp_path: Path, stop: str, scheme: str, loop: str, monkeypatch):
    monkeypatch.setenv(native.ENV, loop)
    p = tmp_path / f"{stop}_{scheme}.toml"
    p.write_text(CASE.format(stop=stop, scheme=scheme))
    return vbi.run_scenario(load_scenario(p))


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel", "iterative"])
def test_the_run_ends_exactly_at_stop_time(tmp_path, monkeypatch, scheme):
    r = run(tmp_path, "0.3675", scheme, "compiled", monkeypatch)
    assert r.steps == 368 and r.time[-1] == 0.3675 and r.summary()["end_time"] == 0.3675
    assert r.time[-2] == pytest.approx(0.366) and r.time.size == 184 + 1
    assert r["contact[1].s"][-1] == pytest.approx(30.0 * 0.3675, rel=1e-14)  # the vehicle's clock landed there
    # up to the last whole step, the same history as a run that stops at 0.366 s
    whole = run(tmp_path, "0.366", scheme, "compiled", monkeypatch)
    assert whole.time.size == r.time.size - 1
    for c in whole.columns:
        assert whole[c].tobytes() == r[c][:-1].tobytes(), c
    if native.unavailable_reason() is not None:  # "compiled" ran the reference: comparing it would prove nothing
        pytest.skip(f"the compiled loop is not available: {native.unavailable_reason()}")
    ref = run(tmp_path, "0.3675", scheme, "reference", monkeypatch)
    for c in r.columns:
        assert r[c].tobytes() == ref[c].tobytes(), c
