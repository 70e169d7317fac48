"""A monolithic reference: bridge modes and vehicle equations in one ODE system.

The co-simulation splits the coupled problem at the contacts and exchanges values
every exchange step. This module solves the same equations, unsplit, with
``scipy.integrate.solve_ivp`` at tight tolerances, so the difference between the two
is the coupling error alone:

    q'' + 2 zeta w q' + w^2 q = Phi(s)^T Fz + Psi(s)^T Fx,   Fz = -F (contact forces)
    M x'' + C x' + K x = G + P a(t) + W^T F(r - W x, r' - W x'),
    r = r_irr(s) + Phi(s) q,   r' = r_irr'(s) s' + Phi(s) q' + s' Phi'(s) q,

with the contact positions s(t) and the acceleration a(t) from the vehicle's
kinematics, each contact on its own path (``Phi`` of a path at a lateral offset
carries the deck's twist: torsion comes in through the modes) and its own track's
irregularity, and the longitudinal forces ``Fx = -X a(t)`` where both the vehicle
(``horizontal_forces``) and the bridge (``[bridge] horizontal_forces``, shapes
``Psi`` of :meth:`bridge_fmu.model.paths.HermitePath.longitudinal_shapes`) model them. The
bridge starts at rest and undeformed, the vehicle in static equilibrium on the rigid
track under it (with the load transfer of a vehicle braking from the start), as in
the FMUs. Contact laws with kinks (lift-off) make the right-hand side non-smooth; use
it for vehicles that stay in contact.

Recorded: every monitor's ``uz`` (and ``twist`` with torsion), the support reactions
of a bridge built with ``reactions = true`` (:mod:`bridge_fmu.reduction.reactions`: rows on q,
q', q'' and the influence lines of the contact forces), ``contact[k].Fz`` /
``contact[k].Fx`` and the vehicle's DOFs (``body.roll``, ...) from its flat-road equilibrium.
"""

from __future__ import annotations

import time as wallclock
from dataclasses import dataclass

import numpy as np
from scipy.integrate import solve_ivp

from vbi_common.errors import SimulationError


@dataclass(frozen=True)
class MonolithicResult:
    """Time series of the monolithic solution.

    Attributes
    ----------
    time : ndarray, shape (n,)
        s.
    monitors : dict of str to ndarray, shape (n,)
        Results columns: ``monitor.NAME.uz`` (m) for every bridge monitor,
        ``monitor.NAME.twist`` (rad), ``support[i].Rz`` / ``.Rx`` (N), ``contact[k].Fz``,
        ``contact[k].Fx`` (N) where the model has them.
    contact_force : ndarray, shape (n, n_contacts)
        Fz on the bridge, N.
    vehicle_dofs : ndarray, shape (n, n_dofs)
        Generalized displacements from the unloaded configuration.
    wall_time_s : float
    n_rhs : int
        Right-hand-side evaluations.
    """

    time: np.ndarray
    monitors: dict
    contact_force: np.ndarray
    vehicle_dofs: np.ndarray
    wall_time_s: float
    n_rhs: int

    def __getitem__(self, name: str) -> np.ndarray:
        return self.monitors[name]


def solve_monolithic(scenario, times: np.ndarray, rtol: float = 1e-10, atol_scale: float = 1e-10,
                     method: str = "DOP853") -> MonolithicResult:
    """Solve a domain scenario's coupled equations in one ODE system.

    Parameters
    ----------
    scenario : DomainScenario
        From :func:`orchestrator.load_scenario`.
    times : ndarray
        Output times, s (from the scenario's start time).
    rtol : float
        Relative tolerance of ``solve_ivp``.
    atol_scale : float
        Absolute tolerances are this times the static scale of each unknown.
    method : str
        ``solve_ivp`` method.
    """
    model = _Coupled(scenario, float(times[0]))
    t_start = wallclock.perf_counter()
    sol = solve_ivp(model.rhs, (model.t0, float(times[-1])), model.initial_state(), method=method, rtol=rtol,
                    atol=model.atol(atol_scale), t_eval=times)
    if not sol.success:
        raise SimulationError(f"monolithic reference did not converge: {sol.message}", time=float(sol.t[-1]))
    wall = wallclock.perf_counter() - t_start
    nm, nv = model.nm, model.nv
    series = _series(scenario, model.bridge, sol, nm, model.nc, model.paths, model.height, model.horizontal,
                     model.forces, model.rhs, model.kin)
    Fz = series.pop("Fz")
    return MonolithicResult(sol.t, series, Fz, sol.y[2 * nm:2 * nm + nv].T, wall, model.n_rhs)


