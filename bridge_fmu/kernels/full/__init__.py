"""Run-time kernels of the full-order bridge FMU: pure functions over numpy/scipy arrays.

Copied into every full-order bridge FMU as the top-level package ``full_kernels``; it
imports numpy, scipy and its own modules only.

May import: numpy, scipy and its own modules only (it runs inside the FMU).
"""

from .contacts import PathOperator, load_vector, locate, point_values, powers
from .newmark import METHODS, NewmarkMethod, StepMatrices, generalized_alpha, initial_acceleration, newmark_step

__all__ = ["PathOperator", "locate", "load_vector", "point_values", "powers", "METHODS", "NewmarkMethod",
           "StepMatrices", "generalized_alpha", "initial_acceleration", "newmark_step"]
