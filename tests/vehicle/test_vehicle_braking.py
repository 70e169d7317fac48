"""Tier 1: braking and traction: the longitudinal contact forces and the load
transfer they cause, against statics and the exact solution of the linear system.

* The whole vehicle in equilibrium under its d'Alembert forces ``-m_i a`` at the
  centre-of-gravity heights ``h_i``: the contact loads change by ``dF_k`` with
  ``sum dF_k = 0`` and ``sum dF_k d_k = a sum m_i h_i`` (moments about the front contact;
  d_k behind it), whatever the linkage; a rigid two-axle body: ``dF_rear = m_b a h / L``.
* The road stops the vehicle: ``sum_k Fx_k = -m a`` on the bridge, split by the static loads.
* After a braking vehicle stops, it rocks back from its braked equilibrium: on a rigid
  flat road the motion is that of the linear system, ``exp(A t)``.
"""

import numpy as np
import pytest
from scipy.linalg import expm

from vehicle_fmu.vehicle_kernels.irregularity.profiles import Flat
from vehicle_fmu.vehicle_kernels.model import contact_forces, static_equilibrium, track_loads
from vehicle_fmu.vehicle_kernels.models import library as lib
from vehicle_fmu.vehicle_kernels.models.rail import RailCarSides
from vehicle_fmu.vehicle_kernels.stepping.runtime import Motion, VehicleRuntime

G = 9.81
TRUCK2 = dict(body_mass=14000.0, pitch_inertia=6.0e4, axle_offsets=[0.0, 5.0], cg_offset=2.0,
              wheel_mass=[700.0, 1100.0], suspension_stiffness=[6.0e5, 1.0e6], tyre_stiffness=[1.75e6, 3.5e6],
              suspension_damping=[1.5e4, 2.0e4], tyre_damping=[1e3, 2e3])
TST = dict(tractor_mass=7000.0, tractor_pitch_inertia=2.0e4, tractor_axle_offsets=[0.0, 3.6], tractor_cg_offset=1.5,
           kingpin_offset=3.3, trailer_mass=28000.0, trailer_pitch_inertia=3.5e5, trailer_cg_offset=6.0,
           trailer_axle_offsets=[6.5, 7.8, 9.1], wheel_mass=[600.0, 900.0, 800.0, 800.0, 800.0],
           suspension_stiffness=[4e5, 1e6, 8e5, 8e5, 8e5], tyre_stiffness=[1.6e6, 3.2e6, 3.0e6, 3.0e6, 3.0e6])


def loads(model, acc):
    x = static_equilibrium(model, acc=acc)
    return track_loads(model, contact_forces(model, -model.contact_map @ x, np.zeros(model.n_contacts)))


def braked_vehicles():
    ice3 = lib.RAIL_CAR_PRESETS["ice3"]
    sides = RailCarSides(1.5, 2.0, 2.46, 1.1e5, 2e3, 1e3)
    return {
        # name: (model, sum of m_i h_i over the bodies that carry a height)
        "truck": (lib.rigid_truck(**TRUCK2, gravity=G, cg_height=1.5), 14000.0 * 1.5),
        "tractor_semitrailer": (lib.tractor_semitrailer(**TST, gravity=G, tractor_cg_height=1.1,
                                                        trailer_cg_height=1.9, kingpin_height=1.25),
                                7000.0 * 1.1 + 28000.0 * 1.9),
        "full_car": (lib.rigid_truck(axle_offsets=[0.0, 2.6], body_mass=1200.0, pitch_inertia=1800.0, cg_offset=1.1,
                                     wheel_mass=20.0, suspension_stiffness=1.1e4, tyre_stiffness=1e5, gravity=G,
                                     kind="full_car", cg_height=0.55, track_width=1.5, roll_inertia=450.0),
                     1200.0 * 0.55),
        "rail_car_sides": (lib.rail_car(ice3, gravity=G, sides=sides, heights=(1.8, 0.6, 0.8)),
                           47800.0 * 1.8 + 2 * 3500.0 * 0.6),
        "rail_car_rigid": (lib.rail_car(ice3, gravity=G, contact="rigid", heights=(1.8, 0.6, 0.8)),
                           47800.0 * 1.8 + 2 * 3500.0 * 0.6),
        "train": (lib.train(ice3, 2, 25.675, gravity=G, heights=(1.8, 0.6, 0.8)), 2 * (47800.0 * 1.8 + 7000.0 * 0.6)),
    }


