"""Tier 1: vehicle model kernels against hand derivations (statics, frequencies, rest)."""

import numpy as np
import pytest

from vehicle_fmu.vehicle_kernels.irregularity.profiles import Flat
from vehicle_fmu.vehicle_kernels.model import contact_forces, natural_frequencies, static_equilibrium
from vehicle_fmu.vehicle_kernels.models import library as lib
from vehicle_fmu.vehicle_kernels.stepping.runtime import Motion, VehicleRuntime

G = 9.81
ICE3 = lib.RAIL_CAR_PRESETS["ice3"]
QC = dict(body_mass=400.0, wheel_mass=40.0, suspension_stiffness=2.0e4, tyre_stiffness=2.0e5)
HALF = dict(body_mass=1200.0, pitch_inertia=1800.0, cg_offset=1.1, wheel_mass=[40.0, 35.0],
            suspension_stiffness=[2.2e4, 2.0e4], tyre_stiffness=[2.0e5, 1.9e5])
TRUCK = dict(body_mass=2.0e4, pitch_inertia=1.2e5, axle_offsets=[0.0, 3.6, 4.9], cg_offset=2.6,
             wheel_mass=[700.0, 1000.0, 1000.0], suspension_stiffness=[1.0e6, 2.0e6, 2.2e6],
             tyre_stiffness=[3.0e6, 4.0e6, 4.0e6])
TST = dict(tractor_mass=7000.0, tractor_pitch_inertia=2.0e4, tractor_axle_offsets=[0.0, 3.6], tractor_cg_offset=1.5,
           kingpin_offset=3.3, trailer_mass=28000.0, trailer_pitch_inertia=3.5e5, trailer_cg_offset=6.0,
           trailer_axle_offsets=[6.5, 7.8, 9.1], wheel_mass=[600.0, 900.0, 800.0, 800.0, 800.0],
           suspension_stiffness=[4e5, 1e6, 8e5, 8e5, 8e5], tyre_stiffness=[1.6e6, 3.2e6, 3.0e6, 3.0e6, 3.0e6])


def models():
    return {
        "sprung_mass": lib.sprung_mass(5750.0, 1.595e6, gravity=G),
        "quarter_car": lib.quarter_car(**QC, gravity=G),
        "half_car": lib.rigid_truck(axle_offsets=[0.0, 2.6], gravity=G, kind="half_car", **HALF),
        "truck": lib.rigid_truck(**TRUCK, gravity=G),
        "tractor_semitrailer": lib.tractor_semitrailer(**TST, gravity=G),
        "rail_car": lib.rail_car(ICE3, gravity=G),
        "rail_car_rigid": lib.rail_car(ICE3, gravity=G, contact="rigid"),
        "train": lib.train(ICE3, 2, 25.675, gravity=G),
    }


def eig_hz(M, K):
    lam = np.linalg.eigvals(np.linalg.solve(M, K))
    return np.sort(np.sqrt(lam.real)) / (2 * np.pi)


def hand_matrices(kind):
    """M and K written out by hand from the energies (independent of the assembly code)."""
    if kind == "sprung_mass":
        return np.array([[5750.0]]), np.array([[1.595e6]])
    if kind == "quarter_car":
        mb, mw, ks, kt = QC["body_mass"], QC["wheel_mass"], QC["suspension_stiffness"], QC["tyre_stiffness"]
        return np.diag([mb, mw]), np.array([[ks, -ks], [-ks, ks + kt]])
    if kind == "half_car":
        # q = [z, theta (nose down +), z_f, z_r]; front axle a = 1.1 ahead of cg, rear b = 1.5 behind
        a, b = 1.1, 1.5
        kf, kr = HALF["suspension_stiffness"]
        ktf, ktr = HALF["tyre_stiffness"]
        K = np.array([[kf + kr, -kf * a + kr * b, -kf, -kr],
                      [-kf * a + kr * b, kf * a * a + kr * b * b, kf * a, -kr * b],
                      [-kf, kf * a, kf + ktf, 0.0],
                      [-kr, -kr * b, 0.0, kr + ktr]])
        return np.diag([1200.0, 1800.0, 40.0, 35.0]), K
    raise KeyError(kind)


def geometric_matrices(points, masses, springs, contacts, n):
    """M and K from point kinematics: each body/spring end is a linear function of q."""
    M = sum(m * np.outer(J, J) for J, m in zip(points, masses))
    K = sum(k * np.outer(Ju - Jl, Ju - Jl) for Ju, Jl, k in springs)
    K = K + sum(k * np.outer(J, J) for J, k in contacts)
    return M, K


