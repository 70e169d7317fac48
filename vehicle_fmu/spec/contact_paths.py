"""Which bridge path each contact runs on: the ``path`` / ``paths`` keys of ``[vehicle]``.

A vehicle assigns its contacts to the bridge's paths (rails, lanes, wheel tracks) by
1-based index or by path name, per contact or per side:

    path = 2                                  # every contact on path 2
    paths = [1, 2, 1, 2]                      # one entry per contact (index or name)
    paths = ["left", "right", "left", "right"]
    paths = { left = "rail_l", right = "rail_r" }   # left and right wheels (contact_lateral)

Names stay names in the :class:`~vehicle_fmu.spec.vehicle.VehicleSpec` until the scenario
resolves them against the bridge's path names (``orchestrator/scenarios``); nothing
inside an FMU sees a name.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from vbi_common.errors import ProblemCollector

__all__ = ["parse_paths", "check_contact_paths", "resolve_paths"]


def _entry_ok(p: Any) -> bool:
    return (isinstance(p, int) and not isinstance(p, bool) and p >= 1) or (isinstance(p, str) and bool(p))


def parse_paths(table: Mapping, problems: ProblemCollector, key: str, model) -> tuple[Any, ...] | None:
    """The path of each contact (index or name), or None after a problem.

    ``model`` is the assembled VehicleModel (None when it could not be built: only the
    form of the keys is checked then).
    """
    n_contacts = None if model is None else model.n_contacts
    if "path" in table and "paths" in table:
        problems.add(f"{key}.paths", "give either path (all contacts) or paths (one per contact), not both")
        return None
    if "paths" in table:
        v = table["paths"]
        if isinstance(v, Mapping):
            return _by_side(v, problems, key, model)
        if not isinstance(v, list) or not all(_entry_ok(p) for p in v):
            problems.add(f"{key}.paths", f"expected a list of path indices >= 1 or path names, one per contact, "
                                         f"or a table {{left = ..., right = ...}}, got {v!r}")
            return None
        if n_contacts is not None and len(v) != n_contacts:
            problems.add(f"{key}.paths", f"expected {n_contacts} paths (one per contact), got {len(v)}: {v!r}")
            return None
        return tuple(v)
    p = table.get("path", 1)
    if not _entry_ok(p):
        problems.add(f"{key}.path", f"expected a path index >= 1 or a path name, got {p!r}")
        return None
    return None if n_contacts is None else tuple([p] * n_contacts)


def _by_side(v: Mapping, problems: ProblemCollector, key: str, model) -> tuple[Any, ...] | None:
    if set(v) != {"left", "right"}:
        problems.add(f"{key}.paths", f"a table of paths needs exactly the keys left and right, got {sorted(v)!r}")
        return None
    for side in ("left", "right"):
        if not _entry_ok(v[side]):
            problems.add(f"{key}.paths.{side}", f"expected a path index >= 1 or a path name, got {v[side]!r}")
            return None
    if model is None:
        return None
    lateral = model.contact_lateral
    if any(y == 0.0 for y in lateral):
        problems.add(f"{key}.paths", f"paths by side need left and right wheels (track_width); this {model.kind} "
                                     f"has contacts on its centre line")
        return None
    return tuple(v["left"] if y > 0 else v["right"] for y in lateral)


def resolve_paths(contact_paths: Sequence[Any], path_names: Sequence[str], problems: ProblemCollector,
                  key: str = "vehicle") -> tuple[int, ...] | None:
    """Path names to 1-based indices (indices pass through); a problem for an unknown name."""
    out = []
    for k, p in enumerate(contact_paths, start=1):
        if isinstance(p, str):
            if p not in path_names:
                problems.add(f"{key}.paths" if len(set(contact_paths)) > 1 else f"{key}.path",
                             f"contact {k} runs on path {p!r}, but the bridge's paths are {list(path_names)!r}")
                return None
            out.append(list(path_names).index(p) + 1)
        else:
            out.append(int(p))
    return tuple(out)


def check_contact_paths(spec, n_paths: int, problems: ProblemCollector, key: str = "vehicle") -> None:
    """Add a problem for every contact on a path the bridge does not have (paths 1..n_paths)."""
    for k, p in enumerate(spec.contact_paths, start=1):
        if isinstance(p, str):
            problems.add(f"{key}.paths", f"contact {k} runs on path {p!r}: path names must be resolved first")
        elif not 1 <= p <= n_paths:
            problems.add(f"{key}.paths[{k}]" if len(set(spec.contact_paths)) > 1 else f"{key}.path",
                         f"contact {k} runs on path {p}, but the bridge has {n_paths} path(s) (1..{n_paths})")