@pytest.mark.parametrize("name", list(braked_vehicles()))
def test_load_transfer_balances_the_inertia_moments(name):
    model, mh = braked_vehicles()[name]
    a = -4.0
    dF = loads(model, a) - loads(model, 0.0)
    d = model.contact_offsets
    scale = model.weight
    assert abs(dF.sum()) <= 1e-9 * scale
    np.testing.assert_allclose(np.sum(dF * d), a * mh, rtol=1e-8)
    assert np.any(np.abs(dF) > 1e-3 * scale / model.n_contacts)      # it does something


def test_two_axle_truck_load_transfer_is_m_a_h_over_l():
    model, _ = braked_vehicles()["truck"]
    dF = loads(model, -5.0) - loads(model, 0.0)
    np.testing.assert_allclose(dF, [14000.0 * 5.0 * 1.5 / 5.0, -14000.0 * 5.0 * 1.5 / 5.0], rtol=1e-9)
    # heights 0: no load transfer at all (P = 0, today's vertical dynamics)
    flat = lib.rigid_truck(**TRUCK2, gravity=G)
    assert not flat.load_transfer and not np.any(flat.longitudinal_load)


@pytest.mark.parametrize("name", list(braked_vehicles()))
def test_brake_shares_are_the_static_load_shares(name):
    model, _ = braked_vehicles()[name]
    static = loads(model, 0.0)
    m_total = model.weight / G
    np.testing.assert_allclose(model.contact_longitudinal.sum(), m_total, rtol=1e-12)
    np.testing.assert_allclose(model.contact_longitudinal, m_total * static / static.sum(), rtol=1e-9)


def test_moving_forces_brake_their_weight():
    m = lib.moving_forces([-100e3, -80e3], [0.0, 3.0], gravity=G)
    np.testing.assert_allclose(m.contact_longitudinal, [100e3 / G, 80e3 / G], rtol=1e-15)


def test_runtime_fx_impulse_and_the_rocking_after_the_stop():
    model = lib.rigid_truck(**TRUCK2, gravity=G, cg_height=1.5)
    v0, a = 3.0, -6.0                                   # stops at t = 0.5 s
    rt = VehicleRuntime(model, Flat(), Motion(v0, 0.0, a), max_substep=1e-3)
    zeros = np.zeros(model.n_contacts)
    x, xd = rt.initial_state(zeros)
    # it starts in its braked equilibrium: at rest and unaccelerated
    o = rt.outputs(x, xd, 0.0, 0.0, zeros, zeros, zeros)
    assert np.abs(o["dof_acc"]).max() < 1e-9
    np.testing.assert_allclose(o["Fx"], -model.contact_longitudinal * a, rtol=1e-15)
    h, t_end = 1e-3, 1.5
    fx_sum, xs = [], []
    for n in range(int(round(t_end / h))):
        t = n * h
        fx_sum.append(rt.outputs(x, xd, t, 0.0, zeros, zeros, zeros)["Fx"].sum())
        xs.append(x)
        x, xd = rt.step(x, xd, t, h, zeros, zeros, zeros)
    fx_sum = np.array(fx_sum)
    # the road stops it: the impulse on the bridge is m v0 (a left Riemann sum, exact for the step at 0.5 s)
    np.testing.assert_allclose(fx_sum.sum() * h, model.weight / G * v0, rtol=1e-12)
    assert np.all(fx_sum[int(0.5 / h):] == 0.0)
    # after the stop: the linear system's free motion from the braked state, exp(A t)
    x_flat = rt.x_flat
    K = model.stiffness + model.contact_map.T @ (model.contact_stiffness[:, None] * model.contact_map)
    C = model.damping + model.contact_map.T @ (model.contact_damping[:, None] * model.contact_map)
    Minv = np.linalg.inv(model.mass)
    n = model.n_dofs
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    i_stop = int(round(0.5 / h))
    z0 = np.concatenate([xs[i_stop] - x_flat, np.zeros(n)])
    z_end = expm(A * (t_end - h - i_stop * h)) @ z0
    assert np.abs(xs[i_stop] - x_flat)[1] > 1e-3         # it was pitched nose down by the braking
    np.testing.assert_allclose(xs[-1] - x_flat, z_end[:n], atol=1e-7 * np.abs(z0).max())
