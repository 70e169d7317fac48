"""Multibody assembly: bodies, springs and contacts in physical coordinates, reduced to
the generalized coordinates of a :class:`~vehicle_kernels.model.VehicleModel`.

Conventions: see :mod:`.library`. Bodies bounce (``NAME.z``) and optionally pitch
(``NAME.pitch``, nose down positive) and roll (``NAME.roll``, right-handed about x,
so the left side, +y, rises for a positive roll); a point at offset d behind the lead
and lateral position y (+ left) on a body with centre of gravity at (d_g, y_g) moves
by ``z + (d - d_g) pitch + (y - y_g) roll``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from ..model import CONTACT_LAWS, VehicleModel, contact_forces, static_equilibrium, track_loads
from .longitudinal import LongitudinalBody, brake_shares, load_transfer


class PlanarAssembly:
    """Collects bodies, springs and contacts in physical coordinates.

    ``point(body, offset, lateral)`` returns the row vector giving the vertical
    displacement of a point of a body; springs and contacts are defined between such
    points. A constraint transformation ``physical = T @ generalized`` may be applied
    at the end (articulations). Each body also has a centre-of-gravity height and a
    carrier for the longitudinal load path (:mod:`.longitudinal`).
    """

    def __init__(self, gravity: float):
        self.g = gravity
        self.names: list[str] = []
        self.units: list[str] = []
        self.masses: list[float] = []
        self.translational: list[bool] = []
        self.bodies: dict[str, tuple[int, int | None, float, int | None, float]] = {}
        self.longitudinal: list[LongitudinalBody] = []
        self.springs: list[tuple[np.ndarray, np.ndarray, float, float, str]] = []
        self.contacts: list[tuple[np.ndarray, str, float, float, float]] = []
        self.contact_masses: list[float] = []
        self.contact_carriers: list[str] = []
        self.contact_lateral: list[float] = []

    def _dof(self, name: str, unit: str, inertia: float, translational: bool) -> int:
        self.names.append(name)
        self.units.append(unit)
        self.masses.append(inertia)
        self.translational.append(translational)
        return len(self.names) - 1

    def add_body(self, name: str, mass: float, pitch_inertia: float | None = None,
                 cg_offset: float = 0.0, roll_inertia: float | None = None, cg_lateral: float = 0.0,
                 height: float = 0.0, carrier: str | None = None, link_height: float = 0.0) -> None:
        """A rigid body: bounce ``NAME.z``, with an inertia pitch ``NAME.pitch`` and roll ``NAME.roll``.

        ``height`` (m above the road) is its centre of gravity for the load transfer;
        ``carrier`` the body its longitudinal force passes to at ``link_height`` (m).
        """
        iz = self._dof(f"{name}.z", "m", mass, True)
        ip = None if pitch_inertia is None else self._dof(f"{name}.pitch", "rad", pitch_inertia, False)
        ir = None if roll_inertia is None else self._dof(f"{name}.roll", "rad", roll_inertia, False)
        self.bodies[name] = (iz, ip, cg_offset, ir, cg_lateral)
        self.longitudinal.append(LongitudinalBody(name, mass, height, ip, carrier, link_height))

    def point(self, body: str, offset: float | None = None, lateral: float = 0.0) -> np.ndarray:
        """Row vector: vertical displacement of the point of ``body`` at ``offset`` (m behind the
        lead) and ``lateral`` (m, + left)."""
        iz, ip, cg, ir, cg_y = self.bodies[body]
        row = np.zeros(len(self.names))
        row[iz] = 1.0
        if ip is not None and offset is not None:
            row[ip] = offset - cg
        if ir is not None:
            row[ir] = lateral - cg_y
        return row

    def add_spring(self, upper: np.ndarray, lower: np.ndarray, stiffness: float, damping: float, name: str) -> None:
        """A suspension element between two points (N/m, N s/m); force positive in compression."""
        self.springs.append((upper, lower, stiffness, damping, name))

    def add_contact(self, point: np.ndarray, law: str, stiffness: float, damping: float, offset: float,
                    riding_mass: float = 0.0, carrier: str | None = None, lateral: float = 0.0) -> None:
        """A contact element below ``point``; ``riding_mass`` (kg) rides rigidly on the track under it.

        ``carrier``: the body its longitudinal force acts on (the wheel, or the bogie of
        a wheelset in rigid contact); ``lateral``: its y position, m (+ left).
        """
        self.contacts.append((point, law, stiffness, damping, offset))
        self.contact_masses.append(riding_mass)
        self.contact_carriers.append(carrier if carrier is not None else self.longitudinal[0].name)
        self.contact_lateral.append(float(lateral))

    def finish(self, kind: str, transform: np.ndarray | None = None,
               generalized_names: Sequence[str] | None = None,
               generalized_units: Sequence[str] | None = None) -> VehicleModel:
        """The assembled model, optionally in generalized coordinates ``physical = transform @ q``.

        The brake shares come from the static equilibrium on a flat road, the load
        transfer from them and the heights (:mod:`.longitudinal`).
        """
        n = len(self.names)

        def pad(row):
            return np.concatenate([row, np.zeros(n - len(row))])

        M = np.diag(self.masses)
        G = np.array([-m * self.g if t else 0.0 for m, t in zip(self.masses, self.translational)])
        S = np.array([pad(lo) - pad(up) for up, lo, *_ in self.springs]).reshape(-1, n)
        W = np.array([pad(p) for p, *_ in self.contacts]).reshape(-1, n)
        T = np.eye(n) if transform is None else transform
        names = tuple(self.names) if generalized_names is None else tuple(generalized_names)
        units = tuple(self.units) if generalized_units is None else tuple(generalized_units)
        total_mass = sum(m for m, t in zip(self.masses, self.translational) if t) + sum(self.contact_masses)
        model = VehicleModel(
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
            weight=float(total_mass * self.g),
            contact_mass=np.array(self.contact_masses, dtype=float), gravity=float(self.g),
            contact_lateral=np.array(self.contact_lateral, dtype=float),
        )
        x = static_equilibrium(model)
        loads = track_loads(model, contact_forces(model, -model.contact_map @ x, np.zeros(model.n_contacts)))
        shares = brake_shares(loads, total_mass)
        p_phys = load_transfer(self.longitudinal, self.contact_carriers, self.contact_masses, shares, n)
        return replace(model, longitudinal_load=T.T @ p_phys, contact_longitudinal=shares, _cache={})
