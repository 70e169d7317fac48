"""The ``[bridge]`` table of a grillage deck (``type = "grillage"``; docs/scenarios.md).

::

    [bridge]
    type = "grillage"
    spans = [20.0]                      # m, as a beam's (several: continuous)
    supports = ["pinned", "roller"]     # one per span end, as a beam's: under every girder
    elements_per_span = 40              # girder elements per span
    girders = [-2.5, 0.0, 2.5]          # lateral positions y of the girders, m, increasing (+y = left)
    # or: girders = 3 with girder_spacing = 2.5 (centred on the axis, y = 0)
    girder_EI = 8.0e9                   # N m^2, one value or one per girder
    girder_GJ = 1.0e9                   # N m^2, St. Venant torsion of a girder
    girder_mass_per_length = 6000.0     # kg/m
    girder_polar_mass_moment = 500.0    # kg m^2/m (default 0)
    cross_beam_spacing = 5.0            # m: cross beams at every span end and every 5 m
    cross_beam_EI = 2.0e9               # N m^2, bending in the vertical plane across the deck
    cross_beam_GJ = 2.0e8               # N m^2 (default 0)
    cross_beam_mass_per_length = 0.0    # kg/m (default 0: the deck's mass is the girders')
    cross_beam_polar_mass_moment = 0.0  # kg m^2/m (default 0)
    fork_supports = true                # the girders' twist held at the bearings (default true)

The common keys (modes, damping, paths, monitors, static modes, route, reactions,
horizontal forces) and the span geometry are those of a beam, checked by the same
functions (:mod:`bridge_fmu.spec.common`, :mod:`bridge_fmu.spec.beam`); the modal basis
keys and the beam's own section keys are not a grillage's.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bridge_fmu.spec.beam import GEOMETRY_KEYS, parse_geometry, parse_offset_paths
from bridge_fmu.spec.common import COMMON_KEYS, parse_outputs, parse_reduction, parse_route
from bridge_fmu.spec.spatial import parse_contact_forces
from vbi_common.errors import finite_number
from vbi_common.keys import KeyTable

#: Keys of a beam table that a grillage takes too (the same checks, the same key paths).
SHARED_KEYS = COMMON_KEYS | GEOMETRY_KEYS | {"horizontal_forces", "contact_height", "reactions"}
GIRDER_KEYS = {"girder_EI", "girder_GJ", "girder_mass_per_length", "girder_polar_mass_moment"}
CROSS_KEYS = {"cross_beam_spacing", "cross_beam_EI", "cross_beam_GJ", "cross_beam_mass_per_length",
              "cross_beam_polar_mass_moment"}
GRILLAGE_KEYS = SHARED_KEYS | GIRDER_KEYS | CROSS_KEYS | {"girders", "girder_spacing", "fork_supports"}
#: (key, required, zero allowed)
_GIRDER_PROPS = (("girder_EI", True, False), ("girder_GJ", True, True), ("girder_mass_per_length", True, False),
                 ("girder_polar_mass_moment", False, True))
_CROSS_PROPS = (("cross_beam_EI", True, False), ("cross_beam_GJ", False, True),
                ("cross_beam_mass_per_length", False, True), ("cross_beam_polar_mass_moment", False, True))


@dataclass(frozen=True)
class GrillageSpec:
    """The grillage's own keys, validated (SI units; per girder tuples, girder 1 at the smallest y)."""

    girders: tuple                    # lateral positions y, m, increasing
    EI: tuple                         # per girder, N m^2
    GJ: tuple
    mass_per_length: tuple            # kg/m
    polar_mass_moment: tuple          # kg m^2/m
    cross_beam_spacing: float | None  # m; None with one girder
    cross_EI: float = 0.0
    cross_GJ: float = 0.0
    cross_mass_per_length: float = 0.0
    cross_polar_mass_moment: float = 0.0
    fork_supports: bool = True

    @property
    def n_girders(self) -> int:
        return len(self.girders)


_UNITS = {"EI": "N m^2", "GJ": "N m^2", "mass_per_length": "kg/m", "polar_mass_moment": "kg m^2/m"}


def _unit(name: str) -> str:
    return next(u for k, u in _UNITS.items() if name.endswith(k))


def parse_grillage(t: KeyTable, base_dir: Path) -> dict:
    """The BridgeSpec fields of a grillage table: the keys it shares with a beam, then the deck's own
    (``grillage``: None after a problem). ``base_dir``: unused, a grillage reads no files."""
    start = len(t.problems.problems)
    kw = parse_reduction(t)
    kw.update(parse_offset_paths(t))
    kw.update(parse_geometry(t)[0])
    kw.update(parse_route(t, "grillage")[1])
    kw.update(parse_contact_forces(t))
    kw.update(parse_outputs(t, len(kw["path_offsets"]), sum(kw["spans"]) if kw["spans"] else None))
    shared = kw if len(t.problems.problems) == start else None     # the span geometry, where it is valid
    deck = _deck(t, shared)
    kw.update(grillage=deck if len(t.problems.problems) == start else None, EI=(), mass_per_length=())
    return kw


