"""Vehicles and scripted bridge inputs shared by the native-vehicle tests: every vehicle type,
planar and with left and right wheels, braking with load transfer and horizontal forces."""

from __future__ import annotations

import numpy as np

QC = dict(body_mass=400.0, wheel_mass=40.0, suspension_stiffness=2.0e4, tyre_stiffness=2.0e5,
          suspension_damping=1500.0, tyre_damping=100.0)
BUMP = {"type": "cosine_bump", "start": 5.0, "length": 2.0, "height": 0.03}
TRUCK_AXLES = dict(wheel_mass=800.0, suspension_stiffness=8e5, tyre_stiffness=3e6, suspension_damping=1e4)

#: One vehicle table per type (and the contact laws and motions), each with a profile.
CASES = {
    "moving_force": dict(type="moving_force", loads=[-100e3, -80e3], offsets=[0.0, 3.0], speed=20.0, start=-2.0,
                         irregularity=BUMP),
    "hslm": dict(type="hslm", train="A3", speed=70.0, start=5.0),
    "sprung_mass": dict(type="sprung_mass", mass=5750.0, stiffness=1.595e6, damping=4e5, speed=25.0, start=0.0,
                        acceleration=10.0, irregularity={"type": "ramp", "start": 8.333, "end": 12.5, "height": 0.01}),
    "quarter_car_iso": dict(type="quarter_car", speed=20.0, start=-5.0, **QC, patch_length=0.2,
                            irregularity={"type": "iso8608", "class": "B", "seed": 7}),
    "quarter_car_lift": dict(type="quarter_car", speed=15.0, start=0.0, **dict(QC, tyre_damping=0.0),
                             irregularity={"type": "cosine_bump", "start": 3.0, "length": 1.0, "height": 0.08}),
    "half_car": dict(type="half_car", speed=10.0, start=0.0, body_mass=1200.0, pitch_inertia=1800.0,
                     wheelbase=2.6, cg_offset=1.1, wheel_mass=[40.0, 35.0], suspension_stiffness=[2.2e4, 2.0e4],
                     tyre_stiffness=[2.0e5, 1.9e5], suspension_damping=[1500.0, 1400.0], tyre_damping=50.0,
                     irregularity=[BUMP, {"type": "sine", "amplitude": 0.002, "wavelength": 3.0}]),
    "truck": dict(type="truck", body_mass=2.0e4, pitch_inertia=1.2e5, axle_offsets=[0.0, 4.0, 5.3], cg_offset=2.5,
                  speed=22.0, start=-3.0, **TRUCK_AXLES,
                  irregularity=[{"type": "step", "position": 1.0, "height": 0.01}], patch_length=0.3),
    "tractor_semitrailer": dict(type="tractor_semitrailer", tractor_mass=7000.0, tractor_pitch_inertia=2.0e4,
                                tractor_axle_offsets=[0.0, 3.6], tractor_cg_offset=1.5, kingpin_offset=3.3,
                                trailer_mass=28000.0, trailer_pitch_inertia=3.5e5, trailer_cg_offset=6.0,
                                trailer_axle_offsets=[6.5, 7.8, 9.1], **TRUCK_AXLES, speed=20.0, acceleration=-12.0,
                                start=0.0, irregularity={"type": "iso8608", "class": "A", "seed": 1}),
    "rail_car_hertz": dict(type="rail_car", preset="ice3", speed=40.0, start=0.0,
                           irregularity={"type": "fra", "class": 4, "seed": 3}),
    "rail_car_rigid": dict(type="rail_car", preset="ice3", contact="rigid", speed=30.0, start=0.0,
                           irregularity=[{"type": "german", "seed": 2},
                                         {"type": "cosine_bump", "start": 2.0, "length": 3.0, "height": 0.002}]),
    "train": dict(type="train", preset="ice3", cars=2, car_spacing=25.675, speed=50.0, start=30.0,
                  irregularity={"type": "fra", "class": 5, "seed": 4, "harmonics": 300}),
    # issue 16: left and right wheels, roll, load transfer, Fx, one profile per path
    "moving_force_braking": dict(type="moving_force", loads=[-100e3, -80e3], offsets=[0.0, 3.0], speed=3.0,
                                 acceleration=-8.0, horizontal_forces=True),
    "full_car": dict(type="full_car", speed=15.0, start=0.0, acceleration=-4.0, body_mass=1200.0,
                     pitch_inertia=1800.0, roll_inertia=450.0, wheelbase=2.6, cg_offset=1.1, track_width=[1.5, 1.45],
                     wheel_mass=[20.0, 17.5], suspension_stiffness=[1.1e4, 1.0e4, 1.1e4, 1.0e4],
                     tyre_stiffness=1.0e5, suspension_damping=[750.0, 700.0], tyre_damping=25.0, cg_height=0.55,
                     horizontal_forces=True, paths=[1, 2, 1, 2], irregularity_tracks="independent",
                     irregularity=[{"type": "iso8608", "class": "B", "seed": 5}, BUMP]),
    "truck_sides": dict(type="truck", body_mass=2.0e4, pitch_inertia=1.2e5, roll_inertia=2.5e4,
                        axle_offsets=[0.0, 4.0, 5.3], cg_offset=2.5, track_width=2.0, speed=3.0, start=-1.0,
                        acceleration=-8.0, cg_height=1.2, horizontal_forces=True, wheel_mass=400.0,
                        suspension_stiffness=4e5, tyre_stiffness=[1.5e6, 1.6e6, 1.5e6, 1.6e6, 1.5e6, 1.6e6],
                        suspension_damping=5e3, paths={"left": 2, "right": 1}, irregularity_tracks="independent",
                        irregularity={"type": "iso8608", "class": "C", "seed": 2}),
    "tractor_semitrailer_sides": dict(type="tractor_semitrailer", tractor_mass=7000.0, tractor_pitch_inertia=2.0e4,
                                      tractor_roll_inertia=4.0e3, tractor_axle_offsets=[0.0, 3.6],
                                      tractor_cg_offset=1.5, kingpin_offset=3.3, trailer_mass=28000.0,
                                      trailer_pitch_inertia=3.5e5, trailer_roll_inertia=3.0e4, trailer_cg_offset=6.0,
                                      trailer_axle_offsets=[6.5, 7.8, 9.1], track_width=2.04, wheel_mass=400.0,
                                      suspension_stiffness=4e5, tyre_stiffness=1.5e6, suspension_damping=5e3,
                                      tractor_cg_height=1.1, trailer_cg_height=1.9, kingpin_height=1.25, speed=20.0,
                                      acceleration=-5.0, start=0.0, horizontal_forces=True,
                                      irregularity={"type": "iso8608", "class": "A", "seed": 1}),
    "rail_car_sides": dict(type="rail_car", preset="ice3", track_width=1.5, primary_spacing=2.0,
                           secondary_spacing=2.46, body_roll_inertia=1.1e5, bogie_roll_inertia=2.0e3,
                           wheelset_roll_inertia=1.0e3, body_cg_height=1.8, bogie_cg_height=0.6, pivot_height=0.8,
                           speed=40.0, start=0.0, acceleration=-1.2, horizontal_forces=True,
                           paths={"left": 1, "right": 2}, irregularity_tracks="independent",
                           irregularity={"type": "fra", "class": 4, "seed": 3, "harmonics": 300}),
}


def bridge_inputs(nc: int):
    """Scripted bridge deflection under each contact: a damped wave travelling along the
    vehicle, with its first and second time derivatives (m, m/s, m/s^2)."""
    k = np.arange(nc)
    amp = -1.5e-3 * (1.0 + 0.1 * k)
    w = 2 * np.pi * (2.0 + 0.05 * k)
    phase = 0.3 * k
    lam = 0.4

    def inputs(t: float):
        e = np.exp(-lam * t)
        sn, cs = np.sin(w * t + phase), np.cos(w * t + phase)
        uz = amp * e * sn
        duz = amp * e * (w * cs - lam * sn)
        dduz = amp * e * ((lam * lam - w * w) * sn - 2 * lam * w * cs)
        return {"uz": uz, "duz": duz, "dduz": dduz}
    return inputs
