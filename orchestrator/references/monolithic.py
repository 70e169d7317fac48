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
    from bridge_fmu.kernels.modal import evaluate_shapes, shape_values
    from bridge_fmu.build import modal_model
    from vehicle_fmu.vehicle_kernels.irregularity.build import build_contact_profiles
    from vehicle_fmu.vehicle_kernels.stepping.kinematics import contact_positions
    from vehicle_fmu.vehicle_kernels.model import accelerations, contact_forces, static_equilibrium

    bspec, vspec = scenario.bridge, scenario.vehicle
    bridge = modal_model(bspec)
    vm = vspec.model
    paths = [p - 1 for p in vspec.contact_paths]
    profile = build_contact_profiles(vspec.irregularity, vspec.seed, vspec.patch_length, vspec.contact_paths,
                                     vspec.irregularity_tracks)
    nm, nv, nc = bridge.n_modes, vm.n_dofs, vm.n_contacts
    w, z = bridge.omega, bridge.damping_ratio
    t0 = float(times[0])
    height = float(getattr(bspec, "contact_height", 0.0))
    horizontal = bool(vspec.horizontal_forces and getattr(bspec, "horizontal_forces", False))
    fx_shapes = [p.longitudinal_shapes(bridge.vectors, height) for p in bridge.fe.paths] if horizontal else None

    def kin(t):
        return contact_positions(t - t0, vspec.start, vspec.speed, vspec.acceleration, vm.contact_offsets)

    def shapes(s):
        phi = np.zeros((nc, nm))
        dphi = np.zeros((nc, nm))
        for k in range(nc):
            f, d, _ = evaluate_shapes(bridge.paths[paths[k]], s[k:k + 1])
            phi[k], dphi[k] = f[0], d[0]
        return phi, dphi

    def fx_rows(s):
        return np.array([shape_values(fx_shapes[paths[k]], s[k:k + 1])[0] for k in range(nc)])

    def forces(t, y):
        q, qd, x, xd = y[:nm], y[nm:2 * nm], y[2 * nm:2 * nm + nv], y[2 * nm + nv:]
        s, v, a = kin(t)
        phi, dphi = shapes(s)
        r_irr, slope = profile.evaluate(s)
        r = r_irr + phi @ q
        rd = slope * v + phi @ qd + v * (dphi @ q)
        if nv:
            xdd, F = accelerations(vm, x, xd, r, rd, a)
        else:
            xdd, F = np.zeros(0), contact_forces(vm, r - vm.contact_map @ x, rd - vm.contact_map @ xd)
        p = phi.T @ (-F)
        Fx = -vm.contact_longitudinal * a
        if horizontal:
            p = p + fx_rows(s).T @ Fx
        return p, xdd, F, Fx

    n_rhs = [0]

    def rhs(t, y):
        n_rhs[0] += 1
        p, xdd, _, _ = forces(t, y)
        q, qd = y[:nm], y[nm:2 * nm]
        qdd = p - 2 * z * w * qd - w * w * q
        return np.concatenate([qd, qdd, y[2 * nm + nv:], xdd])

    s0, _, a0 = kin(t0)
    x0 = static_equilibrium(vm, profile.evaluate(s0)[0], acc=a0) if nv else np.zeros(0)
    y0 = np.concatenate([np.zeros(2 * nm), x0, np.zeros(nv)])
    weight = max(abs(vm.weight), 1.0)
    q_scale = weight * np.max(np.abs(shape_values(bridge.paths[0], np.linspace(0, bridge.paths[0].length, 9)))) / \
        np.maximum(w * w, (w[w > 0].min() if np.any(w > 0) else 1.0) ** 2)
    atol = np.concatenate([q_scale, q_scale * np.maximum(w, 1.0), np.full(nv, 1e-3), np.full(nv, 1e-2)]) * atol_scale
    t_start = wallclock.perf_counter()
    sol = solve_ivp(rhs, (t0, float(times[-1])), y0, method=method, rtol=rtol, atol=atol, t_eval=times)
    if not sol.success:
        raise SimulationError(f"monolithic reference did not converge: {sol.message}", time=float(sol.t[-1]))
    wall = wallclock.perf_counter() - t_start
    series = _series(scenario, bridge, sol, nm, nc, paths, height, horizontal, forces, rhs, kin)
    Fz = series.pop("Fz")
    return MonolithicResult(sol.t, series, Fz, sol.y[2 * nm:2 * nm + nv].T, wall, n_rhs[0])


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
