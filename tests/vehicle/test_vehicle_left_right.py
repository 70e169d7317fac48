"""Tier 1: vehicles with left and right wheels against hand derivations.

A symmetric vehicle with left and right wheels splits into its planar (symmetric)
motions, which are those of the planar model with per-axle values, and its
antisymmetric (roll) motions, an independent small system written here from the
energies. One profile per path: the same path gives the same profile, path 1 the
profile of ``identical``, other paths other realisations of the same spectrum.
"""

import numpy as np
import pytest

from vehicle_fmu.vehicle_kernels.irregularity.build import build_contact_profiles, build_profile, profile_tracks
from vehicle_fmu.vehicle_kernels.model import natural_frequencies
from vehicle_fmu.vehicle_kernels.models import library as lib
from vehicle_fmu.vehicle_kernels.models.rail import RailCarSides

G = 9.81
HALF = dict(body_mass=1200.0, pitch_inertia=1800.0, cg_offset=1.1, wheel_mass=[40.0, 35.0],
            suspension_stiffness=[2.2e4, 2.0e4], tyre_stiffness=[2.0e5, 1.9e5])
TRACK, ROLL = 1.5, 450.0


def per_wheel(d):
    """Planar per-axle values -> the same vehicle per wheel (each wheel half of its axle)."""
    out = dict(d)
    for k in ("wheel_mass", "suspension_stiffness", "tyre_stiffness"):
        out[k] = [v / 2.0 for v in d[k]]
    return out


def eig_hz(M, K):
    return np.sort(np.sqrt(np.linalg.eigvals(np.linalg.solve(M, K)).real)) / (2 * np.pi)


def test_full_car_is_the_half_car_plus_its_roll_modes():
    half = lib.rigid_truck(axle_offsets=[0.0, 2.6], gravity=G, kind="half_car", **HALF)
    full = lib.rigid_truck(axle_offsets=[0.0, 2.6], gravity=G, kind="full_car", track_width=TRACK,
                           roll_inertia=ROLL, **per_wheel(HALF))
    assert full.dof_names == ("body.z", "body.pitch", "body.roll", "wheel[1].z", "wheel[2].z", "wheel[3].z",
                              "wheel[4].z")
    assert list(full.contact_lateral) == [0.75, -0.75, 0.75, -0.75]
    # antisymmetric motion, y = (t/2) roll: body "mass" I / (t/2)^2 on each axle's wheel pair
    # (w_left = -w_right = w): suspension 2 k_s, tyre 2 k_t, wheel 2 m_w per axle
    m_eq = ROLL / (TRACK / 2) ** 2
    ks = 2 * np.array(per_wheel(HALF)["suspension_stiffness"])
    kt = 2 * np.array(per_wheel(HALF)["tyre_stiffness"])
    mw = 2 * np.array(per_wheel(HALF)["wheel_mass"])
    M = np.diag([m_eq, *mw])
    K = np.array([[ks.sum(), -ks[0], -ks[1]], [-ks[0], ks[0] + kt[0], 0.0], [-ks[1], 0.0, ks[1] + kt[1]]])
    expected = np.sort(np.concatenate([natural_frequencies(half), eig_hz(M, K)]))
    np.testing.assert_allclose(natural_frequencies(full), expected, rtol=1e-10)


def test_rail_car_with_sides_is_the_planar_car_plus_its_roll_modes():
    d = lib.RAIL_CAR_PRESETS["ice3"]
    from dataclasses import replace
    per_side = replace(d, primary_stiffness=d.primary_stiffness / 2, primary_damping=d.primary_damping / 2,
                       secondary_stiffness=d.secondary_stiffness / 2, secondary_damping=d.secondary_damping / 2,
                       hertz_constant=d.hertz_constant / 2)
    sides = RailCarSides(track_width=1.5, primary_spacing=1.5, secondary_spacing=1.5, body_roll_inertia=1.1e5,
                         bogie_roll_inertia=2.0e3, wheelset_roll_inertia=1.0e3)
    planar = natural_frequencies(lib.rail_car(d, gravity=G))
    spatial = natural_frequencies(lib.rail_car(per_side, gravity=G, sides=sides))
    assert spatial.size == planar.size + 7          # body, 2 bogies, 4 wheelsets roll
    # every planar frequency is one of the car's (symmetric motions)
    assert np.all(np.min(np.abs(spatial[:, None] - planar[None, :]), axis=0) <= 1e-9 * planar)
    m = lib.rail_car(per_side, gravity=G, sides=sides)
    assert m.n_contacts == 8 and list(m.contact_lateral[:2]) == [0.75, -0.75]


