"""Load an imported FE model: dispatch an :class:`ImportSpec` to its reader."""

from __future__ import annotations

from bridge_fmu.fe import FEModel
from bridge_fmu.importers.keys import ImportSpec


def load_imported(imp: ImportSpec) -> FEModel:
    """The FEModel of an import (reads the files; errors name the file and key)."""
    if imp.kind == "ansys":
        from bridge_fmu.importers.ansys import load_ansys
        return load_ansys(imp)
    from bridge_fmu.importers.nastran import load_nastran
    return load_nastran(imp)
