"""cosim: the co-simulation master and the one chokepoint for FMI calls.

Three rooms, and at the top the run and what it gives:

* :mod:`.fmi` - the FMUs as files and as instances: reading model descriptions
  (``fmu_info``), the adapter that loads an FMU, resolves its FMI functions and turns
  statuses into typed errors (``adapter``), instances kept across runs (``instances``),
  zip archives checked before they are unpacked (``archive``);
* :mod:`.coupling` - how the FMUs are coupled, computed once before the run:
  extrapolation stencils (``extrapolation``), the plan the loop executes (``plan``),
  the adaptive step control's settings (``step_control``), the interface-energy
  contacts, limits and summaries (``energy``);
* :mod:`.loop` - the run-time: the master and its schemes (``master``, ``schemes``),
  the compiled co-simulation loop that runs every exchange step and makes the per-step
  FMI calls (``native``, C), its failures as typed errors (``errors``);
* :mod:`.system` (the system of FMUs and its checks at assembly), :mod:`.runner`
  (``Orchestrator(system, options).run()``, from instantiation to results) and
  :mod:`.results` (the Result and its files).

May import: ``vbi_common``, fmpy, numpy. Never ``bridge_fmu`` or ``vehicle_fmu``: the
master sees the FMUs only through FMI; nor any other ``orchestrator`` subpackage.
"""
