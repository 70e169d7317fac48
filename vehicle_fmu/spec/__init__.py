"""What a ``[vehicle]`` table may say, validated into a frozen :class:`~vehicle_fmu.spec.vehicle.VehicleSpec`.

:mod:`~vehicle_fmu.spec.vehicle` holds the spec and :func:`~vehicle_fmu.spec.vehicle.parse_vehicle`,
which reads the keys every vehicle shares and hands the table to the parser of its type
(:mod:`~vehicle_fmu.spec.vehicle_types`); ``irregularity`` reads the profile components,
``contact_paths`` the ``path`` / ``paths`` keys, ``csv_columns`` the CSV files they name
(axle lists, measured profiles). Every key is read through :class:`vbi_common.keys.KeyTable`.

May import: ``vbi_common``, numpy, ``vehicle_fmu.vehicle_kernels`` (to assemble and check the
model) and its own modules.
"""
