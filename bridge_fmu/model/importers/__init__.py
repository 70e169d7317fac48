"""FE models from other programs: Matrix Market, ANSYS MAPDL ``.full``, NASTRAN OP4 + BDF, OpenSees.

``load.load_imported`` reads the files of an :class:`~bridge_fmu.spec.imported.ImportSpec`
(``ansys``: ansys-mapdl-reader, ``nastran``: pyyeti, both the optional extra ``fe``) into
the same :class:`~bridge_fmu.model.fe.FEModel` as the beam assembler; ``matrices`` reads
``type = "matrices"`` (Matrix Market files and CSV tables); ``opensees`` has OpenSees
assemble M and K of a model file, whose paths, vertical DOF and units ``opensees_layout``
reads and checks; ``checks`` holds the checks they share. Their keys are validated in
:mod:`bridge_fmu.spec.imported`, the unit systems in :mod:`bridge_fmu.spec.units`.

May import: vbi_common, bridge_fmu (spec, model, kernels.opensees), numpy, scipy, and the
optional ansys-mapdl-reader, pyyeti and openseespy.
"""