def _deck(t: KeyTable, shared: dict | None) -> GrillageSpec | None:
    """The girders, the cross beams and the fork supports (``shared``: the valid span geometry, or None)."""
    girders = _girders(t)
    n = len(girders)
    kw: dict[str, Any] = {"girders": girders}
    for name, required, zero_ok in _GIRDER_PROPS:
        field = name.removeprefix("girder_")
        if not t.has(name):
            if required:
                t.problem(name, f"missing: {_unit(name)}, one value or one per girder")
            kw[field] = (0.0,) * n
        else:                          # girders unknown (reported): the values are still checked
            v = t.data[name]
            kw[field] = t.numbers(name, _unit(name), n or (len(v) if isinstance(v, list) else 1),
                                  positive=not zero_ok, nonnegative=zero_ok, each="girder") or ()
    if n != 1:
        for name, required, zero_ok in _CROSS_PROPS:
            if t.has(name):
                kw[name.replace("cross_beam_", "cross_")] = t.number(name, _unit(name), positive=not zero_ok,
                                                                     nonnegative=zero_ok)
            elif required and n:
                t.problem(name, f"missing: {_unit(name)} ({n} girders need cross beams)")
        if not t.has("cross_beam_spacing") and n:
            t.problem("cross_beam_spacing", "missing: m between cross beams (they also sit at every span end)")
        elif shared is not None and t.has("cross_beam_spacing"):
            kw["cross_beam_spacing"] = _cross_spacing(t, shared["spans"], shared["elements_per_span"])
    else:
        for name in sorted(CROSS_KEYS & set(t.data)):
            t.problem(name, "applies to two or more girders only (one girder has no cross beams)")
        kw["cross_beam_spacing"] = None
    _check_torsion(t, kw, shared)
    kw["fork_supports"] = t.boolean("fork_supports", True) is not False
    return GrillageSpec(**kw) if "cross_beam_spacing" in kw else None


def _girders(t: KeyTable) -> tuple:
    """The girders' lateral positions y, m: a list, or a number of them with ``girder_spacing``."""
    g = t.data.get("girders")
    if g is None:
        t.problem("girders", "missing: the girders' lateral positions y in m (a list, increasing, +y = left) or "
                             "their number with girder_spacing")
        return ()
    if isinstance(g, int) and not isinstance(g, bool):
        if g < 1:
            t.problem("girders", f"expected a number of girders >= 1, got {g!r}")
            return ()
        if g > 1 and not t.has("girder_spacing"):
            t.problem("girder_spacing", f"missing: girders = {g} needs the spacing in m between them")
            return ()
        s = t.number("girder_spacing", "m", None, positive=True)
        if s is None and t.has("girder_spacing"):
            return ()
        return tuple((i - (g - 1) / 2) * float(s or 0.0) for i in range(g))
    if t.has("girder_spacing"):
        t.problem("girder_spacing", "applies to girders = a number only (girders is a list of positions)")
    if not isinstance(g, list) or not g or not all(finite_number(y) for y in g):
        t.problem("girders", f"expected a list of lateral positions y in m or a number of girders, got {g!r}")
        return ()
    if any(b <= a for a, b in zip(g, g[1:])):
        t.problem("girders", f"expected increasing positions (right to left, +y = left), got {g!r}")
        return ()
    return tuple(float(y) for y in g)


def _cross_spacing(t: KeyTable, spans: tuple, eps: int) -> float | None:
    """``cross_beam_spacing``: it must cut every span into whole bays that meet the girders at nodes."""
    v = t.data["cross_beam_spacing"]
    s = t.number("cross_beam_spacing", "m", positive=True)
    if s is None or not spans:
        return None
    for i, length in enumerate(spans):
        bays = round(length / s)
        if bays < 1 or abs(bays * s - length) > 1e-9 * length:
            t.problem("cross_beam_spacing", f"{v!r} m does not divide span {i + 1} ({length:g} m) into whole bays: "
                                            f"expected the span divided by a whole number, e.g. "
                                            f"{length / max(bays, 1):g}")
            return None
        if eps % bays:
            t.problem("cross_beam_spacing", f"{v!r} m puts {bays} bays on span {i + 1}, but elements_per_span = "
                                            f"{eps} is not a multiple of {bays}: cross beams must meet the girders "
                                            "at nodes")
            return None
    return s


def _check_torsion(t: KeyTable, kw: dict, shared: dict | None) -> None:
    """A girder with girder_GJ = 0 leaves the twist of its nodes between cross beams without
    stiffness (K singular): refused unless a cross beam meets it at every node."""
    zero = [i for i, gj in enumerate(kw.get("GJ", ())) if gj == 0.0]
    if not zero or shared is None:
        return
    s = kw.get("cross_beam_spacing")
    if s is not None and all(round(length / s) == shared["elements_per_span"] for length in shared["spans"]):
        return
    which = "" if len(kw["GJ"]) == 1 or len(zero) == len(kw["GJ"]) else \
        f" (girder {', '.join(str(i + 1) for i in zero)})"
    t.problem("girder_GJ", f"0 N m^2{which} leaves the girders' twist between cross beams without stiffness "
                           "(K singular): expected a torsional rigidity > 0, or cross beams at every girder node "
                           "(cross_beam_spacing = the element length)")
