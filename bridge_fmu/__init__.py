"""vbi-cosim bridges: FE models, modal reduction and the bridge FMU.

* :mod:`bridge_fmu.spec` validates a scenario's ``[bridge]`` table
  (:func:`~bridge_fmu.spec.parse_bridge`);
* :mod:`bridge_fmu.fe`, :mod:`bridge_fmu.paths`, :mod:`bridge_fmu.importer`: the FE model
  (built-in beams, or M and K imported) and its load paths;
* :mod:`bridge_fmu.modal`: modal reduction; :mod:`bridge_fmu.report`: the table of
  ``vbi modes``;
* :mod:`bridge_fmu.build`: spec -> FE model -> modal model -> FMU;
* :mod:`bridge_fmu.bridge_kernels`: the pure-numpy run-time kernels (copied into the FMU);
  ``vbi_bridge_slave.py`` is the pythonfmu adapter that runs inside the FMU;
* ``bridge_fmu/native/``: the C runtime of the native bridge FMU.

May import: ``vbi_common``, numpy, scipy (and pythonfmu in the slave). Never
``orchestrator``: the master sees the bridge only through FMI.
"""
