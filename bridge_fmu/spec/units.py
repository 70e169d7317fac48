"""Unit systems of imported FE models and the conversion of their matrices to SI.

FE programs leave units to the user; bridge models come in m-kg-s, mm-t-s (N, mm,
tonne), m-t-s (kN, m, tonne) or US units. A model is converted once, at import:
with the length unit ``L`` (m), the mass unit ``m`` (kg) and the force unit ``F`` (N)
of a consistent system (``F = m L / s^2``; the time unit is always the second),
translational DOFs scale by ``L`` and rotations not at all, so with
``D = diag(L for translations, 1 for rotations)``::

    K_SI = F L  D^-1 K D^-1        (energy u^T K u in F L)
    M_SI = m L^2 D^-1 M D^-1       (kinetic energy v^T M v in m L^2 / s^2)

which gives N/m, N and N m/rad for the stiffness blocks and kg, kg m, kg m^2 for
the mass blocks. Node coordinates scale by ``L``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from vbi_common.errors import ProblemCollector, finite_number

if TYPE_CHECKING:
    import scipy.sparse as sp

#: Relative mismatch of F and m L / s^2 above which a user-given system is rejected.
CONSISTENCY_TOLERANCE = 1e-6


@dataclass(frozen=True)
class UnitSystem:
    """A consistent unit system, each unit given in SI.

    Attributes
    ----------
    name : str
    length : float
        Metres per model length unit.
    mass : float
        Kilograms per model mass unit.
    force : float
        Newtons per model force unit (``mass * length`` for a consistent system).
    """

    name: str
    length: float = 1.0
    mass: float = 1.0
    force: float = 1.0

    @property
    def is_si(self) -> bool:
        return self.length == 1.0 and self.mass == 1.0 and self.force == 1.0


_INCH = 0.0254
_LBF = 4.4482216152605
_FOOT = 0.3048

#: Named unit systems (length-mass-time; forces follow).
UNIT_SYSTEMS = {
    "SI": UnitSystem("SI"),
    "m-kg-s": UnitSystem("m-kg-s"),
    "mm-t-s": UnitSystem("mm-t-s", 1e-3, 1e3, 1.0),             # N, mm, tonne, s (MPa)
    "m-t-s": UnitSystem("m-t-s", 1.0, 1e3, 1e3),                # kN, m, tonne, s
    "mm-kg-s": UnitSystem("mm-kg-s", 1e-3, 1.0, 1e-3),          # mN, mm, kg, s
    "in-lbf-s": UnitSystem("in-lbf-s", _INCH, _LBF / _INCH, _LBF),   # mass unit lbf s^2/in
    "ft-lbf-s": UnitSystem("ft-lbf-s", _FOOT, _LBF / _FOOT, _LBF),   # mass unit slug
}


def parse_units(value: Any, problems: ProblemCollector, key: str) -> UnitSystem:
    """Validate a ``units`` key: a name from :data:`UNIT_SYSTEMS` or a table
    ``{length = m, mass = kg, force = N}`` of a consistent system."""
    if value is None:
        return UNIT_SYSTEMS["SI"]
    if isinstance(value, str):
        if value not in UNIT_SYSTEMS:
            problems.add(key, f"unknown unit system {value!r}; expected one of {list(UNIT_SYSTEMS)} "
                              f"or a table {{length = m, mass = kg, force = N}}")
            return UNIT_SYSTEMS["SI"]
        return UNIT_SYSTEMS[value]
    if not isinstance(value, dict):
        problems.add(key, f"expected a unit system name or a table {{length, mass, force}}, got {value!r}")
        return UNIT_SYSTEMS["SI"]
    bad = False
    for k in sorted(set(value) - {"length", "mass", "force"}):
        problems.add(f"{key}.{k}", "unknown key; a unit table takes length (m), mass (kg) and force (N)")
        bad = True
    vals = {}
    for k in ("length", "mass", "force"):
        v = value.get(k)
        if not finite_number(v) or v <= 0:
            problems.add(f"{key}.{k}", f"expected the size of the model's {k} unit in SI (> 0), got {v!r}")
            bad = True
        else:
            vals[k] = float(v)
    if bad:
        return UNIT_SYSTEMS["SI"]
    implied = vals["mass"] * vals["length"]
    if abs(vals["force"] - implied) > CONSISTENCY_TOLERANCE * implied:
        problems.add(key, f"inconsistent units: force = {vals['force']:g} N but mass * length / s^2 = "
                          f"{implied:g} N; frequencies would be wrong (the time unit is the second)")
        return UNIT_SYSTEMS["SI"]
    return UnitSystem("custom", vals["length"], vals["mass"], vals["force"])


def to_si(M: sp.spmatrix, K: sp.spmatrix, translational: np.ndarray,
          units: UnitSystem) -> tuple[sp.csr_matrix, sp.csr_matrix]:
    """Convert mass and stiffness matrices to SI.

    Parameters
    ----------
    M, K : sparse, shape (n, n)
        In model units.
    translational : ndarray of bool, shape (n,)
        True for displacement DOFs, False for rotations.
    units : UnitSystem

    Returns
    -------
    M, K : scipy.sparse.csr_matrix
        In kg (kg m, kg m^2) and N/m (N, N m/rad).
    """
    import scipy.sparse as sp  # here: validating units must not import scipy
    if units.is_si:
        return sp.csr_matrix(M), sp.csr_matrix(K)
    Dinv = sp.diags(np.where(translational, 1.0 / units.length, 1.0))
    K_si = (units.force * units.length) * (Dinv @ K @ Dinv)
    M_si = (units.mass * units.length**2) * (Dinv @ M @ Dinv)
    return sp.csr_matrix(M_si), sp.csr_matrix(K_si)
