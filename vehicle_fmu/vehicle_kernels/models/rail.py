"""Rail cars (10-DOF planar coach with Hertz or rigid wheel-rail contact, or a coach with
left and right wheels that rolls) and trains of them.

Conventions: see :mod:`.library` and :mod:`.assembly`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model import VehicleModel
from .assembly import PlanarAssembly


@dataclass(frozen=True)
class RailCarData:
    """Planar rail-car parameters (one wheel pair per wheelset, both rails lumped).

    Attributes
    ----------
    body_mass, bogie_mass, wheelset_mass : float
        kg.
    body_pitch_inertia, bogie_pitch_inertia : float
        kg m^2.
    bogie_spacing, bogie_wheelbase : float
        Distance between bogie centres and between the axles of a bogie, m.
    primary_stiffness, primary_damping : float
        Per wheelset (both sides), N/m and N s/m.
    secondary_stiffness, secondary_damping : float
        Per bogie (both sides), N/m and N s/m.
    hertz_constant : float
        C_H of the wheelset (both wheels), N/m^1.5.
    """

    body_mass: float
    body_pitch_inertia: float
    bogie_mass: float
    bogie_pitch_inertia: float
    wheelset_mass: float
    bogie_spacing: float
    bogie_wheelbase: float
    primary_stiffness: float
    primary_damping: float
    secondary_stiffness: float
    secondary_damping: float
    hertz_constant: float


@dataclass(frozen=True)
class RailCarSides:
    """Left and right wheels: the lateral geometry and the roll inertias.

    With it the rail car has a left (y = +track_width/2) and a right wheel per
    wheelset, each with its own Hertz contact (``hertz_constant`` is then per wheel),
    primary springs per wheelset side at y = +-primary_spacing/2 and secondary springs
    per bogie side at y = +-secondary_spacing/2 (``*_stiffness``, ``*_damping`` are then
    per spring); body, bogies and wheelsets roll.

    Attributes
    ----------
    track_width, primary_spacing, secondary_spacing : float
        Lateral distances, m.
    body_roll_inertia, bogie_roll_inertia, wheelset_roll_inertia : float
        kg m^2.
    """

    track_width: float
    primary_spacing: float
    secondary_spacing: float
    body_roll_inertia: float
    bogie_roll_inertia: float
    wheelset_roll_inertia: float


#: Hertz constant of one wheel, N/m^1.5: delta = G F^(2/3) with
#: G = 3.86 R^-0.115 1e-8 m/N^(2/3) (conical wheel profile, R = 0.46 m), C_H = G^-1.5.
HERTZ_CONSTANT_PER_WHEEL = (3.86e-8 * 0.46 ** -0.115) ** -1.5

#: ICE 3 / Velaro coach of REFERENCES.md R5, planar: suspension values are the 3D
#: per-side values doubled; bogie pitch inertia ASSUMED m_b b^2 / 12 (uniform bar of
#: the wheelbase length, 1822.9 kg m^2); C_H of two wheels.
RAIL_CAR_PRESETS: dict[str, RailCarData] = {
    "ice3": RailCarData(
        body_mass=47800.0, body_pitch_inertia=1957888.0, bogie_mass=3500.0,
        bogie_pitch_inertia=3500.0 * 2.5 ** 2 / 12.0, wheelset_mass=1800.0,
        bogie_spacing=17.375, bogie_wheelbase=2.5,
        primary_stiffness=2 * 1.2e6, primary_damping=2 * 1.0e4,
        secondary_stiffness=2 * 0.35e6, secondary_damping=2 * 2.0e4,
        hertz_constant=2 * HERTZ_CONSTANT_PER_WHEEL),
}


def _add_rail_car(a: PlanarAssembly, data: RailCarData, prefix: str, lead: float, first_wheel: int,
                  contact: str = "hertz", sides: RailCarSides | None = None,
                  heights: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> None:
    Lb, b = data.bogie_spacing, data.bogie_wheelbase
    h_body, h_bogie, h_pivot = heights
    body_cg = lead + (Lb + b) / 2.0
    roll = (lambda name: getattr(sides, name)) if sides is not None else (lambda name: None)
    ys = (0.0,) if sides is None else (1.0, -1.0)        # left (+y) before right
    a.add_body(f"{prefix}body", data.body_mass, data.body_pitch_inertia, body_cg, roll("body_roll_inertia"),
               height=h_body)
    for j, bc in enumerate((lead + b / 2.0, lead + b / 2.0 + Lb)):
        a.add_body(f"{prefix}bogie[{j + 1}]", data.bogie_mass, data.bogie_pitch_inertia, bc,
                   roll("bogie_roll_inertia"), height=h_bogie, carrier=f"{prefix}body", link_height=h_pivot)
    wheel_offsets = [lead, lead + b, lead + Lb, lead + Lb + b]
    if contact == "hertz":
        for i in range(4):
            a.add_body(f"wheelset[{first_wheel + i}]", data.wheelset_mass, roll_inertia=roll("wheelset_roll_inertia"),
                       carrier=f"{prefix}bogie[{i // 2 + 1}]")
    y2 = 0.0 if sides is None else sides.secondary_spacing / 2.0
    y1 = 0.0 if sides is None else sides.primary_spacing / 2.0
    y0 = 0.0 if sides is None else sides.track_width / 2.0
    n_sec = n_prim = 1
    for j, bc in enumerate((lead + b / 2.0, lead + b / 2.0 + Lb)):
        for side in ys:
            name = f"{prefix}secondary[{j + 1}]" if sides is None else f"{prefix}secondary[{n_sec}]"
            a.add_spring(a.point(f"{prefix}body", bc, side * y2), a.point(f"{prefix}bogie[{j + 1}]", bc, side * y2),
                         data.secondary_stiffness, data.secondary_damping, name)
            n_sec += 1
    for i, d in enumerate(wheel_offsets):
        bogie = f"{prefix}bogie[{i // 2 + 1}]"
        ws = f"wheelset[{first_wheel + i}]"
        if contact == "hertz":
            for side in ys:
                name = f"{prefix}primary[{i + 1}]" if sides is None else f"{prefix}primary[{n_prim}]"
                a.add_spring(a.point(bogie, d, side * y1), a.point(ws, None, side * y1),
                             data.primary_stiffness, data.primary_damping, name)
                n_prim += 1
            for side in ys:
                a.add_contact(a.point(ws, None, side * y0), "hertz", data.hertz_constant, 0.0, d, carrier=ws,
                              lateral=side * y0)
        else:  # the wheelset follows the rail: the primary suspension is the contact element
            a.add_contact(a.point(bogie, d), "linear", data.primary_stiffness, data.primary_damping, d,
                          riding_mass=data.wheelset_mass, carrier=bogie)


def rail_car(data: RailCarData, gravity: float = 9.81, contact: str = "hertz", sides: RailCarSides | None = None,
             heights: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> VehicleModel:
    """Rail car, 10 DOF: body bounce and pitch, two bogies bounce and pitch, four wheelsets.

    ::

           bogie_spacing L_b between bogie centres, wheelbase b
          +-----------------------x-----------------------+  body.z, body.pitch
          +-----------------------------------------------+
                 |  |  secondary[1]             |  |  secondary[2]
             +---------+ bogie[1]           +---------+ bogie[2]   (.z, .pitch)
              |  |  |  |  primary[1..4]      |  |  |  |
             (w1)   (w2)                    (w3)   (w4)   wheelset[i].z
        ======o======o=======================o======o=====  Hertz: F = C_H delta^1.5
             d=0    d=b                    d=L_b  d=L_b+b

    ``contact = "rigid"``: 6 DOF; the wheelsets follow the rail (no Hertz spring,
    no wheelset DOF), the primary spring-damper is the contact element and each
    wheelset adds ``m_w (g + r'')`` to its load on the track (r'' includes the
    bridge's ``dduz``). Far softer coupling for a co-simulation master; the load
    is clipped at 0 (reported lifted) but the wheelset never leaves the rail.

    ``sides`` (:class:`RailCarSides`): left and right wheels, 17 DOF (body, bogies:
    bounce, pitch, roll; wheelsets: bounce, roll); contact 2i - 1 is the left and 2i
    the right wheel of wheelset i, ``primary[.]`` and ``secondary[.]`` are numbered
    side by side (left first). Hertz contact only. ``heights``: centre of gravity of
    the body and of the bogies and the height of the body-bogie link (pivot) above
    the rail, m, for the load transfer of braking (:mod:`.longitudinal`).
    """
    if sides is not None and contact != "hertz":
        raise ValueError("left and right wheels need Hertz contact (contact = 'rigid' is planar only)")
    a = PlanarAssembly(gravity)
    _add_rail_car(a, data, "", 0.0, 1, contact, sides, heights)
    return a.finish("rail_car")


def train(data: RailCarData, n_cars: int, car_spacing, gravity: float = 9.81,
          contact: str = "hertz", sides: RailCarSides | None = None,
          heights: tuple[float, float, float] = (0.0, 0.0, 0.0)) -> VehicleModel:
    """A consist of ``n_cars`` identical rail cars, uncoupled vertically.

    ::

        car[1]                      car[2]
        [==== body ====]            [==== body ====]   ...
        (w1)(w2)    (w3)(w4)        (w5)(w6)    (w7)(w8)
        |<------ car_spacing ------>|   leading wheelset to leading wheelset

    ``car_spacing`` (m): one value for every pair of neighbours or a list of
    ``n_cars - 1``. DOFs ``car[j].body.z`` etc., wheelsets numbered through the
    train; ``contact``, ``sides`` and ``heights`` as for :func:`rail_car` (the cars pass
    no longitudinal force to each other: each brakes with its own weight).
    """
    if sides is not None and contact != "hertz":
        raise ValueError("left and right wheels need Hertz contact (contact = 'rigid' is planar only)")
    gaps = np.broadcast_to(np.atleast_1d(np.asarray(car_spacing, dtype=float)), (max(n_cars - 1, 0),)) \
        if np.size(car_spacing) == 1 else np.asarray(car_spacing, dtype=float)
    leads = np.concatenate([[0.0], np.cumsum(gaps)])
    a = PlanarAssembly(gravity)
    for j in range(n_cars):
        _add_rail_car(a, data, f"car[{j + 1}].", float(leads[j]), 4 * j + 1, contact, sides, heights)
    return a.finish("train")
