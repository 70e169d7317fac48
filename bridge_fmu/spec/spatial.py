"""The spatial keys of a beam's ``[bridge]`` table: torsion, axial DOFs,
longitudinal contact forces, support reactions; and the names of paths.

::

    [bridge]
    GJ = 2.0e10                  # N m^2, St. Venant torsional rigidity (one per span: a list)
    polar_mass_moment = 5.0e4    # kg m^2/m (both or neither); twist fixed at every support
    axial = true                 # axial DOFs, EA required; one bearing holds the beam
    EA = 2.5e11                  # N (one per span: a list)
    fixed_bearing = 1            # 1-based support fixed longitudinally (default 1)
    horizontal_forces = true     # inputs contact[k].Fx, contact[k].dFx
    contact_height = 1.2         # m above the beam axis where Fx acts (default 0)
    reactions = true             # outputs support[i].Rz (and support[i].Rx at the fixed bearing)

Every key is optional; a beam with none of them is the planar beam of
:mod:`bridge_fmu.model.fe`, unchanged.
"""

from __future__ import annotations

import math
from typing import Any

from vbi_common.errors import ProblemCollector

SPATIAL_KEYS = {"GJ", "polar_mass_moment", "axial", "EA", "fixed_bearing", "horizontal_forces", "contact_height",
                "reactions"}


class SpatialProperties:
    """What BridgeSpec derives from its spatial fields (a base class of it)."""

    @property
    def has_torsion(self) -> bool:
        """Monitors output ``twist``: beams with GJ, grillage decks."""
        return bool(self.GJ) or getattr(self, "grillage", None) is not None

    @property
    def reaction_names(self) -> tuple:
        """``support[i].Rz`` / ``.Rx`` / ``.Mx`` outputs of a beam with ``reactions = true`` (else empty)."""
        return reaction_names(self)

    @property
    def names_of_paths(self) -> tuple:
        """The name of each path, path 1 first (``path1``, ... unless named)."""
        return self.path_names or tuple(f"path{i + 1}" for i in range(self.n_paths or 0))


def _bool(problems: ProblemCollector, key: str, v: Any) -> bool:
    if not isinstance(v, bool):
        problems.add(key, f"expected true or false, got {v!r}")
        return False
    return v


def parse_spatial(table: dict, problems: ProblemCollector, key: str, n_spans: int, per_span) -> dict:
    """Validate the spatial keys of a beam; returns the BridgeSpec fields they set.

    ``per_span(problems, key, value, n_spans)`` validates one-per-span values (as EI).
    """
    kw: dict[str, Any] = {}
    has_gj, has_im = "GJ" in table, "polar_mass_moment" in table
    if has_gj != has_im:
        missing = "polar_mass_moment" if has_gj else "GJ"
        problems.add(f"{key}.{missing}", "missing: St. Venant torsion needs both GJ (N m^2) and "
                                         "polar_mass_moment (kg m^2/m)")
    elif has_gj and n_spans:
        kw["GJ"] = per_span(problems, f"{key}.GJ", table["GJ"], n_spans)
        kw["polar_mass_moment"] = per_span(problems, f"{key}.polar_mass_moment", table["polar_mass_moment"], n_spans)
    axial = _bool(problems, f"{key}.axial", table.get("axial", False))
    kw["axial"] = axial
    if axial and "EA" not in table:
        problems.add(f"{key}.EA", "missing: axial = true needs the axial rigidity EA in N (one per span)")
    elif "EA" in table and not axial:
        problems.add(f"{key}.EA", "applies to axial = true only")
    elif axial and n_spans:
        kw["EA"] = per_span(problems, f"{key}.EA", table["EA"], n_spans)
    if "fixed_bearing" in table:
        fb = table["fixed_bearing"]
        if not axial:
            problems.add(f"{key}.fixed_bearing", "applies to axial = true only")
        elif not isinstance(fb, int) or isinstance(fb, bool) or not 1 <= fb <= n_spans + 1:
            problems.add(f"{key}.fixed_bearing", f"expected a support number from 1 to {n_spans + 1}, got {fb!r}")
        else:
            kw["fixed_bearing"] = fb
    horizontal = _bool(problems, f"{key}.horizontal_forces", table.get("horizontal_forces", False))
    kw["horizontal_forces"] = horizontal
    if "contact_height" in table:
        h = table["contact_height"]
        if not horizontal:
            problems.add(f"{key}.contact_height", "applies to horizontal_forces = true only")
        elif not isinstance(h, (int, float)) or isinstance(h, bool) or not math.isfinite(h):
            problems.add(f"{key}.contact_height", f"expected a height in m above the beam axis, got {h!r}")
        else:
            kw["contact_height"] = float(h)
    kw["reactions"] = _bool(problems, f"{key}.reactions", table.get("reactions", False))
    return kw


def parse_path_names(paths: list, problems: ProblemCollector, key: str) -> tuple:
    """The ``name`` of every ``[[bridge.path]]`` (default ``path1``, ``path2``, ...), checked unique."""
    names = []
    for i, p in enumerate(paths):
        name = p.get("name", f"path{i + 1}")
        if not isinstance(name, str) or not name.isidentifier():
            problems.add(f"{key}.path[{i + 1}].name", f"expected a name of letters, digits and _, got {name!r}")
            name = f"path{i + 1}"
        elif name in names:
            problems.add(f"{key}.path[{i + 1}].name", f"path name {name!r} is used twice")
        names.append(name)
    return tuple(names)


def reaction_names(spec) -> tuple:
    """The reaction outputs a beam spec with ``reactions = true`` gets: ``support[i].Rz`` of every
    support with a vertical restraint, then ``support[i].Rx`` of the fixed bearing (axial beams),
    then ``support[i].Mx`` of every fork support (beams with torsion); the order of
    :func:`bridge_fmu.reduction.reactions.reaction_model`. A grillage numbers its bearings span end by span
    end, girder by girder (Mx at each with fork supports)."""
    if not spec.reactions:
        return ()
    grillage = getattr(spec, "grillage", None)
    if grillage is not None:          # one bearing per girder at every span end (bridge_fmu/model/grillage.py)
        n = grillage.n_girders
        held = [i * n + g for i, sup in enumerate(spec.supports) if sup.vertical > 0 for g in range(1, n + 1)]
        return tuple(f"support[{b}].Rz" for b in held) + \
            (tuple(f"support[{b}].Mx" for b in held) if grillage.fork_supports else ())
    names = tuple(f"support[{i}].Rz" for i, sup in enumerate(spec.supports, start=1) if sup.vertical > 0)
    forks = tuple(f"support[{i}].Mx" for i, sup in enumerate(spec.supports, start=1) if sup.vertical > 0) \
        if spec.has_torsion else ()
    return names + ((f"support[{spec.fixed_bearing}].Rx",) if spec.axial else ()) + forks
