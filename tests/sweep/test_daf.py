"""The DAF column against REFERENCES.md R1 (moving constant force, undamped simply supported beam).

alpha = v / (2 f1 L); midspan DAF 1.411 (0.3), 1.705 (0.5), 1.548 (1.0) from Fryba's
series with 199 modes. The static sag of the sweep comes from the same kept modes as
the run (here 8); for a point load at midspan it is the closed form P L^3 / (48 EI)
within 0.1 %.
"""

from __future__ import annotations

import math

import pytest

from orchestrator.cli.main import main
from orchestrator.sweeps.table import read_table

MOVING_FORCE = """\
name = "sweep test: one moving force over a 10 m beam (R1)"

[bridge]
type = "beam"
spans = [10.0]
EI = 2.0e9
mass_per_length = 5000.0
elements_per_span = 20
modes = 8
damping_ratio = 0.0

[[bridge.monitor]]
name = "mid"
s = 5.0

[vehicle]
type = "moving_force"
speed = 50.0
loads = [-1.0e5]
offsets = [0.0]

[coupling]
step = 1e-4
scheme = "jacobi"

[run]
output_interval = 1e-4
"""
R1 = {0.3: 1.411, 0.5: 1.705, 1.0: 1.548}


def test_daf_of_a_moving_force_matches_r1(tmp_path):
    f1 = math.pi / (2 * 10.0 ** 2) * math.sqrt(2.0e9 / 5000.0)
    speeds = {round(2 * f1 * 10.0 * a, 9): a for a in R1}
    path = tmp_path / "mf.toml"
    path.write_text(MOVING_FORCE)
    out = tmp_path / "out"
    assert main(["sweep", str(path), "--vary", "vehicle.speed=" + ",".join(map(str, speeds)),
                 "--out", str(out), "-q", "-j", "2"]) == 0
    rows = read_table(out / "sweep.csv")
    assert len(rows) == 3
    for row in rows:
        static = float(row["monitor.mid.uz_static"])
        assert static == pytest.approx(-1.0e5 * 10.0 ** 3 / (48 * 2.0e9), rel=1e-3)
        alpha = speeds[float(row["vehicle.speed"])]
        assert float(row["monitor.mid.DAF"]) == pytest.approx(R1[alpha], rel=2e-3), alpha
        assert row["deck.DAF"] == row["monitor.mid.DAF"]
    assert (out / "envelope.png").is_file()
