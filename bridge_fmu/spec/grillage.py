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
horizontal forces) are those of a beam: :func:`parse_grillage` checks the grillage's own
keys and has the beam parser (passed in, so that this module does not import
:mod:`bridge_fmu.spec.bridge`) check the rest with the same key paths.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Callable

from vbi_common.errors import ProblemCollector, finite_number

#: Keys of the beam table that a grillage takes too (validated by the beam parser).
SHARED_KEYS = {"type", "modes", "max_frequency", "damping_ratio", "rayleigh", "static_modes", "solver", "monitor",
               "path", "contact_paths", "route", "full", "spans", "elements_per_span", "supports",
               "horizontal_forces", "contact_height", "reactions"}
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


def _number(v: Any) -> bool:
    return finite_number(v)


def _value(problems: ProblemCollector, key: str, v: Any, zero_ok: bool, unit: str) -> float | None:
    if not _number(v) or v < 0 or (v == 0 and not zero_ok):
        problems.add(key, f"expected a number {'>= 0' if zero_ok else '> 0'} in {unit}, got {v!r}")
        return None
    return float(v)


_UNITS = {"EI": "N m^2", "GJ": "N m^2", "mass_per_length": "kg/m", "polar_mass_moment": "kg m^2/m"}


def _unit(name: str) -> str:
    return next(u for k, u in _UNITS.items() if name.endswith(k))


def _girders(problems: ProblemCollector, key: str, table: dict) -> tuple:
    g = table.get("girders")
    if g is None:
        problems.add(f"{key}.girders", "missing: the girders' lateral positions y in m (a list, increasing, "
                                       "+y = left) or their number with girder_spacing")
        return ()
    if isinstance(g, int) and not isinstance(g, bool):
        if g < 1:
            problems.add(f"{key}.girders", f"expected a number of girders >= 1, got {g!r}")
            return ()
        s = table.get("girder_spacing")
        if g > 1 and s is None:
            problems.add(f"{key}.girder_spacing", f"missing: girders = {g} needs the spacing in m between them")
            return ()
        if s is not None and _value(problems, f"{key}.girder_spacing", s, False, "m") is None:
            return ()
        return tuple((i - (g - 1) / 2) * float(s or 0.0) for i in range(g))
    if "girder_spacing" in table:
        problems.add(f"{key}.girder_spacing", "applies to girders = a number only (girders is a list of positions)")
    if not isinstance(g, list) or not g or not all(_number(y) for y in g):
        problems.add(f"{key}.girders", f"expected a list of lateral positions y in m or a number of girders, got {g!r}")
        return ()
    if any(b <= a for a, b in zip(g, g[1:])):
        problems.add(f"{key}.girders", f"expected increasing positions (right to left, +y = left), got {g!r}")
        return ()
    return tuple(float(y) for y in g)


def _per_girder(problems: ProblemCollector, key: str, v: Any, n: int, zero_ok: bool) -> tuple:
    if isinstance(v, list):
        if len(v) != n:
            problems.add(key, f"expected one value per girder ({n}), got {len(v)}: {v!r}")
            return ()
        out = [_value(problems, f"{key}[{i + 1}]", x, zero_ok, _unit(key)) for i, x in enumerate(v)]
    else:
        out = [_value(problems, key, v, zero_ok, _unit(key))] * n
    return tuple(out) if None not in out else ()


def _cross_spacing(problems: ProblemCollector, key: str, v: Any, spans: tuple, eps: int) -> float | None:
    s = _value(problems, key, v, False, "m")
    if s is None or not spans:
        return None
    for i, length in enumerate(spans):
        bays = round(length / s)
        if bays < 1 or abs(bays * s - length) > 1e-9 * length:
            problems.add(key, f"{v!r} m does not divide span {i + 1} ({length:g} m) into whole bays: expected "
                              f"the span divided by a whole number, e.g. {length / max(bays, 1):g}")
            return None
        if eps % bays:
            problems.add(key, f"{v!r} m puts {bays} bays on span {i + 1}, but elements_per_span = {eps} is not a "
                              f"multiple of {bays}: cross beams must meet the girders at nodes")
            return None
    return s


