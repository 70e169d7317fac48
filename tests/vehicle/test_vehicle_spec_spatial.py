"""Scenario validation of the issue-16 vehicle keys: left and right wheels, heights,
horizontal forces, profile tracks, paths by name or side; and the text of their errors."""

from pathlib import Path

import pytest

import orchestrator as vbi
from vbi_common.errors import ProblemCollector
from vehicle_fmu.build import build_vehicle_fmu, vehicle_build_key
from vehicle_fmu.spec.vehicle import load_vehicle, parse_vehicle

FULL = dict(type="full_car", speed=15.0, body_mass=1200.0, pitch_inertia=1800.0, roll_inertia=450.0, wheelbase=2.6,
            cg_offset=1.1, track_width=1.5, wheel_mass=20.0, suspension_stiffness=1.1e4, tyre_stiffness=1e5)
TRUCK = dict(type="truck", speed=10.0, body_mass=2e4, pitch_inertia=1.2e5, axle_offsets=[0.0, 4.0, 5.3],
             cg_offset=2.5, wheel_mass=800.0, suspension_stiffness=8e5, tyre_stiffness=3e6)


def problems_of(table):
    pc = ProblemCollector("scenario.toml")
    spec = parse_vehicle(table, pc, base_dir=Path("."))
    return spec, [str(p) for p in pc.problems]


def test_full_car_spec():
    spec = load_vehicle(dict(FULL, cg_height=0.5, horizontal_forces=True, paths={"left": 2, "right": 1},
                             irregularity_tracks="independent"))
    assert spec.n_contacts == 4 and spec.contact_paths == (2, 1, 2, 1)
    assert spec.horizontal_forces and spec.irregularity_tracks == "independent"
    assert spec.model.load_transfer and spec.model.dof_names[2] == "body.roll"
    # the new keys are structural: they change the build key
    plain = load_vehicle(dict(FULL, paths={"left": 2, "right": 1}))
    assert vehicle_build_key(spec) != vehicle_build_key(plain)


@pytest.mark.parametrize("table, expected", [
    ({k: v for k, v in FULL.items() if k != "track_width"},
     ["vehicle.track_width: required key is missing (a number in m)"]),
    (dict(TRUCK, roll_inertia=3e4), ["vehicle.roll_inertia: a roll inertia needs track_width (left and right wheels)"]),
    (dict(TRUCK, track_width=2.0), ["vehicle.roll_inertia: required key is missing (a number in kg m^2)"]),
    (dict(FULL, type="half_car", wheel_mass=[40.0, 35.0]),
     ['vehicle.track_width: a half car is planar; type = "full_car" has left and right wheels',
      "vehicle.roll_inertia: unknown key (value 450.0); allowed here: ["]),
    (dict(TRUCK, track_width=2.0, roll_inertia=3e4, tyre_stiffness=[3e6] * 5),
     ["vehicle.tyre_stiffness: expected 3 values (one per axle) or 6 (one per wheel: axle 1 left, axle 1 right, ...), "
      "got 5"]),
    (dict(type="rail_car", preset="ice3", speed=20.0, contact="rigid", track_width=1.5, body_roll_inertia=1e5,
          bogie_roll_inertia=2e3, wheelset_roll_inertia=1e3),
     ['vehicle.contact: left and right wheels (track_width) need contact = "hertz"; rigid contact is planar only']),
    (dict(type="rail_car", preset="ice3", speed=20.0, body_roll_inertia=1e5),
     ["vehicle.body_roll_inertia: needs track_width (left and right wheels)"]),
    (dict(TRUCK, cg_height=-1.0), ["vehicle.cg_height: must be >= 0 m, got -1.0"]),
    (dict(TRUCK, horizontal_forces="yes"), ["vehicle.horizontal_forces: expected true or false, got 'yes'"]),
    (dict(TRUCK, irregularity_tracks="per_wheel"),
     ["vehicle.irregularity_tracks: unknown irregularity_tracks mode 'per_wheel'; expected one of "
      "['identical', 'independent']"]),
    (dict(TRUCK, paths={"left": 1, "right": 2}),
     ["vehicle.paths: paths by side need left and right wheels (track_width); "
      "this truck has contacts on its centre line"]),
    (dict(FULL, paths={"left": 1, "middle": 2}),
     ["vehicle.paths: a table of paths needs exactly the keys left and right, got ['left', 'middle']"]),
    (dict(FULL, paths=[1, "left", 0, 2]),
     ["vehicle.paths: expected a list of path indices >= 1 or path names, one per contact, or a table "
      "{left = ..., right = ...}, got [1, 'left', 0, 2]"]),
])
def test_bad_keys_name_key_and_value(table, expected):
    spec, probs = problems_of(table)
    assert spec is None
    assert len(probs) == len(expected), probs
    for got, want in zip(probs, expected):
        assert got.startswith(want), (got, want)


def test_a_moving_force_without_gravity_has_no_mass_to_brake():
    pc = ProblemCollector("scenario.toml")
    spec = parse_vehicle(dict(type="moving_force", speed=10.0, loads=[-1e5], offsets=[0.0], horizontal_forces=True),
                         pc, gravity=0.0)
    assert spec is None
    assert [str(p) for p in pc.problems] == ["vehicle.horizontal_forces: the moving_force has no mass to brake "
                                             "(gravity 0.0 m/s^2)"]


SCENARIO = """
[bridge]
type = "beam"
spans = [20.0]
EI = 1.2e10
mass_per_length = 9000.0
GJ = 6.0e9
polar_mass_moment = 1.5e4
elements_per_span = 10
modes = 4

[[bridge.path]]
name = "left"
offset = 1.0

[[bridge.path]]
{second}

[vehicle]
type = "full_car"
speed = 15.0
body_mass = 1200.0
pitch_inertia = 1800.0
roll_inertia = 450.0
wheelbase = 2.6
cg_offset = 1.1
track_width = 1.5
wheel_mass = 20.0
suspension_stiffness = 1.1e4
tyre_stiffness = 1e5
{paths}
"""


def test_path_names_resolve_against_the_bridge(tmp_path):
    sc = vbi.parse_scenario_text(SCENARIO.format(second='name = "right"\noffset = -0.5',
                                                 paths='paths = { left = "left", right = "right" }'))
    assert sc.vehicle.contact_paths == (1, 2, 1, 2)
    # unnamed paths are path1, path2, ...; names and indices mix
    sc = vbi.parse_scenario_text(SCENARIO.format(second="offset = -0.5", paths='paths = ["left", "path2", 1, 2]'))
    assert sc.vehicle.contact_paths == (1, 2, 1, 2)
    with pytest.raises(vbi.ScenarioError) as e:
        vbi.parse_scenario_text(SCENARIO.format(second='name = "right"\noffset = -0.5',
                                                paths='paths = { left = "left", right = "rigth" }'))
    assert "vehicle.paths: contact 2 runs on path 'rigth', but the bridge's paths are ['left', 'right']" in str(e.value)
    # an FMU is never built on names
    spec = load_vehicle(dict(FULL, paths={"left": "left", "right": "right"}))
    with pytest.raises(ValueError, match="resolve them against the bridge's paths first"):
        build_vehicle_fmu(spec, tmp_path, backend="python")
