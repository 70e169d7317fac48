"""Planar multibody assembly: bodies, springs and contacts in physical coordinates,
reduced to the generalized coordinates of a :class:`~.model.VehicleModel`.

Conventions: see :mod:`.library`.
"""

from __future__ import annotations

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
