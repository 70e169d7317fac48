"""FMU packaging shared by every FMU we build.

- :mod:`.model_description`: units, descriptions, ``ModelStructure`` and the default
  experiment written from a port table (one implementation for pythonfmu and native FMUs);
- :mod:`.pythonfmu_build`: a pythonfmu FMU whose ``resources/`` carries the slave script,
  its runtime modules and model data.

May import: the standard library, pythonfmu, and ``vbi_common.errors`` / ``vbi_common.fmu_ports``.
"""
