"""The spatial keys of a beam's ``[bridge]`` table: torsion, axial DOFs,
longitudinal contact forces, support reactions.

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

from typing import Any

from bridge_fmu.spec.common import is_whole
from vbi_common.keys import KeyTable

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


def parse_spatial(t: KeyTable, n_spans: int) -> dict:
    """Validate the spatial keys of a beam of ``n_spans`` spans; returns the BridgeSpec fields they set."""
    kw: dict[str, Any] = {}
    has_gj, has_im = t.has("GJ"), t.has("polar_mass_moment")
    t.allow("GJ", "polar_mass_moment", "EA", "fixed_bearing")
    if has_gj != has_im:
        missing = "polar_mass_moment" if has_gj else "GJ"
        t.problem(missing, "missing: St. Venant torsion needs both GJ (N m^2) and polar_mass_moment (kg m^2/m)")
    elif has_gj and n_spans:
        kw["GJ"] = t.numbers("GJ", "N m^2", n_spans, positive=True, each="span") or ()
        kw["polar_mass_moment"] = t.numbers("polar_mass_moment", "kg m^2/m", n_spans, positive=True, each="span") or ()
    axial = t.boolean("axial", False) is True
    kw["axial"] = axial
    if axial and not t.has("EA"):
        t.problem("EA", "missing: axial = true needs the axial rigidity EA in N (one per span)")
    elif t.has("EA") and not axial:
        t.problem("EA", "applies to axial = true only")
    elif axial and n_spans:
        kw["EA"] = t.numbers("EA", "N", n_spans, positive=True, each="span") or ()
    fb = t.data.get("fixed_bearing")
    if t.has("fixed_bearing"):
        if not axial:
            t.problem("fixed_bearing", "applies to axial = true only")
        elif not is_whole(fb) or not 1 <= fb <= n_spans + 1:
            t.problem("fixed_bearing", f"expected a support number from 1 to {n_spans + 1}, got {fb!r}")
        else:
            kw["fixed_bearing"] = fb
    kw.update(parse_contact_forces(t))
    return kw


def parse_contact_forces(t: KeyTable) -> dict:
    """``horizontal_forces``, ``contact_height`` and ``reactions`` (beams and grillage decks)."""
    horizontal = t.boolean("horizontal_forces", False) is True
    kw: dict[str, Any] = {"horizontal_forces": horizontal}
    t.allow("contact_height")
    if t.has("contact_height"):
        if not horizontal:
            t.problem("contact_height", "applies to horizontal_forces = true only")
        else:
            h = t.number("contact_height", "m")
            if h is not None:
                kw["contact_height"] = h
    kw["reactions"] = t.boolean("reactions", False) is True
    return kw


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