def test_closed_form_frequencies_sprung_and_quarter_car():
    f = natural_frequencies(models()["sprung_mass"])
    assert f == pytest.approx([np.sqrt(1.595e6 / 5750.0) / (2 * np.pi)], rel=1e-12)
    mb, mw, ks, kt = QC["body_mass"], QC["wheel_mass"], QC["suspension_stiffness"], QC["tyre_stiffness"]
    # m_b m_w w^4 - (m_b (k_s + k_t) + m_w k_s) w^2 + k_s k_t = 0
    a, b, c = mb * mw, -(mb * (ks + kt) + mw * ks), ks * kt
    w2 = np.sort([(-b - np.sqrt(b * b - 4 * a * c)) / (2 * a), (-b + np.sqrt(b * b - 4 * a * c)) / (2 * a)])
    assert natural_frequencies(models()["quarter_car"]) == pytest.approx(np.sqrt(w2) / (2 * np.pi), rel=1e-10)


def test_half_car_frequencies_hand_matrices():
    M, K = hand_matrices("half_car")
    assert natural_frequencies(models()["half_car"]) == pytest.approx(eig_hz(M, K), rel=1e-10)


def test_truck_frequencies_from_point_kinematics():
    # q = [z, theta, w1, w2, w3]; point at offset d: z + (d - d_g) theta
    d_g = TRUCK["cg_offset"]
    e = np.eye(5)

    def body(d):
        return e[0] + (d - d_g) * e[1]

    M = np.diag([TRUCK["body_mass"], TRUCK["pitch_inertia"], *TRUCK["wheel_mass"]])
    springs = [(body(d), e[2 + i], k)
               for i, (d, k) in enumerate(zip(TRUCK["axle_offsets"], TRUCK["suspension_stiffness"]))]
    contacts = [(e[2 + i], k) for i, k in enumerate(TRUCK["tyre_stiffness"])]
    _, K = geometric_matrices([], [], springs, contacts, 5)
    assert natural_frequencies(models()["truck"]) == pytest.approx(eig_hz(M, K), rel=1e-10)


def test_tractor_semitrailer_frequencies_from_constrained_energies():
    # q = [z1, th1, th2, w1..w5]; the trailer hangs on the kingpin:
    # z2 = z1 + (d_k - d_g1) th1 + d_g2 th2 (trailer cg d_g2 behind the pin)
    dk, dg1, dg2 = TST["kingpin_offset"], TST["tractor_cg_offset"], TST["trailer_cg_offset"]
    e = np.eye(8)
    z2 = e[0] + (dk - dg1) * e[1] + dg2 * e[2]

    def tractor(d):
        return e[0] + (d - dg1) * e[1]

    def trailer(d_from_pin):
        return z2 + (d_from_pin - dg2) * e[2]

    points = [e[0], e[1], z2, e[2]] + [e[3 + i] for i in range(5)]
    masses = [TST["tractor_mass"], TST["tractor_pitch_inertia"], TST["trailer_mass"], TST["trailer_pitch_inertia"],
              *TST["wheel_mass"]]
    ends = [tractor(d) for d in TST["tractor_axle_offsets"]] + [trailer(d) for d in TST["trailer_axle_offsets"]]
    springs = [(ends[i], e[3 + i], TST["suspension_stiffness"][i]) for i in range(5)]
    contacts = [(e[3 + i], TST["tyre_stiffness"][i]) for i in range(5)]
    M, K = geometric_matrices(points, masses, springs, contacts, 8)
    assert natural_frequencies(models()["tractor_semitrailer"]) == pytest.approx(eig_hz(M, K), rel=1e-9)


def rail_car_hand(data):
    """10-DOF rail car by hand: q = [zc, thc, zb1, thb1, zb2, thb2, w1..w4] and the
    Hertz tangent 1.5 C_H^(2/3) F0^(1/3) at the static wheelset load F0."""
    Lb, b = data.bogie_spacing, data.bogie_wheelbase
    e = np.eye(10)
    l = Lb / 2  # bogie centres at -l (front) and +l (rear) from the body cg (offset coordinates)

    def car(d):
        return e[0] + d * e[1]

    def bogie(j, d):
        return e[2 + 2 * j] + d * e[3 + 2 * j]

    springs = [(car(-l), bogie(0, 0.0), data.secondary_stiffness), (car(l), bogie(1, 0.0), data.secondary_stiffness)]
    for j in range(2):
        for i, d in enumerate((-b / 2, b / 2)):
            springs.append((bogie(j, d), e[6 + 2 * j + i], data.primary_stiffness))
    F0 = (data.body_mass / 4 + data.bogie_mass / 2 + data.wheelset_mass) * G
    kh = 1.5 * data.hertz_constant ** (2 / 3) * F0 ** (1 / 3)
    contacts = [(e[6 + i], kh) for i in range(4)]
    M = np.diag([data.body_mass, data.body_pitch_inertia] + [data.bogie_mass, data.bogie_pitch_inertia] * 2
                + [data.wheelset_mass] * 4)
    _, K = geometric_matrices([], [], springs, contacts, 10)
    return M, K, F0


