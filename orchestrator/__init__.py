"""vbi-cosim orchestrator: the FMI 2.0 co-simulation master, scenarios and the `vbi` CLI."""

__version__ = "0.1.0"

from orchestrator.errors import ScenarioError, SimulationError

__all__ = ["ScenarioError", "SimulationError"]
