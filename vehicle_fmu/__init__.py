"""vbi-cosim vehicles: vehicle models (planar, or with left and right wheels) and the vehicle FMU.

* :mod:`vehicle_fmu.spec` validates a scenario's ``[vehicle]`` table
  (:func:`~vehicle_fmu.spec.vehicle.parse_vehicle`; the keys of each type, the
  irregularity components, the contact paths);
* :mod:`vehicle_fmu.build` builds the FMU (:func:`~vehicle_fmu.build.build_vehicle_fmu`,
  native by default, ``backend="python"`` for pythonfmu);
* :mod:`vehicle_fmu.vehicle_kernels` holds the pure-numpy generic model and its rooms
  ``models/`` (the model library), ``irregularity/`` and ``stepping/`` (kinematics,
  integrator, implicit contacts, runtime), copied into the FMU;
* ``vehicle_slave.py`` is the pythonfmu adapter that runs inside the FMU;
* ``vehicle_fmu/native/``: the C runtime of the native vehicle FMU (data layout in
  ``native/FORMAT.md``), fed by :mod:`vehicle_fmu.native_data` and packaged by
  :mod:`vehicle_fmu.native_fmu`.

See ``vehicle_fmu/README.md`` for the keys of every vehicle type.

May import: ``vbi_common``, numpy, scipy (and pythonfmu in the slave). Never
``orchestrator``: the master sees the vehicle only through FMI.
"""
