"""Run-time kernels of the modal bridge FMU: pure functions over numpy arrays.

This package is copied into every pythonfmu modal bridge FMU (as the top-level package
``bridge_kernels``), so it imports nothing but numpy and its own modules. The build uses
its path shapes too (:mod:`bridge_fmu.model.paths`, :mod:`bridge_fmu.reduction`).

May import: numpy and its own modules only (it runs inside the FMU).
"""

from .compliance import contact_compliance, end_values, predicted_positions, start_compliance, velocity_compliance
from .integrator import ModalCoefficients, modal_coefficients, modal_step
from .shapes import PathShapes, evaluate_shapes, generalized_force, locate, path_response, powers, shape_values

__all__ = ["ModalCoefficients", "modal_coefficients", "modal_step", "PathShapes", "evaluate_shapes", "shape_values",
           "locate", "powers", "generalized_force", "path_response", "contact_compliance", "predicted_positions",
           "velocity_compliance", "start_compliance", "end_values"]
