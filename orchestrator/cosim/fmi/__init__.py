"""The FMUs as files and as instances: the one chokepoint for FMI calls.

``fmu_info`` reads what a model description declares (before anything runs, its
problems are ScenarioErrors); ``adapter`` is the only module that loads an FMU's
library, resolves its FMI functions (the pointers the compiled loop calls) and turns a
status into an :class:`~orchestrator.cosim.fmi.adapter.FmiCallError`; ``instances``
hands out instantiated adapters, fresh or reset across a sweep's runs; ``archive``
checks a zip (FMU, SSP package) before a byte of it is written. Only ``adapter`` and
``fmu_info`` import fmpy.
"""
