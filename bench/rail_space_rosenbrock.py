"""The rail car in space: would a linearly implicit (Rosenbrock-W) treatment of the creep block
let the C core take fewer right-hand sides per 1 ms exchange step at the accuracy RK4 gives today?

    python -m bench.rail_space_rosenbrock [--speed V]

A prototype in numpy on the car's linearised equations (the matrices tests/rail/test_space_substeps.py
assembles: suspension, the table's cone and gravitational terms, the creep stiffness and damping
C_1 / v of Kalker's coefficients, the Hertz contacts at their tangent), so that the exact solution is
the matrix exponential. Two releases, each 1 s of 1 ms exchange steps: every wheelset 1 mm off centre
(the lateral and creep modes) and the car body 1 mm above its equilibrium (the wheel-on-rail modes).
Measured: the largest error of the creep forces (lateral release) and of the contact forces (vertical
release) over the run, as a fraction of their range, for

- RK4, the C core's integrator (vv_rk4_substep), at 3, 4, 5 and 8 substeps per exchange step (5 is what
  vv_substeps takes for this car at 70 m/s);
- ROS34PW2 (Rang and Angermann 2005, BIT 45: a 4-stage W-method of order 3 for any Jacobian
  approximation, L-stable), with the Jacobian of the creep block alone (each wheelset's lateral shift and
  yaw: -M^-1 K_creep, -M^-1 C_1 / v and their dx/dt = v rows), which leaves the suspension and the
  wheel-on-rail modes explicit (3 substeps per 1 ms would then resolve them); and with the whole
  linear Jacobian (a Rosenbrock method), at 2, 3, 4, 5 and 8 substeps.

The right-hand sides per exchange step (the C core's cost: 6.6e3 instructions each, 20 per step today)
are printed beside. Then the check the C core's RK4 must pass on creep alone: the hunting bogie of
tests/rail/test_bogie_hunting.py (its data imported) at 80 m/s on linear creep, whose wheelset[1].y the
product must follow to 1e-6 of its peak over 0.6 s (tests/rail/test_polach.py on Polach's law; exact here:
the matrix exponential), with RK4 at the substeps vv_substeps takes and fewer, and ROS34PW2 with the creep
block's Jacobian at the substeps its suspension alone would need at RK4_SAFETY. The tableau's order is
checked first on a nonlinear oscillator (3 for J = 0, any J, the exact J).
"""

from __future__ import annotations

import argparse

import numpy as np
import scipy.linalg as sl

H = 1e-3
T_END = 1.0
CAR = dict(type="rail_car", preset="ice3", speed=70.0, start=0.0, wheel_radius=0.46, track_width=1.5065,
           wheel_profile={"type": "S1002"}, rail_profile={"type": "60E1"},
           creep={"type": "polach", "friction": 0.4}, initial_lateral_displacement=0.001)
#: ROS34PW2 (Rang and Angermann 2005): gamma, alpha (stage arguments), Gamma (off-diagonal), b.
GAMMA = 0.435866521508459
ALPHA = ((), (0.87173304301691801,), (0.84457060015369423, -0.11299064236484185), (0.0, 0.0, 1.0))
GAM = ((), (-0.87173304301691801,), (-0.90338057013044082, 0.054180672388095326),
       (0.24212380706095346, -1.2232505839045147, 0.54526025533510214))
B = (0.24212380706095346, -1.2232505839045147, 1.5452602553351020, 0.435866521508459)


def ros_step(f, jac, z, h):
    """One ROS34PW2 step of z' = f(z) with the Jacobian approximation ``jac`` (a matrix)."""
    lu = sl.lu_factor(np.eye(len(z)) - h * GAMMA * jac)
    ks = []
    for i in range(len(B)):
        zi = z + sum((a * k for a, k in zip(ALPHA[i], ks)), np.zeros_like(z))
        gi = sum((g * k for g, k in zip(GAM[i], ks)), np.zeros_like(z))
        ks.append(sl.lu_solve(lu, h * f(zi) + h * (jac @ gi)))
    return z + sum(b * k for b, k in zip(B, ks))


