"""cosim: the co-simulation master and the one chokepoint for FMI calls.

Owns: reading FMU model descriptions (:mod:`.fmu_info`), the FMI adapter that loads
FMUs, resolves their FMI functions and turns statuses into errors (:mod:`.fmi`), FMU
instances kept across runs (:mod:`.instances`), system assembly and its checks
(:mod:`.system`), extrapolation stencils (:mod:`.extrapolation`), the plan of a scheme
(:mod:`.plan`), the master and its schemes (:mod:`.master`, :mod:`.schemes`), adaptive
exchange steps (:mod:`.step_control`: the settings of the controller), the compiled
co-simulation loop that runs every exchange step and makes the per-step FMI calls
(:mod:`.native`, C), the loop's failures as typed errors
(:mod:`.loop_error`), a run from instantiation to results (:mod:`.runner`) and the
result files (:mod:`.results`).

May import: ``vbi_common``, fmpy, numpy. Never ``bridge_fmu`` or ``vehicle_fmu``: the
master sees the FMUs only through FMI; nor any other ``orchestrator`` subpackage.
"""