def _check_torsion(problems: ProblemCollector, key: str, kw: dict, spec) -> None:
    """A girder with girder_GJ = 0 leaves the twist of its nodes between cross beams without
    stiffness (K singular): refused unless a cross beam meets it at every node."""
    zero = [i for i, gj in enumerate(kw.get("GJ", ())) if gj == 0.0]
    if not zero or spec is None:
        return
    s = kw.get("cross_beam_spacing")
    if s is not None and all(round(length / s) == spec.elements_per_span for length in spec.spans):
        return
    which = "" if len(kw["GJ"]) == 1 or len(zero) == len(kw["GJ"]) else f" (girder {', '.join(str(i + 1) for i in zero)})"
    problems.add(f"{key}.girder_GJ", f"0 N m^2{which} leaves the girders' twist between cross beams without "
                                     "stiffness (K singular): expected a torsional rigidity > 0, or cross beams at "
                                     "every girder node (cross_beam_spacing = the element length)")


def parse_grillage(table: dict, problems: ProblemCollector, key: str, base_dir, parse_beam: Callable):
    """Validate a grillage ``[bridge]`` table; returns a BridgeSpec with ``type = "grillage"`` or None.

    ``parse_beam`` is :func:`bridge_fmu.spec.bridge.parse_bridge`: it checks the shared keys of a
    beam table made from this one (placeholders for the beam's EI and mass per length).
    """
    start = len(problems.problems)
    for k in sorted(set(table) - GRILLAGE_KEYS):
        problems.add(f"{key}.{k}", f"unknown key for a bridge of type 'grillage'; allowed: {sorted(GRILLAGE_KEYS)}")
    beam = {k: v for k, v in table.items() if k in SHARED_KEYS}
    beam.update(type="beam", EI=1.0, mass_per_length=1.0)
    spec = parse_beam(beam, problems, key, base_dir)
    girders = _girders(problems, key, table)
    n = len(girders)
    kw: dict[str, Any] = {"girders": girders}
    for name, required, zero_ok in _GIRDER_PROPS:
        field = name.removeprefix("girder_")
        if name not in table:
            if required:
                problems.add(f"{key}.{name}", f"missing: {_unit(name)}, one value or one per girder")
            kw[field] = (0.0,) * n
        else:                          # girders unknown (reported): the values are still checked
            v = table[name]
            kw[field] = _per_girder(problems, f"{key}.{name}", v, n or (len(v) if isinstance(v, list) else 1),
                                    zero_ok)
    if n != 1:
        for name, required, zero_ok in _CROSS_PROPS:
            if name in table:
                kw[name.replace("cross_beam_", "cross_")] = _value(problems, f"{key}.{name}", table[name], zero_ok,
                                                                   _unit(name))
            elif required and n:
                problems.add(f"{key}.{name}", f"missing: {_unit(name)} ({n} girders need cross beams)")
        if "cross_beam_spacing" not in table and n:
            problems.add(f"{key}.cross_beam_spacing", "missing: m between cross beams (they also sit at every "
                                                      "span end)")
        elif spec is not None and "cross_beam_spacing" in table:
            kw["cross_beam_spacing"] = _cross_spacing(problems, f"{key}.cross_beam_spacing",
                                                      table["cross_beam_spacing"], spec.spans, spec.elements_per_span)
    else:
        for name in sorted(CROSS_KEYS & set(table)):
            problems.add(f"{key}.{name}", "applies to two or more girders only (one girder has no cross beams)")
        kw["cross_beam_spacing"] = None
    _check_torsion(problems, key, kw, spec)
    fork = table.get("fork_supports", True)
    if not isinstance(fork, bool):
        problems.add(f"{key}.fork_supports", f"expected true or false, got {fork!r}")
    kw["fork_supports"] = fork is not False
    if len(problems.problems) > start or spec is None:
        return None
    return dataclasses.replace(spec, type="grillage", EI=(), mass_per_length=(), grillage=GrillageSpec(**kw))
