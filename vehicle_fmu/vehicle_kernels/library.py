"""The vehicle model library: builders that fill a :class:`~.model.VehicleModel`.

Conventions shared by every model (planar, vertical dynamics)::

      direction of travel  <---- x
      z up; longitudinal positions are "offsets", metres BEHIND the leading contact
      pitch theta: right-handed about y (y points left), i.e. NOSE DOWN positive,
      so a point at offset d on a body with centre of gravity at offset d_g moves
      by  z_point = z_body + (d - d_g) * theta.
      Suspension force and contact force: positive in compression.

Displacements are measured from the unloaded configuration; the FMU reports them
relative to the static equilibrium on a flat rigid road.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Dict, List, Sequence, Tuple

import numpy as np

from .model import CONTACT_LAWS, VehicleModel


class PlanarAssembly:
    """Collects bodies, springs and contacts in physical coordinates.

    ``point(body, offset)`` returns the row vector giving the vertical displacement
    of a point of a body; springs and contacts are defined between such points. A
    constraint transformation ``physical = T @ generalized`` may be applied at the end
    (articulations).
    """

    def __init__(self, gravity: float):
        self.g = gravity
        self.names: List[str] = []
        self.units: List[str] = []
        self.masses: List[float] = []
        self.translational: List[bool] = []
        self.bodies: Dict[str, Tuple[int, int | None, float]] = {}
        self.springs: List[Tuple[np.ndarray, np.ndarray, float, float, str]] = []
        self.contacts: List[Tuple[np.ndarray, str, float, float, float]] = []
        self.contact_masses: List[float] = []

    def _dof(self, name: str, unit: str, inertia: float, translational: bool) -> int:
        self.names.append(name)
        self.units.append(unit)
        self.masses.append(inertia)
        self.translational.append(translational)
        return len(self.names) - 1

    def add_body(self, name: str, mass: float, pitch_inertia: float | None = None,
                 cg_offset: float = 0.0) -> None:
        """A rigid body: bounce ``NAME.z`` and, with an inertia, pitch ``NAME.pitch``."""
        iz = self._dof(f"{name}.z", "m", mass, True)
        ip = None if pitch_inertia is None else self._dof(f"{name}.pitch", "rad", pitch_inertia, False)
        self.bodies[name] = (iz, ip, cg_offset)

    def point(self, body: str, offset: float | None = None) -> np.ndarray:
        """Row vector: vertical displacement of the point of ``body`` at ``offset`` (m behind the lead)."""
        iz, ip, cg = self.bodies[body]
        row = np.zeros(len(self.names))
        row[iz] = 1.0
        if ip is not None and offset is not None:
            row[ip] = offset - cg
        return row

    def add_spring(self, upper: np.ndarray, lower: np.ndarray, stiffness: float, damping: float, name: str) -> None:
        """A suspension element between two points (N/m, N s/m); force positive in compression."""
        self.springs.append((upper, lower, stiffness, damping, name))

    def add_contact(self, point: np.ndarray, law: str, stiffness: float, damping: float, offset: float,
                    riding_mass: float = 0.0) -> None:
        """A contact element below ``point``; ``riding_mass`` (kg) rides rigidly on the track under it."""
        self.contacts.append((point, law, stiffness, damping, offset))
        self.contact_masses.append(riding_mass)

    def finish(self, kind: str, transform: np.ndarray | None = None,
               generalized_names: Sequence[str] | None = None,
               generalized_units: Sequence[str] | None = None) -> VehicleModel:
        """The assembled model, optionally in generalized coordinates ``physical = transform @ q``."""
        n = len(self.names)
        pad = lambda row: np.concatenate([row, np.zeros(n - len(row))])
        M = np.diag(self.masses)
        G = np.array([-m * self.g if t else 0.0 for m, t in zip(self.masses, self.translational)])
        S = np.array([pad(lo) - pad(up) for up, lo, *_ in self.springs]).reshape(-1, n)
        W = np.array([pad(p) for p, *_ in self.contacts]).reshape(-1, n)
        T = np.eye(n) if transform is None else transform
        names = tuple(self.names) if generalized_names is None else tuple(generalized_names)
        units = tuple(self.units) if generalized_units is None else tuple(generalized_units)
        return VehicleModel(
            kind=kind, dof_names=names, dof_units=units,
            mass=T.T @ M @ T, gravity_load=T.T @ G,
            suspension_map=S @ T,
            suspension_stiffness=np.array([s[2] for s in self.springs], dtype=float),
            suspension_damping=np.array([s[3] for s in self.springs], dtype=float),
            suspension_names=tuple(s[4] for s in self.springs),
            contact_map=W @ T,
            contact_law=np.array([CONTACT_LAWS[c[1]] for c in self.contacts], dtype=int),
            contact_stiffness=np.array([c[2] for c in self.contacts], dtype=float),
            contact_damping=np.array([c[3] for c in self.contacts], dtype=float),
            contact_load=np.zeros(len(self.contacts)),
            contact_offsets=np.array([c[4] for c in self.contacts], dtype=float),
            weight=float((sum(m for m, t in zip(self.masses, self.translational) if t) + sum(self.contact_masses)) * self.g),
            contact_mass=np.array(self.contact_masses, dtype=float), gravity=float(self.g),
        )


def moving_forces(Fz: Sequence[float] | np.ndarray, offsets: Sequence[float] | np.ndarray) -> VehicleModel:
    """Constant moving forces, no dynamics.

    ::

        | Fz1     | Fz2         | Fz3       Fz_k (N): force on the track, weight < 0
        v         v             v           (INTERFACE.md); internally the contact
        o---------o-------------o           load is -Fz_k (compression positive)
        offsets: 0, d2, d3 behind the first axle
    """
    loads = -np.asarray(Fz, dtype=float)
    nc = len(loads)
    return VehicleModel(
        kind="moving_force", dof_names=(), dof_units=(), mass=np.zeros((0, 0)), gravity_load=np.zeros(0),
        suspension_map=np.zeros((0, 0)), suspension_stiffness=np.zeros(0), suspension_damping=np.zeros(0),
        suspension_names=(), contact_map=np.zeros((nc, 0)),
        contact_law=np.full(nc, CONTACT_LAWS["force"], dtype=int), contact_stiffness=np.zeros(nc),
        contact_damping=np.zeros(nc), contact_load=loads, contact_offsets=np.asarray(offsets, dtype=float),
        weight=float(np.sum(loads)), contact_mass=np.zeros(nc), gravity=0.0)


def sprung_mass(mass: float, stiffness: float, damping: float = 0.0, gravity: float = 9.81) -> VehicleModel:
    """One mass on a spring and damper that rest directly on the track.

    ::

          +-------+   body.z (up), mass m
          |   m   |
          +-------+
            |   |
           k|   |c    the spring-damper is the contact element (unilateral):
            |   |     F = k delta + c delta' >= 0, delta = r - body.z
        ====o=======  track surface r at contact 1
    """
    a = PlanarAssembly(gravity)
    a.add_body("body", mass)
    a.add_contact(a.point("body"), "linear", stiffness, damping, 0.0)
    return a.finish("sprung_mass")


def quarter_car(body_mass: float, wheel_mass: float, suspension_stiffness: float, tyre_stiffness: float,
                suspension_damping: float = 0.0, tyre_damping: float = 0.0, gravity: float = 9.81) -> VehicleModel:
    """Sprung (body) and unsprung (wheel) mass, suspension and tyre.

    ::

          +-------+   body.z (up), body_mass
          |  m_b  |
          +-------+
            |   |    suspension[1]: k_s, c_s  (force + in compression)
          +-------+
          |  m_w  |   wheel[1].z (up), wheel_mass
          +-------+
            |   |    tyre: k_t, c_t, unilateral contact 1
        ====o=======  track surface r
    """
    a = PlanarAssembly(gravity)
    a.add_body("body", body_mass)
    a.add_body("wheel[1]", wheel_mass)
    a.add_spring(a.point("body"), a.point("wheel[1]"), suspension_stiffness, suspension_damping, "suspension[1]")
    a.add_contact(a.point("wheel[1]"), "linear", tyre_stiffness, tyre_damping, 0.0)
    return a.finish("quarter_car")


def _per_axle(value, n: int) -> np.ndarray:
    arr = np.atleast_1d(np.asarray(value, dtype=float))
    return np.full(n, float(arr[0])) if arr.size == 1 else arr


def rigid_truck(body_mass: float, pitch_inertia: float, axle_offsets: Sequence[float], cg_offset: float,
                wheel_mass, suspension_stiffness, tyre_stiffness, suspension_damping=0.0, tyre_damping=0.0,
                gravity: float = 9.81, kind: str = "truck") -> VehicleModel:
    """One rigid body (bounce, pitch) on N axles; the half car is the case N = 2.

    ::

                      cg (offset d_g)
          +-----------x--------------------+   body.z, body.pitch (nose down +)
          +--------------------------------+
            |  |           |  |      |  |      suspension[i]: k_s,i c_s,i
           [w1]           [w2]      [w3]       wheel[i].z, wheel_mass_i
            |  |           |  |      |  |      tyre i: k_t,i c_t,i (unilateral)
        ====o==============o=========o====
           d=0            d_2       d_3        offsets behind the front axle
    """
    offsets = np.asarray(axle_offsets, dtype=float)
    n = len(offsets)
    mw, ks, kt = _per_axle(wheel_mass, n), _per_axle(suspension_stiffness, n), _per_axle(tyre_stiffness, n)
    cs, ct = _per_axle(suspension_damping, n), _per_axle(tyre_damping, n)
    a = PlanarAssembly(gravity)
    a.add_body("body", body_mass, pitch_inertia, cg_offset)
    for i in range(n):
        a.add_body(f"wheel[{i + 1}]", mw[i])
    for i, d in enumerate(offsets):
        a.add_spring(a.point("body", d), a.point(f"wheel[{i + 1}]"), ks[i], cs[i], f"suspension[{i + 1}]")
        a.add_contact(a.point(f"wheel[{i + 1}]"), "linear", kt[i], ct[i], d)
    return a.finish(kind)


def tractor_semitrailer(tractor_mass: float, tractor_pitch_inertia: float, tractor_axle_offsets: Sequence[float],
                        tractor_cg_offset: float, kingpin_offset: float, trailer_mass: float,
                        trailer_pitch_inertia: float, trailer_cg_offset: float, trailer_axle_offsets: Sequence[float],
                        wheel_mass, suspension_stiffness, tyre_stiffness, suspension_damping=0.0, tyre_damping=0.0,
                        gravity: float = 9.81) -> VehicleModel:
    """Tractor and semitrailer joined at the fifth wheel (a pin: same vertical motion).

    ::

                              kingpin (offset d_k on the tractor, 0 on the trailer)
          +---------+        v
          | tractor |=======o===============================+   trailer.pitch
          +--x------+       +----------x--------------------+   (trailer.z follows)
            |  |    |  |                  |  |    |  |    |  |
           [w1]    [w2]                  [w3]    [w4]    [w5]
        ====o=======o=====================o=======o=======o====
        tractor axle offsets from the front axle; trailer offsets and trailer cg from
        the kingpin; contact offsets are all from the front axle.

    Generalized coordinates: ``tractor.z``, ``tractor.pitch``, ``trailer.pitch`` and
    the wheels; the trailer's bounce follows from the pin,
    ``trailer.z = tractor.z + (d_k - d_g1) tractor.pitch + d_g2 trailer.pitch``.
    """
    t_off = np.asarray(tractor_axle_offsets, dtype=float)
    s_off = np.asarray(trailer_axle_offsets, dtype=float)
    n = len(t_off) + len(s_off)
    mw, ks, kt = _per_axle(wheel_mass, n), _per_axle(suspension_stiffness, n), _per_axle(tyre_stiffness, n)
    cs, ct = _per_axle(suspension_damping, n), _per_axle(tyre_damping, n)
    a = PlanarAssembly(gravity)
    a.add_body("tractor", tractor_mass, tractor_pitch_inertia, tractor_cg_offset)
    a.add_body("trailer", trailer_mass, trailer_pitch_inertia, trailer_cg_offset + kingpin_offset)
    for i in range(n):
        a.add_body(f"wheel[{i + 1}]", mw[i])
    contact_offsets = np.concatenate([t_off, s_off + kingpin_offset])
    for i, d in enumerate(contact_offsets):
        body = "tractor" if i < len(t_off) else "trailer"
        a.add_spring(a.point(body, d), a.point(f"wheel[{i + 1}]"), ks[i], cs[i], f"suspension[{i + 1}]")
        a.add_contact(a.point(f"wheel[{i + 1}]"), "linear", kt[i], ct[i], d)
    # physical: [z1, th1, z2, th2, w...]; generalized: [z1, th1, th2, w...]
    n_phys = len(a.names)
    T = np.zeros((n_phys, n_phys - 1))
    T[0, 0] = T[1, 1] = 1.0
    T[2, 0] = 1.0
    T[2, 1] = kingpin_offset - tractor_cg_offset
    T[2, 2] = trailer_cg_offset
    T[3, 2] = 1.0
    T[4:, 3:] = np.eye(n_phys - 4)
    names = [a.names[0], a.names[1], a.names[3]] + a.names[4:]
    units = [a.units[0], a.units[1], a.units[3]] + a.units[4:]
    return a.finish("tractor_semitrailer", T, names, units)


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


#: Hertz constant of one wheel, N/m^1.5: delta = G F^(2/3) with
#: G = 3.86 R^-0.115 1e-8 m/N^(2/3) (conical wheel profile, R = 0.46 m), C_H = G^-1.5.
HERTZ_CONSTANT_PER_WHEEL = (3.86e-8 * 0.46 ** -0.115) ** -1.5

#: ICE 3 / Velaro coach of REFERENCES.md R5, planar: suspension values are the 3D
#: per-side values doubled; bogie pitch inertia ASSUMED m_b b^2 / 12 (uniform bar of
#: the wheelbase length, 1822.9 kg m^2); C_H of two wheels.
RAIL_CAR_PRESETS: Dict[str, RailCarData] = {
    "ice3": RailCarData(
        body_mass=47800.0, body_pitch_inertia=1957888.0, bogie_mass=3500.0,
        bogie_pitch_inertia=3500.0 * 2.5 ** 2 / 12.0, wheelset_mass=1800.0,
        bogie_spacing=17.375, bogie_wheelbase=2.5,
        primary_stiffness=2 * 1.2e6, primary_damping=2 * 1.0e4,
        secondary_stiffness=2 * 0.35e6, secondary_damping=2 * 2.0e4,
        hertz_constant=2 * HERTZ_CONSTANT_PER_WHEEL),
}


def _add_rail_car(a: PlanarAssembly, data: RailCarData, prefix: str, lead: float, first_wheel: int,
                  contact: str = "hertz") -> None:
    Lb, b = data.bogie_spacing, data.bogie_wheelbase
    body_cg = lead + (Lb + b) / 2.0
    a.add_body(f"{prefix}body", data.body_mass, data.body_pitch_inertia, body_cg)
    for j, bc in enumerate((lead + b / 2.0, lead + b / 2.0 + Lb)):
        a.add_body(f"{prefix}bogie[{j + 1}]", data.bogie_mass, data.bogie_pitch_inertia, bc)
    wheel_offsets = [lead, lead + b, lead + Lb, lead + Lb + b]
    if contact == "hertz":
        for i in range(4):
            a.add_body(f"wheelset[{first_wheel + i}]", data.wheelset_mass)
    for j, bc in enumerate((lead + b / 2.0, lead + b / 2.0 + Lb)):
        a.add_spring(a.point(f"{prefix}body", bc), a.point(f"{prefix}bogie[{j + 1}]", bc),
                     data.secondary_stiffness, data.secondary_damping, f"{prefix}secondary[{j + 1}]")
    for i, d in enumerate(wheel_offsets):
        bogie = f"{prefix}bogie[{i // 2 + 1}]"
        if contact == "hertz":
            a.add_spring(a.point(bogie, d), a.point(f"wheelset[{first_wheel + i}]"),
                         data.primary_stiffness, data.primary_damping, f"{prefix}primary[{i + 1}]")
            a.add_contact(a.point(f"wheelset[{first_wheel + i}]"), "hertz", data.hertz_constant, 0.0, d)
        else:  # the wheelset follows the rail: the primary suspension is the contact element
            a.add_contact(a.point(bogie, d), "linear", data.primary_stiffness, data.primary_damping, d,
                          riding_mass=data.wheelset_mass)


def rail_car(data: RailCarData, gravity: float = 9.81, contact: str = "hertz") -> VehicleModel:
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
    """
    a = PlanarAssembly(gravity)
    _add_rail_car(a, data, "", 0.0, 1, contact)
    return a.finish("rail_car")


