"""Torque reactions ``support[i].Mx`` of fork supports (torsion beams with ``reactions = true``).

Reference: statics. A slowly moving vertical force F at lateral offset y on a simply
supported, fork-supported span applies the torque T = y F about +x; the forks take
-T (1 - s / L) and -T s / L (a torsion member held at both ends), and the vertical
reactions are those of the beam.

Quasi-static regime: the force crosses at 1 m/s, a speed parameter v / (2 f1 L) = 0.005
(f1 = 4.4 Hz bending, 12.6 Hz torsion, 5 % damping), so the response is statics to about
2 zeta v / (2 f1 L) = 5e-4. The exchange step (10 ms) does not set that regime: the force
moves 1 cm a step (1/60 of an element), the modal route steps in closed form and the full
route's average-acceleration Newmark rule is exact for statics. The deviations from statics
at the three checks are the same at 1 ms and 10 ms (4.7e-4 at most on every route).
"""

import copy

import pytest

import orchestrator as vbi
from orchestrator.scenarios.parse import parse_scenario

L, F, Y = 25.0, -1e5, 1.5
SLOW = {
    "bridge": {"type": "beam", "spans": [L], "EI": 3.0e10, "mass_per_length": 10000.0, "elements_per_span": 40,
               "GJ": 2.0e10, "polar_mass_moment": 5.0e4, "modes": 12, "damping_ratio": 0.05,
               "reactions": True, "path": [{"offset": Y}], "monitor": [{"name": "mid", "s": 12.5}]},
    "vehicle": {"type": "moving_force", "speed": 1.0, "loads": [F], "offsets": [0.0]},
    "coupling": {"step": 1e-2}, "run": {"stop_time": 20.0, "output_interval": 1e-2}}   # to the last check


@pytest.mark.parametrize("route, backend", [("modal", "native"), ("modal", "python"), ("full", "native")])
def test_fork_torques_of_a_slow_eccentric_force_follow_statics(tmp_path, route, backend):
    t = copy.deepcopy(SLOW)
    t["bridge"]["route"] = route
    t["run"]["backend"] = backend
    res = vbi.run_scenario(parse_scenario(t), cache_dir=tmp_path / "cache")
    T = Y * F
    for time in (5.0, 12.5, 20.0):
        j = int(round(time * 100))
        assert res.time[j] == pytest.approx(time, abs=1e-9)
        s = res["contact[1].s"][j]
        assert res["support[1].Mx"][j] == pytest.approx(-T * (1 - s / L), rel=0.01), time
        assert res["support[2].Mx"][j] == pytest.approx(-T * s / L, rel=0.01), time
        assert res["support[1].Rz"][j] + res["support[2].Rz"][j] == pytest.approx(-F, rel=0.01), time
