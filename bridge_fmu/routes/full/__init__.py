"""The full-order linear bridge (``[bridge] route = "full"``).

The bridge's FE equations ``M a + C v + K u = f`` are integrated directly, without
modal reduction, by an implicit Newmark or generalized-alpha method whose sparse
factorisation is kept per step size (:mod:`bridge_fmu.full_kernels`). The FMU has the
ports and outputs of the modal bridge FMU; it is a pythonfmu FMU (its slave needs
numpy and scipy in the importing Python).

Modules: ``spec`` (the ``[bridge.full]`` table), ``operators`` (path rows of the FE
model), ``build`` (model data and the FMU), ``vbi_full_bridge_slave`` (the slave).

May import: vbi_common, bridge_fmu (fe, paths, modal, full_kernels), numpy, scipy; the
slave only what travels with it (``full_kernels``, ``fmu_ports``, numpy, scipy, pythonfmu).
"""
