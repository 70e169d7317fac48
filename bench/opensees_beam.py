"""A full-FE time history with OpenSeesPy: the usual open alternative to vbi-cosim.

A beam of elasticBeamColumn elements with consistent mass, simply supported at every
span end (a continuous viaduct for several spans), moving constant forces applied as
nodal Path time series (consistent Hermite nodal loads at every time step), Newmark
average acceleration, the whole history in one ``analyze()`` call, the deflection and
acceleration of one node from recorders.

OpenSees gets its best reasonable settings for a linear transient: algorithm
``Linear -factorOnce`` (the effective stiffness of Newmark with a constant step never
changes, so it is factorised once), a banded SPD solver, RCM numbering. Damping, if
any, is Rayleigh (``alpha M + beta K``) matched at two frequencies.

OpenSeesPy is an optional extra (``pip install -e ".[bench]"``) and needs the Debian
packages libblas3 and liblapack3.
"""

from __future__ import annotations

import os
import tempfile
from collections.abc import Sequence

import numpy as np


def available() -> bool:
    try:
        import openseespy.opensees  # noqa: F401
        return True
    except Exception:  # ImportError, or a missing system library raised as OSError/RuntimeError
        return False


def moving_forces(spans: Sequence[float], EI: float, mu: float, elements_per_span: int, speed: float,
                  loads: Sequence[float], offsets: Sequence[float], dt: float, n_steps: int, monitor_s: float,
                  rayleigh: tuple[float, float] | None = None, accel: bool = False
                  ) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """Deflection and acceleration history at one node under forces moving at constant speed.

    Parameters
    ----------
    spans : sequence of float
        Span lengths, m (supports at every span end).
    EI, mu : float
        Flexural rigidity (N m^2), mass per length (kg/m).
    elements_per_span : int
    speed : float
        m/s; force k is at ``speed t - offsets[k]`` (on the deck when within it).
    loads : sequence of float
        Vertical forces on the deck, N (< 0 down).
    dt, n_steps : float, int
        Time step (s) and number of steps.
    monitor_s : float
        Coordinate of the recorded node (must be a node), m.
    rayleigh : (alpha, beta), optional
        Rayleigh damping coefficients.
    accel : bool
        Record the acceleration as well (else ``az`` is None).

    Returns
    -------
    t, uz, az : ndarray
        Times (s), vertical displacement (m, up) and acceleration (m/s^2) of the node.
    """
    import openseespy.opensees as ops

    spans = [float(x) for x in spans]
    x_nodes = [0.0]
    supports = [0]
    for span in spans:
        le = span / elements_per_span
        x0 = x_nodes[-1]
        x_nodes += [x0 + (i + 1) * le for i in range(elements_per_span)]
        supports.append(len(x_nodes) - 1)
    x_nodes = np.array(x_nodes)
    n_nodes = x_nodes.size
    n_el = n_nodes - 1
    length = x_nodes[-1]
    mon = int(np.argmin(np.abs(x_nodes - monitor_s)))
    if abs(x_nodes[mon] - monitor_s) > 1e-9 * length:
        raise ValueError(f"monitor at {monitor_s} m is not a node")
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i, x in enumerate(x_nodes):
        ops.node(i, float(x), 0.0)
    ops.fix(0, 1, 1, 0)
    for i in supports[1:]:
        ops.fix(i, 0, 1, 0)
    ops.geomTransf("Linear", 1)
    area = 1e6 * EI / max(spans) ** 2          # axially stiff; axial motion plays no part
    for e in range(n_el):
        ops.element("elasticBeamColumn", e, e, e + 1, area, 1.0, EI, 1, "-mass", mu, "-cMass")
    # consistent nodal loads of every force at every time step
    t = np.arange(n_steps + 1) * dt
    fy = np.zeros((n_nodes, t.size))
    mz = np.zeros((n_nodes, t.size))
    cols = np.arange(t.size)
    for load, off in zip(loads, offsets):
        s = speed * t - off
        on = (s >= 0.0) & (s <= length)
        if not on.any():
            continue
        sc = np.clip(s, 0.0, length)
        e = np.clip(np.searchsorted(x_nodes, sc, side="right") - 1, 0, n_el - 1)
        le = x_nodes[e + 1] - x_nodes[e]
        xi = (sc - x_nodes[e]) / le
        N = np.stack([1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3),
                      3 * xi**2 - 2 * xi**3, le * (-(xi**2) + xi**3)], axis=1) * load
        N[~on] = 0.0
        np.add.at(fy, (e, cols), N[:, 0])
        np.add.at(mz, (e, cols), N[:, 1])
        np.add.at(fy, (e + 1, cols), N[:, 2])
        np.add.at(mz, (e + 1, cols), N[:, 3])
    tag = 1
    for node in range(n_nodes):
        for dof_values, dof in ((fy[node], (0.0, 1.0, 0.0)), (mz[node], (0.0, 0.0, 1.0))):
            if not np.any(dof_values):
                continue
            ops.timeSeries("Path", tag, "-dt", dt, "-values", *dof_values.tolist())
            ops.pattern("Plain", tag, tag)
            ops.load(node, *dof)
            tag += 1
    if rayleigh is not None:
        ops.rayleigh(rayleigh[0], 0.0, 0.0, rayleigh[1])
    with tempfile.TemporaryDirectory() as tmp:
        out_u = os.path.join(tmp, "u.out")
        out_a = os.path.join(tmp, "a.out")
        ops.recorder("Node", "-file", out_u, "-time", "-node", mon, "-dof", 2, "disp")
        if accel:
            ops.recorder("Node", "-file", out_a, "-node", mon, "-dof", 2, "accel")
        ops.constraints("Plain")
        ops.numberer("RCM")
        ops.system("BandSPD")
        ops.algorithm("Linear", "-factorOnce")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        status = ops.analyze(n_steps, dt)
        ops.wipe()                        # flushes and closes the recorders
        if status != 0:
            raise RuntimeError(f"OpenSees analyze() returned {status}")
        du = np.loadtxt(out_u, ndmin=2)
        az = np.loadtxt(out_a, ndmin=2)[:, 0] if accel else None
    return du[:, 0], du[:, 1], az


def rayleigh_for(zeta: float, f1: float, f2: float) -> tuple[float, float]:
    """Rayleigh (alpha, beta) with damping ratio ``zeta`` at frequencies f1 and f2 (Hz)."""
    w1, w2 = 2 * np.pi * f1, 2 * np.pi * f2
    return 2 * zeta * w1 * w2 / (w1 + w2), 2 * zeta / (w1 + w2)


def moving_force_midspan(length: float, EI: float, mu: float, n_el: int, speed: float, force: float,
                         dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Midspan deflection history (t, uz) of one force crossing a simply supported beam."""
    n_steps = int(np.ceil(length / speed / dt))
    t, u, _ = moving_forces([length], EI, mu, n_el, speed, [force], [0.0], dt, n_steps, length / 2)
    return t, u
