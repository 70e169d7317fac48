"""Bridges modelled in OpenSees (``[bridge] type = "opensees"``, ``model = "bridge_model.py"``).

The model file is the user's own OpenSeesPy script, run as OpenSees runs an input
file: top to bottom, as ``python bridge_model.py`` would, in a fresh namespace after
``ops.wipe()`` (it may ``import openseespy.opensees as ops`` and wipe again itself).
It runs with the rights of the process, so use only files you trust; vbi-cosim never
executes code from a scenario string. Besides the model, the file defines at module
level:

* ``paths = [[n1, n2, ...], ...]``: the deck nodes of each path, in order, path 1
  first (a flat list is one path). Consecutive nodes must be joined by an
  ``elasticBeamColumn`` or ``dispBeamColumn`` element, the path straight and level; the
  path coordinate s is the arc length from the first node;
* ``vertical_dof`` (optional): the DOF of the vertical displacement, up positive;
  default 2 (y) for ``-ndm 2 -ndf 3`` models, 3 (z) for ``-ndm 3 -ndf 6``;
* ``units`` (optional): the model's consistent unit system, ``"SI"`` (default),
  ``"mm-t-s"``, ``"m-t-s"`` (kN), ... or ``{length = m, mass = kg, force = N}`` as for the
  importers (:mod:`bridge_fmu.spec.units`). Ports stay SI.

Whatever the file analyses itself (a gravity analysis, ``loadConst``) stays: the
routes start from the state it leaves, and deflections are measured from it.

Routes on the same file:

* ``route = "opensees"``: OpenSees integrates the model (nonlinear materials and
  elements allowed) and the FMU applies the contact loads each exchange interval
  (``build``, ``vbi_opensees_bridge_slave``; kernels in ``bridge_fmu/kernels/opensees``).
  A pythonfmu FMU; one instance per process, no FMU state;
* ``route = "modal"`` and ``"full"``: M and K from OpenSees' own assembly, linearised at
  the file's final state (:mod:`bridge_fmu.model.importers.opensees`), reduced or
  integrated like any FE model.

Modules here: ``build`` (model data and FMU), ``vbi_opensees_bridge_slave``. Elsewhere:
the keys in :mod:`bridge_fmu.spec.opensees`, what the file defines (checked) in
:mod:`bridge_fmu.model.importers.opensees_layout`, M, K and the FEModel in
:mod:`bridge_fmu.model.importers.opensees`.

May import: vbi_common, bridge_fmu (spec, model, reduction, routes.full, kernels), numpy,
scipy, openseespy; the slave only what travels with it (``opensees_kernels``,
``full_kernels``, ``fmu_ports``, numpy, openseespy, pythonfmu).
"""