def order_check() -> list[tuple[str, float]]:
    """Observed order of ROS34PW2 on y'' = -y - y^3/2 + sin(y')/10 over 1 s (h = 0.05 -> 0.025)."""
    from scipy.integrate import solve_ivp

    def f(y):
        return np.array([y[1], -y[0] - 0.5 * y[0] ** 3 + 0.1 * np.sin(y[1])])

    def exact_j(y):
        return np.array([[0.0, 1.0], [-1.0 - 1.5 * y[0] ** 2, 0.1 * np.cos(y[1])]])

    ref = solve_ivp(lambda t, y: f(y), (0, 1), [1.0, 0.0], rtol=1e-13, atol=1e-13).y[:, -1]
    out = []
    for name, jac in (("J = 0", lambda y: np.zeros((2, 2))), ("J fixed, wrong", lambda y: np.array(
            [[0.3, -1.0], [2.0, -0.7]])), ("J exact", exact_j)):
        err = []
        for h in (0.05, 0.025):
            y = np.array([1.0, 0.0])
            for _ in range(round(1 / h)):
                y = ros_step(f, jac(y), y, h)
            err.append(np.abs(y - ref).max())
        out.append((name, float(np.log2(err[0] / err[1]))))
    return out


def linear_car(speed: float) -> dict:
    """The car's first-order matrix A, the creep block's Jacobian, outputs and the two releases."""
    from vehicle_fmu.spec.vehicle import load_vehicle
    from vehicle_fmu.vehicle_kernels.model import linear_contact_stiffness

    model = load_vehicle(dict(CAR, speed=speed)).model
    lat, W, n = model.lateral, model.contact_map, model.n_dofs
    minv = np.linalg.inv(model.mass)
    kc = linear_contact_stiffness(model, lat.release_state)
    creep_k, creep_c = lat.creep_stiffness, lat.creep_damping / speed
    K = model.stiffness + lat.profile_stiffness() + creep_k + W.T @ (kc[:, None] * W)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ K, -minv @ (model.damping + creep_c)]])
    creep_dofs = sorted(set(np.nonzero(np.abs(creep_c).sum(axis=1))[0]))
    jac = np.zeros_like(A)
    jac[n:, :n], jac[n:, n:] = -minv @ creep_k, -minv @ creep_c
    jac[creep_dofs, [n + j for j in creep_dofs]] = 1.0
    out_contact = np.hstack([kc[:, None] * W, np.zeros((len(kc), n))])
    out_creep = np.hstack([creep_k, creep_c])[creep_dofs]
    names = model.dof_names
    lateral = np.zeros(2 * n)
    lateral[[i for i in creep_dofs if names[i].endswith(".y")]] = 1e-3
    vertical = np.zeros(2 * n)
    vertical[names.index("body.z")] = 1e-3
    return dict(A=A, jac=jac, contact=out_contact, creep=out_creep, exact={},
                releases={"lateral": lateral, "vertical": vertical})


def linear_bogie(speed: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The bogie's first-order matrix A (frame and two wheelsets, lateral and yaw, linear creep), the creep
    block's Jacobian and the release (every lateral DOF 3 mm), as tests/rail/test_polach.py writes them."""
    from tests.rail import test_bogie_hunting as b

    a, bb, e, n = b.WHEELBASE / 2, b.SPACING / 2, b.TRACK / 2, 6
    minv = np.diag(1.0 / np.array([b.MF, b.IF, b.MW, b.IW, b.MW, b.IW]))
    K, creep_k, creep_c = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    for i, x in enumerate((a, -a)):
        lateral, yaw = np.zeros(n), np.zeros(n)
        lateral[[0, 1, 2 + 2 * i]] = [1.0, x, -1.0]
        yaw[[1, 3 + 2 * i]] = [bb, -bb]
        K += 2 * b.KY * np.outer(lateral, lateral) + 2 * b.KX * np.outer(yaw, yaw)
        jy, jp = 2 + 2 * i, 3 + 2 * i         # two wheels: -2 f22 (y'/v - yaw), -2 f11 e (e yaw'/v + gamma y/r0)
        creep_c[jy, jy], creep_k[jy, jp] = 2 * b.F / speed, -2 * b.F
        creep_c[jp, jp], creep_k[jp, jy] = 2 * b.F * e * e / speed, 2 * b.F * e * b.GAMMA / b.R0
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-minv @ (K + creep_k), -minv @ creep_c]])
    jac = np.zeros_like(A)
    jac[n:, :n], jac[n:, n:] = -minv @ creep_k, -minv @ creep_c
    jac[[2, 3, 4, 5], [n + 2, n + 3, n + 4, n + 5]] = 1.0
    return A, jac, np.concatenate([np.array([1.0, 0, 1.0, 0, 1.0, 0]) * 0.003, np.zeros(n)])


