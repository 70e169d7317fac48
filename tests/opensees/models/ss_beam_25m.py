"""A simply supported 25 m beam in OpenSeesPy: the beam of REFERENCES.md R2.

Planar (-ndm 2 -ndf 3, y up), 40 elasticBeamColumn elements with consistent mass,
pinned at x = 0 and on a roller at x = 25 m. The horizontal DOF of every node is
fixed, so that the model has the bending modes of the Euler-Bernoulli beam only.
"""

import openseespy.opensees as ops

L = 25.0                 # m
E = 3.5e10               # Pa
I = 1.3901               # m^4
A = 1.0                  # m^2 (axial DOFs fixed: no effect)
MU = 18358.0             # kg/m
N_ELEMENTS = 40

ops.wipe()
ops.model("basic", "-ndm", 2, "-ndf", 3)
for i in range(N_ELEMENTS + 1):
    ops.node(i + 1, L * i / N_ELEMENTS, 0.0)
    support = i in (0, N_ELEMENTS)
    ops.fix(i + 1, 1, 1 if support else 0, 0)
ops.geomTransf("Linear", 1)
for i in range(N_ELEMENTS):
    ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, I, 1, "-mass", MU, "-cMass")

paths = [list(range(1, N_ELEMENTS + 2))]
vertical_dof = 2
units = "SI"
