"""Scenario validation of the [vehicle] table: good tables and the text of bad-input errors."""

from pathlib import Path

import pytest

from vbi_common.errors import ProblemCollector, ScenarioError
from vehicle_fmu.build import vehicle_build_key, vehicle_parameters
from vehicle_fmu.spec.vehicle import check_contact_paths, load_vehicle, parse_vehicle

QC = dict(type="quarter_car", speed=10.0, body_mass=400.0, wheel_mass=40.0, suspension_stiffness=2e4,
          tyre_stiffness=2e5)


def problems_of(table, base_dir=Path(".")):
    pc = ProblemCollector("scenario.toml")
    spec = parse_vehicle(table, pc, base_dir=base_dir)
    return spec, [str(p) for p in pc.problems]


def test_interface_example_sprung_mass():
    spec = load_vehicle(dict(type="sprung_mass", speed=25.0, start=0.0, mass=5750.0, stiffness=1.595e6))
    assert (spec.type, spec.speed, spec.start, spec.acceleration) == ("sprung_mass", 25.0, 0.0, 0.0)
    assert spec.contact_paths == (1,) and spec.n_contacts == 1


def test_negative_mass_names_key_and_value():
    spec, probs = problems_of(dict(type="sprung_mass", speed=25.0, mass=-5750.0, stiffness=1.595e6))
    assert spec is None
    assert probs == ["vehicle.mass: must be > 0 kg, got -5750.0"]


def test_unknown_vehicle_type():
    spec, probs = problems_of(dict(type="hovercraft", speed=25.0))
    assert spec is None
    assert len(probs) == 1 and probs[0].startswith("vehicle.type: unknown vehicle type 'hovercraft'; expected one of")
    assert "'quarter_car'" in probs[0]


def test_roughness_class_z():
    spec, probs = problems_of(dict(QC, irregularity={"type": "iso8608", "class": "Z", "seed": 1}))
    assert spec is None
    assert probs == ["vehicle.irregularity.class: unknown ISO 8608 road class 'Z'; "
                     "expected one of ['A', 'B', 'C', 'D', 'E', 'F', 'G', 'H']"]


def test_axle_file_missing_column(tmp_path):
    (tmp_path / "axles.csv").write_text("offset,weight\n0,-100e3\n3.0,-100e3\n")
    spec, probs = problems_of(dict(type="moving_force", speed=30.0, axle_file="axles.csv"), tmp_path)
    assert spec is None
    assert len(probs) == 1
    assert probs[0].startswith("vehicle.axle_file: file ")
    assert "has no column 'Fz'" in probs[0] and "['offset', 'weight']" in probs[0]


def test_axle_file_good(tmp_path):
    (tmp_path / "axles.csv").write_text("# a real train\noffset,Fz\n0,-100e3\n3.0,-120e3\n9.5,-90e3\n")
    spec = load_vehicle(dict(type="moving_force", speed=30.0, axle_file="axles.csv"), base_dir=tmp_path)
    assert spec.n_contacts == 3
    assert list(spec.model.contact_load) == [100e3, 120e3, 90e3] and spec.contact_offsets == (0.0, 3.0, 9.5)
    assert spec.model.weight == 310e3


def test_moving_force_loads_are_fz():
    spec = load_vehicle(dict(type="moving_force", speed=25.0, loads=[-1e5, -1e5], offsets=[0.0, 3.0]))
    assert list(spec.model.contact_load) == [1e5, 1e5]
    _, probs = problems_of(dict(type="moving_force", speed=25.0, loads=[-1e5, 1e5], offsets=[0.0, 3.0]))
    assert probs == ["vehicle.loads[2]: a load is Fz, the force on the bridge (weight is negative, e.g. -170e3 N); "
                     "got 100000.0 > 0"]


def test_profile_csv_missing_column(tmp_path):
    (tmp_path / "road.csv").write_text("s,height\n0,0\n1,0.001\n")
    spec, probs = problems_of(dict(QC, irregularity={"type": "csv", "file": "road.csv"}), tmp_path)
    assert spec is None and "vehicle.irregularity.file" in probs[0] and "has no column 'z'" in probs[0]


