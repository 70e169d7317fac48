"""ssp: SSP 1.0 packages of a scenario (export) and running one with our master (import).

Owns: :mod:`.package` (``SystemStructure.ssd`` written from a System, read back into one)
and :mod:`.ssd` (the SSP namespaces and typed reading of an SSD's elements).

May import: ``vbi_common``, ``orchestrator.cosim``, ``orchestrator.scenarios``.
"""
