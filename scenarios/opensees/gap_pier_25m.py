"""A 25 m deck over a pier with a clearance: a support that acts only once the deck sags into it.

OpenSeesPy model for vbi-cosim (``[bridge] type = "opensees"``). The R2 beam of
REFERENCES.md (E = 3.5e10 Pa, I = 1.3901 m^4, 18358 kg/m), simply supported at
x = 0 and x = 25 m, planar (-ndm 2 -ndf 3, y up), 40 elasticBeamColumn elements with
consistent mass. Under midspan a pier bearing leaves a clearance of GAP below the
deck (measured in the dead-load state, from which the co-simulation starts): a
zeroLength spring of ElasticPPGap material (compression only, stiffness K_PIER
after the gap closes). Below GAP of sag the model is the plain simply supported
beam, beyond it the deck bears on the pier: the response to traffic is nonlinear.
Rayleigh damping of 2 % at 4 and 40 Hz (initial stiffness), OpenSees' own.
"""

import math

import openseespy.opensees as ops

L = 25.0                 # m
E = 3.5e10               # Pa
I = 1.3901               # m^4
A = 1.0                  # m^2 (horizontal DOFs fixed: plane bending only)
MU = 18358.0             # kg/m
N_ELEMENTS = 40
GAP = 0.5e-3             # m: clearance between deck and pier bearing
K_PIER = 2.0e9           # N/m: bearing stiffness once in contact
MID = N_ELEMENTS // 2 + 1
GROUND = 1000

ops.wipe()
ops.model("basic", "-ndm", 2, "-ndf", 3)
for i in range(N_ELEMENTS + 1):
    ops.node(i + 1, L * i / N_ELEMENTS, 0.0)
    ops.fix(i + 1, 1, 1 if i in (0, N_ELEMENTS) else 0, 0)
ops.geomTransf("Linear", 1)
for i in range(N_ELEMENTS):
    ops.element("elasticBeamColumn", i + 1, i + 1, i + 2, A, E, I, 1, "-mass", MU, "-cMass")

# the pier bearing: deck node MID on a compression-only spring with a clearance
ops.node(GROUND, L / 2, 0.0)
ops.fix(GROUND, 1, 1, 1)
ops.uniaxialMaterial("ElasticPPGap", 1, K_PIER, -1.0e12, -GAP)       # compression: Fy < 0, gap < 0
ops.element("zeroLength", 1000, GROUND, MID, "-mat", 1, "-dir", 2)    # strain = deck deflection (up +)

zeta, f1, f2 = 0.02, 4.0, 40.0
w1, w2 = 2 * math.pi * f1, 2 * math.pi * f2
ops.rayleigh(2 * zeta * w1 * w2 / (w1 + w2), 0.0, 2 * zeta / (w1 + w2), 0.0)

paths = [list(range(1, N_ELEMENTS + 2))]
vertical_dof = 2
units = "SI"