def bogie_rows(speed: float = 80.0, t_end: float = 0.6) -> list[tuple[str, float]]:
    """wheelset[1].y's largest error over ``t_end`` as a fraction of its peak, per integrator."""
    A, jac, z0 = linear_bogie(speed)
    no_damping = A.copy()
    no_damping[6:, 6:] = 0.0
    rate = np.hypot(np.abs(np.linalg.eigvals(no_damping)).max(), np.abs(np.linalg.eigvals(A[6:, 6:])).max())
    n_rk4 = int(np.ceil(H * rate / 0.15 - 1e-9))
    n_ros = int(np.ceil(H * np.abs(np.linalg.eigvals(A - jac)).max() / 0.15 - 1e-9))
    step = sl.expm(A * H)
    steps = round(t_end / H)

    def wheelset_y(advance):
        z, ys = z0.copy(), [z0[2]]
        for _ in range(steps):
            z = advance(z)
            ys.append(z[2])
        return np.array(ys)

    ref = wheelset_y(lambda z: step @ z)
    rows = [(f"RK4, {k} substeps{' (vv_substeps)' if k == n_rk4 else ''}", rk4(A, k)) for k in range(1, n_rk4 + 1)]
    rows += [(f"ROS34PW2, creep-block J, {k} substeps{' (the suspension at 0.15)' if k == n_ros else ''}",
              ros(A, jac, k)) for k in range(n_ros, n_rk4 + 1)]
    return [(label, float(np.abs(wheelset_y(adv) - ref).max() / np.abs(ref).max())) for label, adv in rows]


def run(A, z0, advance) -> np.ndarray:
    z, zs = z0.copy(), [z0]
    for _ in range(round(T_END / H)):
        z = advance(z)
        zs.append(z)
    return np.array(zs)


def rk4(A, n_sub):
    h = H / n_sub

    def advance(z):
        for _ in range(n_sub):
            k1 = A @ z
            k2 = A @ (z + 0.5 * h * k1)
            k3 = A @ (z + 0.5 * h * k2)
            k4 = A @ (z + h * k3)
            z = z + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
        return z
    return advance


def ros(A, jac, n_sub):
    h = H / n_sub

    def advance(z):
        for _ in range(n_sub):
            z = ros_step(lambda y: A @ y, jac, z, h)
        return z
    return advance


def error(car: dict, release: str, outputs: str, advance) -> float:
    """Largest error of the contact (or creep) forces against the exact solution over the run, as a fraction
    of their range (the largest of its members'). The linearised car's vertical and lateral motions do not
    couple: the lateral release moves the creep forces, the vertical the contact forces."""
    A, z0, out = car["A"], car["releases"][release], car[outputs]
    if release not in car["exact"]:
        step = sl.expm(A * H)
        car["exact"][release] = run(A, z0, lambda z: step @ z)
    fe = car["exact"][release] @ out.T
    fg = run(A, z0, advance) @ out.T
    return float(np.abs(fg - fe).max() / (fe.max(axis=0) - fe.min(axis=0)).max())


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speed", type=float, default=70.0)
    args = ap.parse_args(argv)
    for name, order in order_check():
        print(f"ROS34PW2 observed order, {name}: {order:.2f}")
    car = linear_car(args.speed)
    A, jac = car["A"], car["jac"]
    print(f"spectral radius {np.abs(np.linalg.eigvals(A)).max():.0f} 1/s (the wheel-on-rail modes); the creep "
          f"block's own {np.abs(np.linalg.eigvals(jac)).max():.0f} 1/s")
    cases = [(f"RK4, {n} substeps", 4 * n, rk4(A, n)) for n in (3, 4, 5, 8)]
    cases += [(f"ROS34PW2, creep-block J, {n} substeps", 4 * n, ros(A, jac, n)) for n in (2, 3, 4, 5, 8)]
    cases += [(f"ROS34PW2, whole linear J, {n} substeps", 4 * n, ros(A, A, n)) for n in (3, 5)]
    print("| integrator (1 ms step) | right-hand sides | lateral release: creep forces | vertical release: contact "
          "forces |")
    print("|---|---|---|---|")
    for label, rhs, advance in cases:
        lat, ver = error(car, "lateral", "creep", advance), error(car, "vertical", "contact", advance)
        print(f"| {label} | {rhs} | {lat:.2e} | {ver:.2e} |")
    print("\nThe hunting bogie at 80 m/s, linear creep: wheelset[1].y over 0.6 s, the product's check 1e-6 of the peak")
    print("| integrator (1 ms step) | largest error / peak |")
    print("|---|---|")
    for label, err in bogie_rows():
        print(f"| {label} | {err:.2e} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
