"""cosim: the co-simulation master and the one chokepoint for FMI calls.

Owns: reading FMU model descriptions (:mod:`.fmu_info`), the FMI adapter that every
FMI call goes through (:mod:`.fmi`), system assembly and its checks (:mod:`.system`),
extrapolation stencils (:mod:`.extrapolation`), the master base and its schemes
(:mod:`.master`, :mod:`.schemes`), a run from instantiation to results
(:mod:`.runner`) and the result files (:mod:`.results`).

May import: ``vbi_common``, fmpy, numpy. Never ``bridge_fmu`` or ``vehicle_fmu``: the
master sees the FMUs only through FMI; nor any other ``orchestrator`` subpackage.
"""
