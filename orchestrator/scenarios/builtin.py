"""Built-in scenarios, so that ``vbi run --default`` works on a clean clone.

``default``: the smooth sprung-mass case of REFERENCES.md R2 (VBI-2D verification
set): a 5750 kg mass on a 1.595e6 N/m spring crossing a 25 m simply supported beam at
25 m/s. Reference peak midspan deflection -0.41855 mm at 0.436 s.
"""

from __future__ import annotations

DEFAULT = """\
name = "R2 smooth: sprung mass on a simply supported beam"

[bridge]
type = "beam"
spans = [25.0]                # m
EI = 4.865350e10              # N m^2 (E = 3.5e10 Pa, I = 1.3901 m^4)
mass_per_length = 18358.0     # kg/m
elements_per_span = 40
modes = 20
damping_ratio = 0.0

[[bridge.monitor]]
name = "mid"
s = 12.5                      # m

[vehicle]
type = "sprung_mass"
speed = 25.0                  # m/s
start = 0.0                   # m
mass = 5750.0                 # kg
stiffness = 1.595e6           # N/m

[coupling]
step = 1e-3                   # s
scheme = "gauss-seidel"
extrapolation = 1

[run]
output_interval = 1e-3        # s; stop_time: when the mass leaves the beam (1.0 s)
"""

#: Built-in scenarios by name.
BUILTIN: dict[str, str] = {"default": DEFAULT}
