"""Importers of FE models from other programs: ANSYS MAPDL ``.full`` and NASTRAN OP4 + BDF.

``keys`` validates the ``[bridge]`` keys of ``type = "ansys"`` and ``"nastran"`` into an
:class:`~bridge_fmu.importers.keys.ImportSpec`; ``load.load_imported`` reads the files
(``ansys``: ansys-mapdl-reader, ``nastran``: pyyeti, both the optional extra ``fe``)
into the same :class:`~bridge_fmu.fe.FEModel` as the beam assembler and the Matrix
Market importer; ``checks`` holds the checks they share, ``units`` the unit systems.

May import: vbi_common, bridge_fmu (fe, paths), numpy, scipy, and the optional
ansys-mapdl-reader and pyyeti.
"""
