"""Modal reduction of an FE model, and what is derived from the kept modes.

``modal`` builds the :class:`~bridge_fmu.reduction.modal.ModalModel` (mass-normalised
eigenmodes, static correction modes, damping); the lowest eigenpairs of large models come
from ``eigen`` (spectrum slicing with Sturm counts) or ``eigen_substructure`` (algebraic
substructuring for banded models); ``component_modes`` is the Craig-Bampton basis per span
of ``basis = "component"``. ``truncation`` measures how well a basis represents the bridge
(``vbi modes``); ``reactions`` gives the support reactions by virtual work, for the modal
and the full-order route. docs/reduction.md explains the choices.

May import: ``vbi_common``, ``bridge_fmu.spec``, ``bridge_fmu.model``, ``bridge_fmu.kernels``,
numpy, scipy, threadpoolctl.
"""
