"""vbi-cosim bridges: from a ``[bridge]`` table to a bridge FMU, in five rooms.

* ``spec/``: the ``[bridge]`` table validated into a frozen
  :class:`~bridge_fmu.spec.bridge.BridgeSpec` (:func:`~bridge_fmu.spec.bridge.parse_bridge`,
  one parser per bridge type); light, so reading a scenario imports no scipy;
* ``model/``: the FE model a spec describes (built-in beam ``fe``, ``grillage``, the load
  ``paths`` and their ``operators``; ``importers/`` for Matrix Market, ANSYS, NASTRAN and
  OpenSees models);
* ``reduction/``: modal reduction (``modal``), its eigensolvers (``eigen``,
  ``eigen_substructure``), the component basis, truncation measures and support reactions;
* ``kernels/``: what runs every step inside the pythonfmu FMUs, pure functions over arrays
  (``modal``, ``full``, ``opensees``; copied into the FMU as ``bridge_kernels``,
  ``full_kernels``, ``opensees_kernels``);
* ``routes/``: one builder and one pythonfmu slave per route (``modal``, ``full``,
  ``opensees``); the modal route also builds the native FMU;
* ``native/``: the C runtime of the native (default) bridge FMU.

At the top: :mod:`bridge_fmu.build` (spec -> FE model -> modal model -> the FMU of the
route), :mod:`bridge_fmu.ports` (the port table every route shares),
:mod:`bridge_fmu.build_key` (the cache key) and :mod:`bridge_fmu.report` (``vbi modes``).

May import: ``vbi_common``, numpy, scipy (and pythonfmu in the slaves). Never
``orchestrator``: the master sees the bridge only through FMI.
"""