def test_left_and_right_need_the_roll_inertias():
    with pytest.raises(ValueError, match="need the roll inertia"):
        lib.tractor_semitrailer(7000.0, 2e4, [0.0, 3.6], 1.5, 3.3, 28000.0, 3.5e5, 6.0, [6.5, 7.8], 400.0, 4e5,
                                1.5e6, track_width=2.0, tractor_roll_inertia=4e3)
    with pytest.raises(ValueError, match="needs track_width"):
        lib.rigid_truck(axle_offsets=[0.0, 2.6], gravity=G, roll_inertia=300.0, **HALF)
    with pytest.raises(ValueError, match="Hertz contact"):
        lib.rail_car(lib.RAIL_CAR_PRESETS["ice3"], contact="rigid",
                     sides=RailCarSides(1.5, 2.0, 2.46, 1.1e5, 2e3, 1e3))


COMPONENTS = [{"type": "iso8608", "class": "B", "seed": 0, "min_frequency": 0.01, "max_frequency": 2.0,
               "harmonics": 200}, {"type": "cosine_bump", "start": 5.0, "length": 2.0, "height": 0.01}]


def test_one_profile_per_path():
    s = np.linspace(-5.0, 60.0, 400)
    assert profile_tracks([1, 2, 1, 2], "identical") == ([0, 0, 0, 0], [1])
    assert profile_tracks([3, 1, 3, 1], "independent") == ([1, 0, 1, 0], [1, 3])
    prof = build_contact_profiles(COMPONENTS, 7, 0.0, [1, 3, 1, 3], "independent")
    r, d = prof.evaluate(np.stack([s, s, s + 1.0, s], axis=1))
    single = build_profile(COMPONENTS, 7, 0.0)
    np.testing.assert_array_equal(r[:, 0], single.evaluate(s)[0])          # path 1 = the identical profile
    np.testing.assert_array_equal(r[:, 1], r[:, 3])                         # same path, same profile
    np.testing.assert_array_equal(r[:, 2], single.evaluate(s + 1.0)[0])
    # path 3 draws the streams 2 n_random (p - 1): another realisation of the same spectrum
    other = build_profile(COMPONENTS, 7, 0.0, stream_offset=2)
    np.testing.assert_array_equal(r[:, 1], other.evaluate(s)[0])
    # the random parts: uncorrelated over a long record, with the same variance (the
    # amplitudes do not depend on the stream); 5 km summed directly every 0.2 m (Nyquist 2.5
    # cycles/m, above the 2 cycles/m band edge), not tabulated (157 tables of 2048 knots each)
    long = np.linspace(0.0, 5000.0, 25001)
    a = build_profile(COMPONENTS[:1], 7, 0.0).exact(long, slope=False)[0]
    b = build_profile(COMPONENTS[:1], 7, 0.0, stream_offset=2).exact(long, slope=False)[0]
    assert abs(np.corrcoef(a, b)[0, 1]) < 0.1
    assert abs(np.std(a) / np.std(b) - 1.0) < 0.1
    # deterministic parts are on every path alike
    bump = build_contact_profiles(COMPONENTS[1:], 7, 0.0, [1, 2], "independent")
    rb = bump.evaluate(np.stack([s, s], axis=1))[0]
    np.testing.assert_array_equal(rb[:, 0], rb[:, 1])
    np.testing.assert_array_equal(prof.curvature(np.stack([s] * 4, axis=1))[:, 1],
                                  other.curvature(s))
