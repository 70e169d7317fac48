"""Braking and traction: the longitudinal contact forces and the load transfer they cause.

The vehicle's longitudinal motion is prescribed (constant acceleration ``a``, or
braking to rest), so the road must supply the force ``m_total a`` on the vehicle.
The model of this package:

* **Split.** Contact k takes the share ``w_k`` of it, its share of the vehicle's
  static weight on a flat road (a fixed brake and traction distribution in
  proportion to the static loads): the road pushes the vehicle with
  ``X_k a``, ``X_k = m_total w_k`` (kg), so the bridge gets ``Fx_k = -X_k a``
  (docs/interface.md: forces on the bridge; braking in +x gives ``Fx > 0``). The sum is
  exactly ``-m_total a``: the force that decelerates the vehicle acts on the bridge.
* **Load transfer.** Each body's d'Alembert force ``-m_i a`` acts at its centre of
  gravity, ``h_i`` above the road; the contact forces act at road level on the body
  that carries the wheel (braking torques react on it, no anti-dive geometry); wheels
  and wheelsets take their own longitudinal inertia at road level too; a body hung on
  another (a semitrailer on its kingpin, a bogie under a car body) passes its net
  longitudinal force on at the link height. The balance of each body fixes every link
  force (the split is fixed), and the moments about each body's centre of gravity,
  ``sum f (z_f - h_i)`` (pitch is nose-down positive, so a braking force below the
  centre of gravity pitches it nose down), form the generalized force ``P a``.
  Longitudinal forces cause no roll. With every height 0, ``P = 0``: the vertical
  dynamics are those of a vehicle at constant speed.

Pure numpy (runs inside the FMU with the other kernels).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class LongitudinalBody:
    """One body of the longitudinal load path.

    Attributes
    ----------
    name : str
    mass : float
        kg.
    height : float
        Centre of gravity above the road, m.
    pitch : int or None
        Index of its pitch coordinate among the physical coordinates (None: no pitch).
    carrier : str or None
        The body it passes its longitudinal force to (None: the root, the body the
        others hang on).
    link_height : float
        Height of that link above the road, m.
    """

    name: str
    mass: float
    height: float
    pitch: int | None
    carrier: str | None = None
    link_height: float = 0.0


def brake_shares(static_loads: np.ndarray, total_mass: float) -> np.ndarray:
    """``X_k = m_total w_k`` (kg), ``w_k`` = static load share of contact k (equal shares if all are 0)."""
    loads = np.asarray(static_loads, dtype=float)
    total = float(np.sum(loads))
    if not total > 0.0:
        return np.full(loads.shape, total_mass / max(loads.size, 1))
    return total_mass * loads / total


def load_transfer(bodies: Sequence[LongitudinalBody], contact_carrier: Sequence[str],
                  contact_riding_mass: Sequence[float], shares: np.ndarray, n_physical: int) -> np.ndarray:
    """Generalized pitch moments per unit longitudinal acceleration, physical coordinates.

    Parameters
    ----------
    bodies : sequence of LongitudinalBody
    contact_carrier : sequence of str, length n_contacts
        The body each contact's longitudinal force acts on (at road level).
    contact_riding_mass : sequence of float
        Mass riding rigidly on the track at each contact, kg (its inertia acts at road
        level on the contact's carrier).
    shares : ndarray, shape (n_contacts,)
        ``X_k`` of :func:`brake_shares`, kg.
    n_physical : int
        Number of physical coordinates.

    Returns
    -------
    ndarray, shape (n_physical,)
        N m per m/s^2 at the pitch coordinates, 0 elsewhere.
    """
    by_name: dict[str, LongitudinalBody] = {b.name: b for b in bodies}
    children: dict[str, list[str]] = {b.name: [] for b in bodies}
    for b in bodies:
        if b.carrier is not None:
            if b.carrier not in by_name:
                raise ValueError(f"body {b.name!r} hangs on an unknown body {b.carrier!r}")
            children[b.carrier].append(b.name)
    net: dict[str, float] = {}
    out = np.zeros(n_physical)

    def visit(name: str, depth: int) -> None:
        if depth > len(bodies):
            raise ValueError(f"the longitudinal links of body {name!r} form a loop")
        for c in children[name]:
            visit(c, depth + 1)
        b = by_name[name]
        forces = [(-b.mass, b.height)]          # (force along +x on the body, height) per unit a
        forces += [(float(shares[k]) - float(contact_riding_mass[k]), 0.0)
                   for k, carrier in enumerate(contact_carrier) if carrier == name]
        forces += [(net[c], by_name[c].link_height) for c in children[name]]
        net[name] = sum(f for f, _ in forces)
        if b.carrier is not None:               # the carrier balances what is left
            forces.append((-net[name], b.link_height))
        if b.pitch is not None:
            out[b.pitch] = sum(f * (z - b.height) for f, z in forces)

    for b in bodies:
        if b.carrier is None:
            visit(b.name, 0)
    if len(net) != len(bodies):
        missing = sorted(set(by_name) - set(net))
        raise ValueError(f"bodies {missing} are not linked to a root body")
    return out
