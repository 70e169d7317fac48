"""The modal route (``route = "modal"``, the default): the bridge reduced to modes.

``build`` writes the model data (:func:`~bridge_fmu.routes.modal.build.model_data`) and
builds the FMU: native (``native_fmu``, the C runtime of ``bridge_fmu/native`` on the model
file of ``native_data``) or pythonfmu (the slave ``vbi_bridge_slave`` over
:mod:`bridge_fmu.kernels.modal`). ``compliance`` adds the contact compliance ports that
implicit contacts need (both backends).

May import: ``vbi_common``, ``bridge_fmu.spec``, ``bridge_fmu.reduction``,
``bridge_fmu.kernels.modal``, numpy; the slave only ``bridge_kernels``, ``fmu_ports``,
numpy and pythonfmu.
"""
