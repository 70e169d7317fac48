"""A vehicle in motion: kinematics, one exchange interval of integration, implicit contacts.

``kinematics`` (constant speed or acceleration, braking to rest), ``integrate`` (RK4
substeps of one interval), ``implicit`` (contacts solved against the bridge's
compliance over the interval) and ``runtime`` (what the FMU adapter drives).

May import: numpy, ``vehicle_kernels.model``, ``vehicle_kernels.irregularity`` and its own
modules (it runs inside the FMU).
"""
