"""A full-FE time history with OpenSeesPy: the usual open alternative to vbi-cosim.

A simply supported beam of elasticBeamColumn elements with consistent mass, a moving
constant force applied as nodal Path time series (consistent Hermite nodal loads at
every time step), Newmark average acceleration, the whole history in one
``analyze()`` call, midspan deflection from a recorder.

OpenSeesPy is an optional extra (``pip install -e ".[bench]"``) and needs the Debian
packages libblas3 and liblapack3.
"""

from __future__ import annotations

import os
import tempfile

import numpy as np


def available() -> bool:
    try:
        import openseespy.opensees  # noqa: F401
        return True
    except Exception:  # ImportError, or a missing system library raised as OSError/RuntimeError
        return False


def moving_force_midspan(length: float, EI: float, mu: float, n_el: int, speed: float, force: float,
                         dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Midspan deflection history of a force crossing a simply supported beam.

    Parameters
    ----------
    length, EI, mu : float
        Span (m), flexural rigidity (N m^2), mass per length (kg/m).
    n_el : int
        Number of elements (even, so that a node sits at midspan).
    speed, force : float
        m/s; N, positive downward... given as the vertical load on the deck (< 0 down).
    dt : float
        Time step, s.

    Returns
    -------
    t, uz : ndarray
        Times (s) and midspan vertical displacement (m, up positive), while the force is on.
    """
    import openseespy.opensees as ops

    n_steps = int(np.ceil(length / speed / dt))
    le = length / n_el
    ops.wipe()
    ops.model("basic", "-ndm", 2, "-ndf", 3)
    for i in range(n_el + 1):
        ops.node(i, i * le, 0.0)
    ops.fix(0, 1, 1, 0)
    ops.fix(n_el, 0, 1, 0)
    ops.geomTransf("Linear", 1)
    E = 1.0
    area = 1e6 * EI / length**2          # axially stiff; axial motion plays no part
    for e in range(n_el):
        ops.element("elasticBeamColumn", e, e, e + 1, area, E, EI, 1, "-mass", mu, "-cMass")
    # consistent nodal loads of the moving force at every time step
    t = np.arange(n_steps + 1) * dt
    s = np.minimum(speed * t, length)
    e = np.minimum((s / le).astype(int), n_el - 1)
    xi = (s - e * le) / le
    N = np.stack([1 - 3 * xi**2 + 2 * xi**3, le * (xi - 2 * xi**2 + xi**3),
                  3 * xi**2 - 2 * xi**3, le * (-(xi**2) + xi**3)], axis=1) * force
    on = speed * t <= length
    N[~on] = 0.0
    fy = np.zeros((n_el + 1, t.size))
    mz = np.zeros((n_el + 1, t.size))
    cols = np.arange(t.size)
    np.add.at(fy, (e, cols), N[:, 0])
    np.add.at(mz, (e, cols), N[:, 1])
    np.add.at(fy, (e + 1, cols), N[:, 2])
    np.add.at(mz, (e + 1, cols), N[:, 3])
    tag = 1
    for node in range(n_el + 1):
        for dof_values, dof in ((fy[node], (0.0, 1.0, 0.0)), (mz[node], (0.0, 0.0, 1.0))):
            if not np.any(dof_values):
                continue
            ops.timeSeries("Path", tag, "-dt", dt, "-values", *dof_values.tolist())
            ops.pattern("Plain", tag, tag)
            ops.load(node, *dof)
            tag += 1
    with tempfile.TemporaryDirectory() as tmp:
        out = os.path.join(tmp, "mid.out")
        ops.recorder("Node", "-file", out, "-time", "-node", n_el // 2, "-dof", 2, "disp")
        ops.constraints("Plain")
        ops.numberer("RCM")
        ops.system("BandSPD")
        ops.test("NormDispIncr", 1e-12, 10)
        ops.algorithm("Linear")
        ops.integrator("Newmark", 0.5, 0.25)
        ops.analysis("Transient")
        status = ops.analyze(n_steps, dt)
        ops.wipe()                        # flushes and closes the recorder
        if status != 0:
            raise RuntimeError(f"OpenSees analyze() returned {status}")
        data = np.loadtxt(out, ndmin=2)
    return data[:, 0], data[:, 1]
