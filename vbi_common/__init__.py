"""vbi_common: the foundation below the FMU builders and the master.

Owns what both sides of the FMI boundary truly share and nothing else:

- :mod:`vbi_common.errors`: ``Problem``, ``ProblemCollector``, ``ScenarioError``,
  ``SimulationError`` (the two error types users see);
- :mod:`vbi_common.fmu_ports`: the port table of an FMU (``Port``) and the numpy-backed
  pythonfmu slave base; this module runs *inside* every pythonfmu FMU we build (the
  packager copies it next to the slave script);
- :mod:`vbi_common.packaging`: FMU packaging (``modelDescription.xml`` from a port table,
  the zip layout, the pythonfmu build);
- ``vbi_common/native/fmi2/``: the one model-independent FMI 2.0 co-simulation wrapper
  in C that every native FMU (bridge, vehicle) is compiled with.

May import: the standard library, numpy, pythonfmu (and fmpy nowhere). Never
``bridge_fmu``, ``vehicle_fmu`` or ``orchestrator`` (a test walks the imports).
"""

__version__ = "0.1.0"
