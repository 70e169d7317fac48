"""Pure-numpy vehicle kernels (no FMI): the generic model, its library, irregularity, stepping.

``model`` is the generic vehicle (matrices, contact laws, static equilibrium) that every
room builds on; ``naming`` the port names the builder and the slave share. The rooms:

* ``models/``: the model library (``library``: moving forces, sprung mass, quarter car,
  HSLM), the multibody ``assembly`` with its ``longitudinal`` load path, road vehicles
  (``road``) and rail cars and trains (``rail``);
* ``irregularity/``: spectra (``spectra``), the seeded random harmonics (``harmonics``),
  deterministic shapes (``profiles``) and the profile of each contact built from a
  scenario's components (``build``);
* ``stepping/``: longitudinal ``kinematics``, the Runge-Kutta ``integrate`` of one
  exchange interval, the ``implicit`` contacts and the ``runtime`` the FMU adapter drives.

Copied into the vehicle FMU as the top-level package ``vehicle_kernels`` (subpackages
included), so modules here import each other relatively and need only numpy.

May import: numpy and its own modules only (it runs inside the FMU).
"""
