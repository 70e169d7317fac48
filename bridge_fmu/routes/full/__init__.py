"""The full-order linear bridge (``[bridge] route = "full"``).

The bridge's FE equations ``M a + C v + K u = f`` are integrated directly, without
modal reduction, by an implicit Newmark or generalized-alpha method whose sparse
factorisation is kept per step size (:mod:`bridge_fmu.kernels.full`). The FMU has the
ports and outputs of the modal bridge FMU; it is a pythonfmu FMU (its slave needs
numpy and scipy in the importing Python).

Modules: ``build`` (model data and the FMU), ``vbi_full_bridge_slave`` (the slave). The
``[bridge.full]`` table is :mod:`bridge_fmu.spec.full`, the path rows of the FE model
:mod:`bridge_fmu.model.operators`.

May import: vbi_common, bridge_fmu (spec, model, reduction, kernels.full), numpy, scipy; the
slave only what travels with it (``full_kernels``, ``fmu_ports``, numpy, scipy, pythonfmu).
"""