class _Coupled:
    """The bridge's modal equations and the vehicle's, coupled at the contacts, in one ODE system.

    The state is ``y = [q, q', x, x']``: modal coordinates (n_modes) and their rates, the
    vehicle's DOFs (n_dofs) and their rates; the contacts move with the vehicle's kinematics
    from the scenario's start time ``t0`` (s).
    """

    def __init__(self, scenario, t0: float):
        from bridge_fmu.build import modal_model
        from vehicle_fmu.vehicle_kernels.irregularity.build import build_contact_profiles

        bspec, vspec = scenario.bridge, scenario.vehicle
        self.vspec = vspec
        self.bridge = bridge = modal_model(bspec)
        self.vm = vm = vspec.model
        self.paths = [p - 1 for p in vspec.contact_paths]
        self.profile = build_contact_profiles(vspec.irregularity, vspec.seed, vspec.patch_length, vspec.contact_paths,
                                              vspec.irregularity_tracks)
        self.nm, self.nv, self.nc = bridge.n_modes, vm.n_dofs, vm.n_contacts
        self.w, self.z = bridge.omega, bridge.damping_ratio
        self.t0 = t0
        self.height = float(getattr(bspec, "contact_height", 0.0))
        self.horizontal = bool(vspec.horizontal_forces and getattr(bspec, "horizontal_forces", False))
        self.fx_shapes = ([p.longitudinal_shapes(bridge.vectors, self.height) for p in bridge.fe.paths]
                          if self.horizontal else None)
        self.n_rhs = 0

    def kin(self, t):
        from vehicle_fmu.vehicle_kernels.stepping.kinematics import contact_positions

        vspec = self.vspec
        return contact_positions(t - self.t0, vspec.start, vspec.speed, vspec.acceleration, self.vm.contact_offsets)

    def shapes(self, s):
        from bridge_fmu.kernels.modal import evaluate_shapes

        phi = np.zeros((self.nc, self.nm))
        dphi = np.zeros((self.nc, self.nm))
        for k in range(self.nc):
            f, d, _ = evaluate_shapes(self.bridge.paths[self.paths[k]], s[k:k + 1])
            phi[k], dphi[k] = f[0], d[0]
        return phi, dphi

    def fx_rows(self, s):
        from bridge_fmu.kernels.modal import shape_values

        return np.array([shape_values(self.fx_shapes[self.paths[k]], s[k:k + 1])[0] for k in range(self.nc)])

    def forces(self, t, y):
        from vehicle_fmu.vehicle_kernels.model import accelerations, contact_forces

        nm, nv, vm = self.nm, self.nv, self.vm
        q, qd, x, xd = y[:nm], y[nm:2 * nm], y[2 * nm:2 * nm + nv], y[2 * nm + nv:]
        s, v, a = self.kin(t)
        phi, dphi = self.shapes(s)
        r_irr, slope = self.profile.evaluate(s)
        r = r_irr + phi @ q
        rd = slope * v + phi @ qd + v * (dphi @ q)
        if nv:
            xdd, F = accelerations(vm, x, xd, r, rd, a)
        else:
            xdd, F = np.zeros(0), contact_forces(vm, r - vm.contact_map @ x, rd - vm.contact_map @ xd)
        p = phi.T @ (-F)
        Fx = -vm.contact_longitudinal * a
        if self.horizontal:
            p = p + self.fx_rows(s).T @ Fx
        return p, xdd, F, Fx

    def rhs(self, t, y):
        self.n_rhs += 1
        nm, nv, w, z = self.nm, self.nv, self.w, self.z
        p, xdd, _, _ = self.forces(t, y)
        q, qd = y[:nm], y[nm:2 * nm]
        qdd = p - 2 * z * w * qd - w * w * q
        return np.concatenate([qd, qdd, y[2 * nm + nv:], xdd])

    def initial_state(self):
        """The bridge at rest, the vehicle in static equilibrium on the road at t0."""
        from vehicle_fmu.vehicle_kernels.model import static_equilibrium

        nm, nv, vm = self.nm, self.nv, self.vm
        s0, _, a0 = self.kin(self.t0)
        x0 = static_equilibrium(vm, self.profile.evaluate(s0)[0], acc=a0) if nv else np.zeros(0)
        return np.concatenate([np.zeros(2 * nm), x0, np.zeros(nv)])

    def atol(self, atol_scale: float):
        """Absolute tolerances: ``atol_scale`` times the static scale of each unknown."""
        from bridge_fmu.kernels.modal import shape_values

        bridge, w, nv = self.bridge, self.w, self.nv
        weight = max(abs(self.vm.weight), 1.0)
        q_scale = weight * np.max(np.abs(shape_values(bridge.paths[0], np.linspace(0, bridge.paths[0].length, 9)))) / \
            np.maximum(w * w, (w[w > 0].min() if np.any(w > 0) else 1.0) ** 2)
        scales = np.concatenate([q_scale, q_scale * np.maximum(w, 1.0), np.full(nv, 1e-3), np.full(nv, 1e-2)])
        return scales * atol_scale


