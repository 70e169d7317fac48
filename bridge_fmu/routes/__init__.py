"""The three ways a bridge FMU integrates its model, one folder each: builder and slave.

* ``modal`` (``route = "modal"``, the default): the modal model, stepped exactly; the
  native FMU (C runtime ``bridge_fmu/native``, model file ``native_data``) or the
  pythonfmu FMU (``vbi_bridge_slave``); the contact compliance ports (``compliance``);
* ``full`` (``route = "full"``): the FE equations integrated by Newmark or
  generalized-alpha (``vbi_full_bridge_slave``);
* ``opensees`` (``route = "opensees"``): OpenSees integrates the user's model file
  (``vbi_opensees_bridge_slave``).

Each ``build`` writes the model data its slave runs on and packages the FMU; it is called
by :func:`bridge_fmu.build.build_bridge_fmu` with the port table. The slaves are thin
pythonfmu adapters over :mod:`bridge_fmu.kernels`.

May import: ``vbi_common``, ``bridge_fmu.spec``, ``bridge_fmu.model``, ``bridge_fmu.reduction``,
``bridge_fmu.kernels``, numpy, scipy; a slave only what travels with it into the FMU (its
kernels under their bare names, ``fmu_ports``, numpy, scipy or openseespy, pythonfmu).
"""
