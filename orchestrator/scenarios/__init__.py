"""scenarios: scenario and system files, from TOML to a System ready to run.

Owns: the scenario dataclasses (:mod:`.model`), typed table access (:mod:`.table`),
parsing and validation (:mod:`.parse`), the built-in default scenario
(:mod:`.builtin`), and building/caching the domain FMUs and connecting them
(:mod:`.systems`).

May import: ``vbi_common``, ``orchestrator.cosim``, ``orchestrator.references.checks``
(the ``[[reference]]`` tables), and ``bridge_fmu`` / ``vehicle_fmu`` to validate
their tables and build their FMUs (never to step a model).
"""