def _series(scenario, bridge, sol, nm, nc, paths, height, horizontal, forces, rhs, kin) -> dict:
    """The recorded columns of the monolithic solution (see :class:`MonolithicResult`)."""
    from bridge_fmu.kernels.modal import evaluate_shapes, shape_values

    bspec = scenario.bridge
    q = sol.y[:nm]
    out: dict = {}
    for m in bspec.monitors:
        phi_m = shape_values(bridge.paths[m.path - 1], np.array([m.s]))[0]
        out[f"monitor.{m.name}.uz"] = phi_m @ q
    twist_path = getattr(bridge.fe, "twist_path", None)
    if twist_path is not None:
        twist = twist_path.shapes(bridge.vectors)
        for m in bspec.monitors:
            out[f"monitor.{m.name}.twist"] = evaluate_shapes(twist, np.array([m.s]))[0][0] @ q
    loads = [forces(t, sol.y[:, i]) for i, t in enumerate(sol.t)]
    Fz = np.array([-f[2] for f in loads])
    Fx = np.array([f[3] for f in loads])
    out["Fz"] = Fz
    for k in range(nc):
        out[f"contact[{k + 1}].Fz"] = Fz[:, k]
        if scenario.vehicle.horizontal_forces:
            out[f"contact[{k + 1}].Fx"] = Fx[:, k]
    vm = scenario.vehicle.model
    if vm.n_dofs:                   # as the vehicle FMU reports them: from the flat-road equilibrium
        from vehicle_fmu.vehicle_kernels.model import static_equilibrium
        x_flat = static_equilibrium(vm)
        for j, name in enumerate(vm.dof_names):
            out[name] = sol.y[2 * nm + j] - x_flat[j]
    if getattr(bspec, "reactions", False):
        from bridge_fmu.reduction.reactions import reaction_model
        rm = reaction_model(bridge.fe, bridge.vectors, bridge.omega, bridge.damping_ratio, height)
        qd = sol.y[nm:2 * nm]
        qdd = np.array([rhs(t, sol.y[:, i])[nm:2 * nm] for i, t in enumerate(sol.t)]).T
        R = rm.rows[0] @ q + rm.rows[1] @ qd + rm.rows[2] @ qdd
        for i, t in enumerate(sol.t):
            s = kin(t)[0]
            for k in range(nc):
                R[:, i] += Fz[i, k] * shape_values(rm.fz[paths[k]], s[k:k + 1])[0]
                if horizontal:
                    R[:, i] += Fx[i, k] * shape_values(rm.fx[paths[k]], s[k:k + 1])[0]
        for j, name in enumerate(rm.names):
            out[name] = R[j]
    return out
