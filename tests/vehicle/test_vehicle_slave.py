"""Tier 2: the pythonfmu slave class called directly in Python, without building an FMU."""

import shutil
import sys

import numpy as np
import pytest

from vbi_common import fmu_ports
from vehicle_fmu import build as vbuild
from vehicle_fmu.spec.vehicle import load_vehicle

G = 9.81
QC = dict(type="quarter_car", speed=10.0, start=0.0, body_mass=400.0, wheel_mass=40.0, suspension_stiffness=2.0e4,
          tyre_stiffness=2.0e5, suspension_damping=1500.0, tyre_damping=100.0)


@pytest.fixture(scope="module")
def slave_class(tmp_path_factory):
    src = tmp_path_factory.mktemp("slave_src")
    shutil.copy2(fmu_ports.__file__, src / "fmu_ports.py")
    shutil.copytree(vbuild.KERNELS, src / "vehicle_kernels", ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copy2(vbuild.SLAVE, src / "vehicle_slave.py")
    sys.path.insert(0, str(src))
    try:
        import vehicle_slave
        yield vehicle_slave.VbiVehicle
    finally:
        sys.path.remove(str(src))


def make(slave_class, tmp_path, table):
    spec = load_vehicle(table)
    fmu_ports.write_ports(str(tmp_path / fmu_ports.PORTS_FILE), vbuild.vehicle_ports(spec))
    (tmp_path / vbuild.DATA_FILE).write_bytes(vbuild.vehicle_data(spec))
    slave = slave_class(instance_name="vehicle", resources=str(tmp_path))
    slave.setup_experiment(0.0, None, None)
    slave.enter_initialization_mode()
    slave.exit_initialization_mode()
    return slave


def get(slave, *names):
    return slave.get_real([slave.port_index[n] for n in names])


def test_static_force_and_direct_feedthrough(slave_class, tmp_path):
    s = make(slave_class, tmp_path, QC)
    (Fz,) = get(s, "contact[1].Fz")
    assert Fz == pytest.approx(-440.0 * G, rel=1e-14)
    # a bridge deflection uz under the wheel compresses the tyre: F = F0 + k_t uz + c_t duz
    s.set_real([s.port_index["contact[1].uz"], s.port_index["contact[1].duz"]], [-1e-3, -0.02])
    (Fz,) = get(s, "contact[1].Fz")
    assert Fz == pytest.approx(-(440.0 * G - 2.0e5 * 1e-3 - 100.0 * 0.02), rel=1e-14)


def test_outputs_after_a_step_use_the_extrapolated_surface(slave_class, tmp_path):
    s = make(slave_class, tmp_path, QC)
    idx = [s.port_index[f"contact[1].{w}"] for w in ("uz", "duz", "dduz")]
    uz, duz, dduz, h = -1e-4, -2e-3, 0.5, 1e-3
    s.set_real(idx, [uz, duz, dduz])
    assert s.do_step(0.0, h)
    zw, vw = get(s, "wheel[1].z", "wheel[1].vz")
    x_flat_wheel = -440.0 * G / 2.0e5  # wheel position at flat equilibrium: tyre carries the total weight
    r_end = uz + duz * h + 0.5 * dduz * h * h
    F_expected = 2.0e5 * (r_end - (x_flat_wheel + zw)) + 100.0 * (duz + dduz * h - vw)
    (Fz,) = get(s, "contact[1].Fz")
    assert Fz == pytest.approx(-F_expected, rel=1e-12)
    # once the master sets new inputs, they describe the surface now
    s.set_real(idx, [uz, duz, dduz])
    (Fz,) = get(s, "contact[1].Fz")
    assert Fz == pytest.approx(-(2.0e5 * (uz - (x_flat_wheel + zw)) + 100.0 * (duz - vw)), rel=1e-12)


def test_step_at_the_wrong_time_fails(slave_class, tmp_path):
    s = make(slave_class, tmp_path, QC)
    assert s.do_step(0.0, 1e-3)
    assert not s.do_step(0.5, 1e-3)
    assert "but the vehicle state is at" in s.log_queue[-1].msg


def test_state_serialisation_round_trip_is_bit_exact(slave_class, tmp_path):
    s = make(slave_class, tmp_path, dict(QC, irregularity={"type": "iso8608", "class": "D", "seed": 5}))
    for i in range(50):
        s.do_step(i * 2e-3, 2e-3)
    blob = s._fmu_state_to_bytes(s._get_fmu_state())
    ref = []
    for i in range(50, 80):
        s.do_step(i * 2e-3, 2e-3)
        ref.append(get(s, "body.z", "contact[1].Fz", "body.az"))
    s._set_fmu_state(s._fmu_state_from_bytes(blob))
    again = []
    for i in range(50, 80):
        s.do_step(i * 2e-3, 2e-3)
        again.append(get(s, "body.z", "contact[1].Fz", "body.az"))
    assert np.array_equal(ref, again)


def test_moving_forces_and_braking(slave_class, tmp_path):
    s = make(slave_class, tmp_path, dict(type="moving_force", speed=20.0, start=5.0, acceleration=-4.0,
                                         loads=[-100e3, -80e3], offsets=[0.0, 3.0]))
    assert get(s, "contact[1].Fz", "contact[2].Fz") == [-100e3, -80e3]
    h = 0.01
    for i in range(700):  # stops after 5 s, 50 m further
        assert s.do_step(i * h, h)
    assert get(s, "contact[1].s", "contact[2].s", "contact[1].v") == pytest.approx([55.0, 52.0, 0.0])


def test_initialization_mode_follows_parameters_and_uz(slave_class, tmp_path):
    spec = load_vehicle(QC)
    fmu_ports.write_ports(str(tmp_path / fmu_ports.PORTS_FILE), vbuild.vehicle_ports(spec))
    (tmp_path / vbuild.DATA_FILE).write_bytes(vbuild.vehicle_data(spec))
    s = slave_class(instance_name="vehicle", resources=str(tmp_path))
    s.setup_experiment(0.0, None, None)
    s.enter_initialization_mode()
    s.set_real([s.port_index["start"], s.port_index["contact[1].uz"]], [-7.5, -2e-3])
    assert get(s, "contact[1].s") == [-7.5]
    # the start state is the static equilibrium on the deflected track: everything sinks by 2 mm
    assert get(s, "body.z", "wheel[1].z", "contact[1].Fz") == pytest.approx([-2e-3, -2e-3, -440.0 * G], rel=1e-12)
    s.exit_initialization_mode()
    assert get(s, "contact[1].s", "body.z") == pytest.approx([-7.5, -2e-3], rel=1e-12)


def test_nonzero_start_time(slave_class, tmp_path):
    spec = load_vehicle(dict(QC, start=2.0))
    fmu_ports.write_ports(str(tmp_path / fmu_ports.PORTS_FILE), vbuild.vehicle_ports(spec))
    (tmp_path / vbuild.DATA_FILE).write_bytes(vbuild.vehicle_data(spec))
    s = slave_class(instance_name="vehicle", resources=str(tmp_path))
    s.setup_experiment(100.0, None, None)
    s.enter_initialization_mode()
    s.exit_initialization_mode()
    for n in range(10):
        assert s.do_step(100.0 + n * 0.01, 0.01)
    assert get(s, "contact[1].s") == pytest.approx([2.0 + 10.0 * 0.1], rel=1e-12)
    assert not s.do_step(0.1, 0.01)
