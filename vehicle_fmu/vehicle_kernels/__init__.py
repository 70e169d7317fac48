"""Pure-numpy vehicle kernels (no FMI): models, irregularity, kinematics, integration.

Copied into the vehicle FMU as the top-level package ``vehicle_kernels``, so modules
here import each other relatively and need only numpy.

May import: numpy and its own modules only (it runs inside the FMU).
"""
