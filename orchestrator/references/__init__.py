"""references: independent solutions and the checks a scenario's ``[[reference]]`` names.

Owns: the ``[[reference]]`` tables and their statistics (:mod:`.checks`), the
monolithic solver (bridge modes and vehicle equations as one ODE system,
:mod:`.monolithic`) and the static sag of a vehicle crawling across
(:mod:`.static`).

May import: ``vbi_common``, numpy, scipy, and the specs and physics kernels of
``bridge_fmu`` and ``vehicle_fmu`` (an independent solve of the same equations), never
an FMU and never ``orchestrator.cosim``.
"""