def test_rail_car_frequencies_and_wheelset_loads_by_hand():
    model = models()["rail_car"]
    M, K, F0 = rail_car_hand(ICE3)
    assert natural_frequencies(model) == pytest.approx(eig_hz(M, K), rel=1e-9)
    x = static_equilibrium(model)
    F = contact_forces(model, -model.contact_map @ x, np.zeros(4))
    assert F == pytest.approx(np.full(4, F0), rel=1e-12)
    # the wheelset bouncing on Hertz contact is the fastest mode, near 200 Hz
    assert 150 < natural_frequencies(model).max() < 260


def test_rigid_contact_rail_car_by_hand():
    """Wheelsets on the rail: q = [zc, thc, zb1, thb1, zb2, thb2], primary springs to the track."""
    d = ICE3
    e = np.eye(6)
    l, b = d.bogie_spacing / 2, d.bogie_wheelbase / 2

    def car(x):
        return e[0] + x * e[1]

    def bogie(j, x):
        return e[2 + 2 * j] + x * e[3 + 2 * j]

    springs = [(car(-l), bogie(0, 0.0), d.secondary_stiffness), (car(l), bogie(1, 0.0), d.secondary_stiffness)]
    contacts = [(bogie(j, x), d.primary_stiffness) for j in range(2) for x in (-b, b)]
    _, K = geometric_matrices([], [], springs, contacts, 6)
    M = np.diag([d.body_mass, d.body_pitch_inertia] + [d.bogie_mass, d.bogie_pitch_inertia] * 2)
    m = models()["rail_car_rigid"]
    assert m.n_dofs == 6
    assert natural_frequencies(m) == pytest.approx(eig_hz(M, K), rel=1e-10)
    # load on the rail per wheelset: a quarter of body, half a bogie, and the wheelset itself
    from vehicle_fmu.vehicle_kernels.model import track_loads
    x = static_equilibrium(m)
    F = track_loads(m, contact_forces(m, -m.contact_map @ x, np.zeros(4)), 0.0)
    assert F == pytest.approx(np.full(4, (d.body_mass / 4 + d.bogie_mass / 2 + d.wheelset_mass) * G), rel=1e-12)


def test_train_is_cars_side_by_side():
    f_car = natural_frequencies(models()["rail_car"])
    f_train = natural_frequencies(models()["train"])
    assert f_train == pytest.approx(np.sort(np.concatenate([f_car, f_car])), rel=1e-9)


def test_half_car_static_axle_loads_by_hand():
    m = models()["half_car"]
    x = static_equilibrium(m)
    F = contact_forces(m, -m.contact_map @ x, np.zeros(2))
    wb, a = 2.6, 1.1
    front = 1200.0 * G * (wb - a) / wb + 40.0 * G
    rear = 1200.0 * G * a / wb + 35.0 * G
    assert F == pytest.approx([front, rear], rel=1e-12)


@pytest.mark.parametrize("kind", list(models()))
def test_static_loads_sum_to_weight(kind):
    from vehicle_fmu.vehicle_kernels.model import track_loads
    m = models()[kind]
    x = static_equilibrium(m)
    F = track_loads(m, contact_forces(m, -m.contact_map @ x, np.zeros(m.n_contacts)), 0.0)
    masses = {"sprung_mass": 5750.0, "quarter_car": 440.0, "half_car": 1275.0,
              "truck": 2.0e4 + 2700.0, "tractor_semitrailer": 35000.0 + 3900.0,
              "rail_car": 47800.0 + 2 * 3500.0 + 4 * 1800.0,
              "rail_car_rigid": 47800.0 + 2 * 3500.0 + 4 * 1800.0, "train": 2 * (47800.0 + 2 * 3500.0 + 4 * 1800.0)}
    assert abs(F.sum() / (masses[kind] * G) - 1.0) < 1e-9
    assert np.all(F > 0)


