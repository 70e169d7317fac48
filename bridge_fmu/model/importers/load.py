"""Load an imported FE model: dispatch an :class:`ImportSpec` to its reader."""

from __future__ import annotations

from bridge_fmu.model.fe import FEModel
from bridge_fmu.spec.imported import ImportSpec


def load_imported(imp: ImportSpec) -> FEModel:
    """The FEModel of an import (reads the files; errors name the file and key)."""
    if imp.kind == "ansys":
        from bridge_fmu.model.importers.ansys import load_ansys
        return load_ansys(imp)
    from bridge_fmu.model.importers.nastran import load_nastran
    return load_nastran(imp)
