"""The 25 m beam of ss_beam_25m.py as a 3D model (-ndm 3 -ndf 6, z up), deck along +x.

Only the vertical bending DOFs (uz, theta_y) are free: the slope along the path is
dw/dx = -theta_y, the sign vbi-cosim must get right in 3D.
"""

import openseespy.opensees as ops

L, E, G, I, A, MU, N_ELEMENTS = 25.0, 3.5e10, 1.4e10, 1.3901, 1.0, 18358.0, 40

ops.wipe()
ops.model("basic", "-ndm", 3, "-ndf", 6)
for i in range(N_ELEMENTS + 1):
    ops.node(i + 1, L * i / N_ELEMENTS, 0.0, 0.0)
    support = i in (0, N_ELEMENTS)
    ops.fix(i + 1, 1, 1, 1 if support else 0, 1, 0, 1)
ops.geomTransf("Linear", 1, 0.0, 1.0, 0.0)      # local z along global y: Iy bends in the x-z plane
for i in range(N_ELEMENTS):
    ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, G, 1.0, I, I, 1, "-mass", MU, "-cMass")

paths = [list(range(1, N_ELEMENTS + 2))]
