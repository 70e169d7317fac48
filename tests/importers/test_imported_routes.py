"""An imported NASTRAN beam under the R1 moving force, through the modal and the full-order route."""

import pytest

import orchestrator as vbi
from tests.importers.nastran_beam import write_model

SCENARIO = """
[bridge]
type = "nastran"
op4 = "beam.op4"
bdf = "beam.bdf"
route = "{route}"
modes = 20

[[bridge.path]]
nodes = {nodes}

[[bridge.monitor]]
name = "mid"
s = 12.5

[vehicle]
type = "moving_force"
speed = 122.745471      # alpha = 0.6 on this beam (f1 = 4.0915 Hz)
start = 0.0
loads = [-100000.0]
offsets = [0.0]

[coupling]
step = 1e-3
scheme = "gauss-seidel"
extrapolation = 1

[run]
stop_time = 0.203         # the force leaves the 25 m path at 0.20367 s
output_interval = 1e-3
"""
#: REFERENCES.md R1: DAF 1.731 x P L^3 / (48 EI) at alpha = 0.6 (as scenarios/a_moving_force_alpha06.toml).
EXPECTED = -1.158142e-03


@pytest.mark.parametrize("route", ["modal", "full"])
def test_nastran_beam_meets_r1(tmp_path, route):
    d = write_model(tmp_path, 100)
    f = tmp_path / "s.toml"
    f.write_text(SCENARIO.format(route=route, nodes=d["ids"]))
    res = vbi.run_scenario(vbi.load_scenario(f), cache_dir=tmp_path / "cache")       # no result files: not read
    assert res["monitor.mid.uz"].min() == pytest.approx(EXPECTED, rel=0.005)
