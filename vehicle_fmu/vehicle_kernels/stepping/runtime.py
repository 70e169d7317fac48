"""A vehicle in motion: the model, its profile and kinematics, stepped over intervals.

This is what the FMU adapter drives; it holds no FMI knowledge. The elastic track
input of one exchange interval (docs/interface.md) enters as three arrays
``uz, duz, dduz`` (m, m/s, m/s^2, one value per contact): over the interval the
surface under contact k is ``r_irr(s_k(tau)) + uz + duz tau + dduz tau^2 / 2``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..irregularity.profiles import Profile
from ..model import VehicleModel, accelerations, contact_forces, fastest_rate, static_equilibrium, track_loads
from .implicit import BridgeResponse, solve_interval
from .integrate import advance, stage_times, substep_count
from .kinematics import acceleration_many, contact_positions, travelled_many


@dataclass(frozen=True)
class Motion:
    """Parameters of the longitudinal motion (FMU parameters).

    Attributes
    ----------
    speed : float
        Initial speed, m/s.
    start : float
        Path coordinate of the leading contact at t = 0, m.
    acceleration : float
        m/s^2 (negative: braking, to rest).
    """

    speed: float
    start: float
    acceleration: float = 0.0


class VehicleRuntime:
    """Model + profile + motion; pure stepping functions over (x, xd).

    Parameters
    ----------
    model : VehicleModel
    profile : Profile
        Track irregularity (a :class:`~vehicle_kernels.irregularity.build.TrackProfiles` for one profile
        per track), evaluated with the contacts along the last axis.
    motion : Motion
    max_substep : float
        Upper bound of the integrator substep, s.
    profile_frequency : float
        Highest spatial frequency of the profile content, cycles/m (0 if none);
        the substep resolves it at the current speed with 20 points per period.
    """

    def __init__(self, model: VehicleModel, profile: Profile, motion: Motion,
                 max_substep: float = 1e-3, profile_frequency: float = 0.0):
        self.model = model
        self.profile = profile
        self.motion = motion
        self.max_substep = max_substep
        self.profile_frequency = profile_frequency
        self.n = model.n_dofs
        self.nc = model.n_contacts
        self.x_flat = static_equilibrium(model)
        self.rate = fastest_rate(model, self.x_flat)

    def kinematics(self, t: float) -> tuple[np.ndarray, float, float]:
        """Contact path coordinates (m), speed (m/s) and acceleration at time t (s)."""
        m = self.motion
        return contact_positions(t, m.start, m.speed, m.acceleration, self.model.contact_offsets)

    def initial_state(self, uz=None) -> tuple[np.ndarray, np.ndarray]:
        """Static equilibrium at t = 0 on the track under the contacts (rigid, plus uz)."""
        uz = np.zeros(self.nc) if uz is None else np.asarray(uz, dtype=float)
        s, _, a0 = self.kinematics(0.0)
        r = self.profile.evaluate(s)[0] + uz
        return static_equilibrium(self.model, r, acc=a0), np.zeros(self.n)

    def substeps(self, h: float, t: float) -> int:
        """RK4 substeps for the interval [t, t + h]."""
        h_max = self.max_substep
        v = max(self.kinematics(t)[1], self.kinematics(t + h)[1])
        if self.profile_frequency > 0 and v > 0:
            h_max = min(h_max, 1.0 / (20.0 * self.profile_frequency * v))
        return substep_count(h, self.rate, h_max)

    def step(self, x, xd, t: float, h: float, uz, duz, dduz) -> tuple[np.ndarray, np.ndarray]:
        """State at ``t + h`` from the state at ``t`` (s), inputs held as a polynomial."""
        if self.n == 0:                 # moving forces: no state to advance (what advance() returns)
            return x.copy(), xd.copy()
        uz, duz, dduz = (np.asarray(a, dtype=float) for a in (uz, duz, dduz))
        n_sub, tau, r_irr, rd_irr, acc = self._interval(t, h)
        tc = tau[:, None]
        r = r_irr + uz + duz * tc + 0.5 * dduz * tc * tc
        rd = rd_irr + duz + dduz * tc
        return advance(self.model, x, xd, h, n_sub, r, rd, acc)

    def _interval(self, t: float, h: float):
        """The interval's RK4 substeps, stage times, the profile's height and rate under the
        contacts at them, and the longitudinal acceleration per substep (at its middle; None
        without load transfer)."""
        n_sub = self.substeps(h, t)
        tau = stage_times(h, n_sub)
        dist, v = travelled_many(t + tau, self.motion.speed, self.motion.acceleration)
        s = self.motion.start + dist[:, None] - self.model.contact_offsets[None, :]
        r_irr, slope = self.profile.evaluate(s)
        acc = acceleration_many(t + tau[1::2], self.motion.speed, self.motion.acceleration) \
            if self.model.load_transfer else None
        return n_sub, tau, r_irr, slope * v[:, None], acc

    def step_implicit(self, x, xd, t: float, h: float, response: BridgeResponse, F0, guess):
        """Implicit contacts (:mod:`.implicit`): state at ``t + h``, the ramp's compressive
        increment, the Newton iterations (-1: not converged) and the work error (J per contact)."""
        F0 = np.asarray(F0, dtype=float)
        if self.n == 0:                 # prescribed forces: the ramp ends at the load
            return x.copy(), xd.copy(), self.model.operators()["load"] - F0, 0, np.zeros(self.nc)
        n_sub, tau, r_irr, rd_irr, acc = self._interval(t, h)
        return solve_interval(self.model, x, xd, h, n_sub, r_irr, rd_irr, tau, response, F0,
                              np.asarray(guess, dtype=float), acc)

    def outputs(self, x, xd, t: float, tau: float, uz, duz, dduz) -> dict[str, np.ndarray]:
        """Every output quantity at time ``t`` with the inputs' surface at ``tau``.

        Returns
        -------
        dict
            ``s``, ``v`` (per contact), ``F`` (compressive force of the contact
            element, N), ``load`` (compressive load on the track, N: F plus any
            mass riding on the track), ``r``
            (irregularity height, m), ``dof`` (displacement from the flat-road
            equilibrium), ``dof_rate``, ``dof_acc``, ``suspension`` (force, N,
            compression positive), ``Fx`` (longitudinal force on the bridge, N:
            ``-contact_longitudinal * a``).
        """
        uz, duz, dduz = (np.asarray(a, dtype=float) for a in (uz, duz, dduz))
        s, v, acc = self.kinematics(t)
        r_irr, slope = self.profile.evaluate(s)
        r = r_irr + uz + duz * tau + 0.5 * dduz * tau * tau
        rd = slope * v + duz + dduz * tau
        if self.n:
            xdd, F = accelerations(self.model, x, xd, r, rd, acc)
        else:
            xdd = np.zeros(0)
            W = self.model.contact_map
            F = contact_forces(self.model, r - W @ x, rd - W @ xd)
        m = self.model
        if np.any(m.contact_mass):
            r_acc = self.profile.curvature(s) * v * v + slope * acc + dduz
            load = track_loads(m, F, r_acc)
        else:
            load = F
        susp = (m.suspension_stiffness * (m.suspension_map @ x) + m.suspension_damping * (m.suspension_map @ xd)
                if len(m.suspension_names) else np.zeros(0))
        return dict(s=s, v=np.full(self.nc, v), a=np.full(self.nc, acc), F=F, load=load, r=r_irr,
                    dof=x - self.x_flat, dof_rate=xd, dof_acc=xdd, suspension=susp, Fx=-m.contact_longitudinal * acc)