def test_contact_on_a_path_the_bridge_does_not_have():
    from bridge_fmu.spec.bridge import parse_bridge
    pc = ProblemCollector()
    bridge = parse_bridge(dict(type="beam", spans=[25.0], EI=4.8654e10, mass_per_length=18358.0), pc)
    assert bridge is not None and not pc.problems
    spec = load_vehicle(dict(QC, path=2))
    check_contact_paths(spec, bridge.n_paths, pc)
    assert [str(p) for p in pc.problems] == [
        "vehicle.path: contact 1 runs on path 2, but the bridge has 1 path(s) (1..1)"]
    with pytest.raises(ScenarioError, match=r"vehicle\.path: contact 1 runs on path 2"):
        pc.raise_if_any()


def test_every_problem_listed_at_once():
    spec, probs = problems_of(dict(type="quarter_car", speed=-1.0, body_mass=0.0, wheel_mass="heavy",
                                   suspension_stiffness=2e4, colour="red"))
    keys = [p.split(":")[0] for p in probs]
    assert keys == ["vehicle.speed", "vehicle.body_mass", "vehicle.wheel_mass", "vehicle.tyre_stiffness",
                    "vehicle.colour"]
    assert "vehicle.speed: must be >= 0 m/s, got -1.0" in probs
    assert "vehicle.wheel_mass: expected a finite number in kg, got 'heavy'" in probs
    assert probs[3] == "vehicle.tyre_stiffness: required key is missing (a number in N/m)"
    assert probs[4].startswith("vehicle.colour: unknown key (value 'red')")


def test_per_axle_list_length_checked():
    spec, probs = problems_of(dict(type="truck", speed=10.0, body_mass=2e4, pitch_inertia=1e5,
                                   axle_offsets=[0.0, 3.5, 4.8], cg_offset=2.5, wheel_mass=700.0,
                                   suspension_stiffness=[1e6, 2e6], tyre_stiffness=3e6))
    assert probs == ["vehicle.suspension_stiffness: expected 3 values (one per axle), got 2: [1000000.0, 2000000.0]"]


def test_rail_preset_override_and_train():
    spec = load_vehicle(dict(type="train", preset="ice3", speed=80.0, cars=3, car_spacing=24.775,
                             hertz_constant=1.0e11, paths=[1] * 12))
    assert spec.n_contacts == 12 and spec.model.n_dofs == 30
    assert dict(spec.parameters)["hertz_constant"] == 1.0e11
    spec = load_vehicle(dict(type="train", preset="ice3", speed=80.0, cars=3, car_spacing=[24.775, 26.0]))
    assert spec.contact_offsets[4] == 24.775 and spec.contact_offsets[8] == 24.775 + 26.0
    _, probs = problems_of(dict(type="train", preset="ice3", speed=80.0, cars=3, car_spacing=[24.775, 12.0]))
    assert probs == ["vehicle.car_spacing: must exceed bogie_spacing + bogie_wheelbase = 19.875 m (leading wheelset "
                     "to leading wheelset), got [24.775, 12.0]"]
    _, probs = problems_of(dict(type="rail_car", speed=80.0, body_mass=4e4))
    assert "vehicle.bogie_mass: required key is missing (a number in kg)" in probs


def test_build_key_ignores_fmu_parameters():
    a = load_vehicle(dict(QC, speed=10.0, irregularity={"type": "iso8608", "class": "B", "seed": 1}))
    b = load_vehicle(dict(QC, speed=30.0, start=-20.0, irregularity={"type": "iso8608", "class": "B", "seed": 9}))
    c = load_vehicle(dict(QC, tyre_stiffness=3e5))
    assert vehicle_build_key(a) == vehicle_build_key(b) != vehicle_build_key(c)
    assert hash(a) != hash(b) and a == load_vehicle(dict(QC, speed=10.0, irregularity={"type": "iso8608",
                                                                                      "class": "B", "seed": 1}))
    assert vehicle_parameters(b) == {"speed": 30.0, "start": -20.0, "acceleration": 0.0, "irregularity.seed": 9}


def test_irregularity_components_and_seed_rules():
    spec, probs = problems_of(dict(QC, irregularity=[{"type": "iso8608", "class": "B", "seed": 1},
                                                     {"type": "fra", "class": 3, "seed": 2},
                                                     {"type": "ramp", "start": 5.0, "end": 4.0, "height": 0.01}]))
    assert spec is None
    assert "vehicle.irregularity[3].end: must be > start = 5.0 m, got 4.0" in probs
    assert any(p.startswith("vehicle.irregularity: random components must share one seed") for p in probs)