@pytest.mark.parametrize("kind", [k for k in models() if k not in ("train", "rail_car")])  # these: through the FMU
def test_rests_on_smooth_rigid_road(kind):
    """On a flat rigid road the state stays the static equilibrium it starts in.

    Two periods of the slowest mode (0.75 to 2.5 s) instead of 10 s: about the rest state
    these models are linear with a positive definite stiffness (no free mode), and RK4 at
    the runtime's substeps (|lambda h| <= 0.15) damps every mode, so an error can only come
    from a residual force at the start (not the equilibrium of the stepping equations), a
    bounded oscillation at its largest within half a period of the slowest mode, or from
    rounding, which accumulates at most linearly in time: the bound of 1e-9 m over 10 s
    is scaled by T / 10 s for it (drift measured over 10 s: below 4e-16 m for every kind).
    The compiled runtime rests for 10 s in test_vehicle_fmu.py::test_fmu_rests_on_smooth_rigid_road.
    """
    m = models()[kind]
    rt = VehicleRuntime(m, Flat(), Motion(speed=20.0, start=-5.0))
    x, xd = rt.initial_state()
    x0 = x.copy()
    zero = np.zeros(m.n_contacts)
    h = 5e-3
    f_slowest = natural_frequencies(m).min()
    assert f_slowest > 0.5       # supported: no free mode (Hz)
    n_steps = int(np.ceil(2.0 / f_slowest / h))
    worst = 0.0
    for n in range(n_steps):
        x, xd = rt.step(x, xd, n * h, h, zero, zero, zero)
        worst = max(worst, float(np.abs(x - x0).max()))
    assert worst < 1e-9 * (n_steps * h) / 10.0


def test_hslm_trains_match_en1991_2_annex_e():
    table = {  # N, D, d, P (kN) of REFERENCES.md R3
        "A1": (18, 18, 2.0, 170), "A2": (17, 19, 3.5, 200), "A3": (16, 20, 2.0, 180), "A4": (15, 21, 3.0, 190),
        "A5": (14, 22, 2.0, 170), "A6": (13, 23, 2.0, 180), "A7": (13, 24, 2.0, 190), "A8": (12, 25, 2.5, 190),
        "A9": (11, 26, 2.0, 210), "A10": (11, 27, 2.0, 210)}
    for name, (N, D, d, P) in table.items():
        m = lib.hslm(name)
        off = m.contact_offsets
        assert m.n_contacts == 2 * N + 14, name
        assert np.all(m.contact_load == P * 1e3)
        assert np.all(np.diff(off) > 0)
        # power car and end-coach bogie, then articulated bogies at 18.7625 + i D +- d/2
        assert off[:4] == pytest.approx([0, 3, 14, 17])
        assert off[4] == pytest.approx(17 + 3.525)
        centres = 18.7625 + D * np.arange(1, N + 2)
        assert off[6:6 + 2 * (N + 1):2] == pytest.approx(centres - d / 2)
        assert off[7:7 + 2 * (N + 1):2] == pytest.approx(centres + d / 2)
        # symmetric train
        assert off == pytest.approx(off[-1] - off[::-1])
    a1 = lib.hslm("A1")
    assert a1.n_contacts == 50 and a1.contact_offsets[-1] == pytest.approx(397.525, abs=1e-12)


def test_braking_vehicle_stops():
    from vehicle_fmu.vehicle_kernels.stepping.kinematics import contact_positions
    s, v, a = contact_positions(3.0, 10.0, 20.0, -5.0, np.array([0.0, 2.0]))
    # stops after 4 s at 10 + 20*4 - 2.5*16 = 50
    assert v == pytest.approx(20 - 15) and s == pytest.approx([10 + 60 - 22.5, 10 + 60 - 22.5 - 2])
    s, v, a = contact_positions(9.0, 10.0, 20.0, -5.0, np.array([0.0]))
    assert v == 0.0 and a == 0.0 and s[0] == pytest.approx(50.0)


def test_equilibrium_with_an_axle_hanging_over_a_dip():
    # three axles on one rigid body are statically indeterminate: over a 10 cm dip the
    # middle wheel hangs from its suspension and the outer axles carry the truck
    m = models()["truck"]
    r = np.array([0.0, -0.10, 0.0])
    x = static_equilibrium(m, r)
    F = contact_forces(m, r - m.contact_map @ x, np.zeros(3))
    assert F[1] == 0.0 and np.all(F[[0, 2]] > 0)
    assert abs(F.sum() / m.weight - 1) < 1e-9
    S = (m.suspension_map @ x) * m.suspension_stiffness
    assert S[m.suspension_names.index("suspension[2]")] == pytest.approx(-1000.0 * G, rel=1e-9)
    # moments about the front axle: body on the front and rear suspensions
    body = 2.0e4 * G
    assert S[2] * 4.9 - 1000.0 * G * 3.6 == pytest.approx(body * 2.6, rel=1e-9)
