"""vbi-cosim orchestrator: the FMI 2.0 co-simulation master, scenarios and the `vbi` CLI.

Subpackages, by concern (docs/architecture.md has the picture and the import rules):
``cosim`` (FMI adapter, system assembly, master, runner, results), ``scenarios``
(scenario files to a System), ``references`` (monolithic solver, reference tables),
``sweeps``, ``ssp`` and ``cli``. This module re-exports the public API.

Python API::

    import orchestrator as vbi

    scenario = vbi.load_scenario("scenarios/r2_sprung_mass.toml")
    system = vbi.to_system(scenario)                 # builds / reuses cached FMUs
    result = vbi.Orchestrator(system, vbi.run_options(scenario)).run()
    result.time, result["monitor.mid.uz"]            # numpy arrays

or, in one call, ``vbi.run_scenario(path, out_dir="results/r2")``.
"""

from orchestrator.cosim.loop.master import IterationOptions
from orchestrator.cosim.loop.schemes import SCHEMES
from orchestrator.cosim.results import Result, write_results
from orchestrator.cosim.runner import Orchestrator, RunOptions
from orchestrator.cosim.system import Connection, FmuInstance, Gradient, Recorded, System, assemble
from orchestrator.scenarios.model import DomainScenario, SystemScenario
from orchestrator.scenarios.parse import load_scenario, parse_scenario_text
from orchestrator.scenarios.systems import run_options, to_system
from vbi_common import __version__
from vbi_common.errors import Problem, ScenarioError, SimulationError

__all__ = [
    "Connection", "DomainScenario", "FmuInstance", "Gradient", "IterationOptions", "Orchestrator", "Problem",
    "Recorded", "Result", "RunOptions", "SCHEMES", "ScenarioError", "SimulationError", "System", "SystemScenario",
    "__version__", "assemble", "load_scenario", "parse_scenario_text", "run_options", "run_scenario", "to_system",
    "write_results",
]


def run_scenario(scenario, out_dir=None, cache_dir=None, progress: bool = False) -> "Result":
    """Load (if a path), build and run a scenario; write the result files if ``out_dir``.

    Parameters
    ----------
    scenario : str, Path, DomainScenario or SystemScenario
    out_dir : Path, optional
        Folder for results.csv, summary.json and plot.png.
    cache_dir : Path, optional
        FMU cache (default ``$VBI_FMU_CACHE`` or ``./fmus``).
    """
    from pathlib import Path

    if isinstance(scenario, (str, Path)):
        scenario = load_scenario(scenario)
    opts = run_options(scenario, output_dir=Path(out_dir) if out_dir is not None else None, progress=progress)
    return Orchestrator(to_system(scenario, cache_dir), opts, source=scenario.source).run()
