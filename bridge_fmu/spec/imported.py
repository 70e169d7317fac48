"""The ``[bridge]`` keys of imported FE models (``type = "ansys"`` and ``"nastran"``).

ANSYS MAPDL::

    [bridge]
    type = "ansys"
    file = "model.full"        # MAPDL .full file with M and K (WRFULL / EMATWRITE ... FULL)
    nodes = "model.cdb"        # node coordinates: a CDB archive or a CSV node,x,y,z (optional)
    units = "mm-t-s"           # or "SI" (default), "m-t-s", ..., or {length, mass, force}
    vertical_dof = "UZ"        # the DOF the paths deflect in

NASTRAN::

    [bridge]
    type = "nastran"
    op4 = "model.op4"          # KGG and MGG, or KAA and MAA (OUTPUT4)
    bdf = "model.bdf"          # GRID (coordinates, CD, PS), CORD2*, SPC1 / SPC cards
    matrices = ["KGG", "MGG"]  # optional: which pair (default: KGG/MGG if present, else KAA/MAA)
    spc = 1                    # optional: the SPC set id when the BDF holds several
    vertical_dof = "T3"

Paths are ``[[bridge.path]] nodes = [...]`` as for ``type = "matrices"``; without a
path the model can be inspected (``vbi modes``) but not loaded by a vehicle.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bridge_fmu.spec.units import UNIT_SYSTEMS, UnitSystem, parse_units
from vbi_common.errors import ProblemCollector

#: The bridge types these importers read.
IMPORT_TYPES = ("ansys", "nastran")
#: Keys of each type beyond the common ones.
IMPORT_KEYS = {
    "ansys": {"file", "nodes", "units", "vertical_dof"},
    "nastran": {"op4", "bdf", "matrices", "spc", "units", "vertical_dof"},
}
#: DOF names of each program, in their own order (ANSYS DOF keys 1..6, NASTRAN components 1..6).
DOF_NAMES = {
    "ansys": ("UX", "UY", "UZ", "ROTX", "ROTY", "ROTZ"),
    "nastran": ("T1", "T2", "T3", "R1", "R2", "R3"),
}
DEFAULT_VERTICAL = {"ansys": "UZ", "nastran": "T3"}
MATRIX_PAIRS = (("KGG", "MGG"), ("KAA", "MAA"))


@dataclass(frozen=True)
class ImportSpec:
    """A validated import of an FE model (files resolved, units known).

    Attributes
    ----------
    kind : str
        ``ansys`` or ``nastran``.
    file : Path, optional
        ANSYS ``.full`` file.
    nodes : Path, optional
        ANSYS node coordinates (``.cdb`` archive or CSV ``node,x,y,z``).
    op4, bdf : Path, optional
        NASTRAN matrices and bulk data.
    matrices : tuple of (str, str), optional
        NASTRAN stiffness and mass matrix names.
    spc : int, optional
        NASTRAN SPC set id.
    units : UnitSystem
    vertical_dof : str
    path_nodes : tuple of tuple of int
    """

    kind: str
    file: Path | None = None
    nodes: Path | None = None
    op4: Path | None = None
    bdf: Path | None = None
    matrices: tuple | None = None
    spc: int | None = None
    units: UnitSystem = UNIT_SYSTEMS["SI"]
    vertical_dof: str = "UZ"
    path_nodes: tuple = ()

    @property
    def main_key(self) -> str:
        return "bridge.file" if self.kind == "ansys" else "bridge.op4"

    def files(self) -> tuple:
        """Every file the model is read from (for build caching)."""
        return tuple(f for f in (self.file, self.nodes, self.op4, self.bdf) if f is not None)


def _file(problems: ProblemCollector, key: str, v: Any, base_dir: Path, what: str) -> Path | None:
    if v is None:
        problems.add(key, f"missing: {what}")
        return None
    if not isinstance(v, str) or not v:
        problems.add(key, f"expected a file path ({what}), got {v!r}")
        return None
    p = (base_dir / v).resolve()
    if not p.is_file():
        problems.add(key, f"file not found: {p}")
        return None
    return p


def parse_import(table: dict, problems: ProblemCollector, key: str, base_dir: Path,
                 path_nodes: tuple) -> ImportSpec | None:
    """Validate the import keys of a ``[bridge]`` table of type ``ansys`` or ``nastran``.

    Unknown keys are reported by the caller (``bridge_fmu.spec.bridge``); this checks the
    values of the keys in :data:`IMPORT_KEYS`.
    """
    kind = table["type"]
    start = len(problems.problems)
    base_dir = Path(base_dir)
    kw: dict[str, Any] = {"kind": kind, "path_nodes": tuple(path_nodes)}
    kw["units"] = parse_units(table.get("units"), problems, f"{key}.units")
    vd = table.get("vertical_dof", DEFAULT_VERTICAL[kind])
    if vd not in DOF_NAMES[kind]:
        problems.add(f"{key}.vertical_dof", f"expected one of {list(DOF_NAMES[kind][:3])} "
                                            f"(a displacement DOF), got {vd!r}")
    elif vd not in DOF_NAMES[kind][:3]:
        problems.add(f"{key}.vertical_dof", f"{vd!r} is a rotation; paths deflect in a displacement DOF "
                                            f"({list(DOF_NAMES[kind][:3])})")
    kw["vertical_dof"] = vd
    if kind == "ansys":
        kw["file"] = _file(problems, f"{key}.file", table.get("file"), base_dir, "the MAPDL .full file with M and K")
        if "nodes" in table:
            kw["nodes"] = _file(problems, f"{key}.nodes", table["nodes"], base_dir,
                                "node coordinates (.cdb archive or CSV node,x,y,z)")
        if path_nodes and "nodes" not in table:
            problems.add(f"{key}.nodes", "missing: paths need node coordinates (a .cdb archive or a CSV "
                                         "node,x,y,z)")
    else:
        kw["op4"] = _file(problems, f"{key}.op4", table.get("op4"), base_dir, "the OP4 file with KGG/MGG or KAA/MAA")
        kw["bdf"] = _file(problems, f"{key}.bdf", table.get("bdf"), base_dir, "the bulk data file with the GRID cards")
        mats = table.get("matrices")
        if mats is not None:
            if not (isinstance(mats, list) and len(mats) == 2 and all(isinstance(m, str) and m for m in mats)):
                problems.add(f"{key}.matrices", f"expected [stiffness, mass] matrix names such as "
                                                f"[\"KGG\", \"MGG\"], got {mats!r}")
            else:
                kw["matrices"] = (mats[0].upper(), mats[1].upper())
        spc = table.get("spc")
        if spc is not None:
            if not isinstance(spc, int) or isinstance(spc, bool) or spc < 1:
                problems.add(f"{key}.spc", f"expected an SPC set id (a whole number >= 1), got {spc!r}")
            else:
                kw["spc"] = spc
    if len(problems.problems) > start:
        return None
    return ImportSpec(**kw)
