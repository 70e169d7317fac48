"""Run-time kernels of the OpenSees bridge route: the one OpenSees domain of a process,
running a model file, and advancing it over an exchange interval under moving loads.

Copied into every OpenSees-route bridge FMU as the top-level package
``opensees_kernels`` and used by the builder (:mod:`bridge_fmu.routes.opensees`) to run the
model file for its layout and matrices.

May import: numpy, openseespy and its own modules only (it runs inside the FMU).
"""

from .domain import DomainBusy, claim_domain, domain_owner, release_domain, run_model_file
from .stepping import AnalysisOptions, IntervalLoads, advance, setup_transient

__all__ = ["DomainBusy", "claim_domain", "domain_owner", "release_domain", "run_model_file", "AnalysisOptions",
           "IntervalLoads", "advance", "setup_transient"]