def train(data: RailCarData, n_cars: int, car_spacing, gravity: float = 9.81,
          contact: str = "hertz") -> VehicleModel:
    """A consist of ``n_cars`` identical rail cars, uncoupled vertically.

    ::

        car[1]                      car[2]
        [==== body ====]            [==== body ====]   ...
        (w1)(w2)    (w3)(w4)        (w5)(w6)    (w7)(w8)
        |<------ car_spacing ------>|   leading wheelset to leading wheelset

    ``car_spacing`` (m): one value for every pair of neighbours or a list of
    ``n_cars - 1``. DOFs ``car[j].body.z`` etc., wheelsets numbered through the
    train; ``contact`` as for :func:`rail_car`.
    """
    gaps = np.broadcast_to(np.atleast_1d(np.asarray(car_spacing, dtype=float)), (max(n_cars - 1, 0),)) \
        if np.size(car_spacing) == 1 else np.asarray(car_spacing, dtype=float)
    leads = np.concatenate([[0.0], np.cumsum(gaps)])
    a = PlanarAssembly(gravity)
    for j in range(n_cars):
        _add_rail_car(a, data, f"car[{j + 1}].", float(leads[j]), 4 * j + 1, contact)
    return a.finish("train")


@dataclass(frozen=True)
class HslmTrain:
    """An HSLM-A train of EN 1991-2 Annex E (REFERENCES.md R3).

    Attributes
    ----------
    n_coaches : int
        Number of intermediate coaches N.
    coach_length : float
        D, m.
    bogie_axle_spacing : float
        d, m.
    axle_load : float
        P, N.
    """

    n_coaches: int
    coach_length: float
    bogie_axle_spacing: float
    axle_load: float

    def axle_offsets(self) -> np.ndarray:
        """Axle positions behind the first axle, m, ascending; 2N + 14 axles."""
        N, D, d = self.n_coaches, self.coach_length, self.bogie_axle_spacing
        front = np.array([0.0, 3.0, 14.0, 17.0, 20.525, 20.525 + d])  # power car, end-coach bogie
        centres = 18.7625 + D * np.arange(1, N + 2)
        middle = np.ravel(np.column_stack([centres - d / 2, centres + d / 2]))
        length = 2 * (18.7625 + D * (N + 2) / 2.0)  # symmetric about the middle bogie
        return np.concatenate([front, middle, (length - front)[::-1]])


#: HSLM-A1..A10 (EN 1991-2 Table E.1).
HSLM_TRAINS: Dict[str, HslmTrain] = {
    f"A{i + 1}": HslmTrain(n, D, d, P * 1e3)
    for i, (n, D, d, P) in enumerate([
        (18, 18, 2.0, 170), (17, 19, 3.5, 200), (16, 20, 2.0, 180), (15, 21, 3.0, 190), (14, 22, 2.0, 170),
        (13, 23, 2.0, 180), (13, 24, 2.0, 190), (12, 25, 2.5, 190), (11, 26, 2.0, 210), (11, 27, 2.0, 210)])
}


def hslm(name: str) -> VehicleModel:
    """HSLM-A train as moving forces (``name`` = ``A1`` .. ``A10``)."""
    t = HSLM_TRAINS[name]
    off = t.axle_offsets()
    return moving_forces(np.full(len(off), -t.axle_load), off)
