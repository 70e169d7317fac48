"""The modal basis keys of a ``[bridge]`` table: global eigenmodes or component modes per span.

::

    [bridge]
    basis = "component"          # default "global": the lowest eigenmodes (modes / max_frequency)
    [bridge.component]
    modes_per_span = 6           # fixed-interface modes per span (default 6)
    max_frequency = 150.0        # Hz, optional: per span, the modes up to this frequency
    spans = [1, 4]               # optional window: first and last span (1-based); default all

``basis = "component"`` (beams, modal route) builds the Craig-Bampton basis of
:mod:`bridge_fmu.reduction.component_modes`; the count of modes then follows from the
component table, so ``modes`` and ``max_frequency`` of ``[bridge]`` are refused
with it. numpy-free and scipy-free: reading a scenario imports neither.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

from vbi_common.errors import ProblemCollector

BASIS_KEYS = {"basis", "component"}
BASES = ("global", "component")
COMPONENT_KEYS = {"modes_per_span", "max_frequency", "spans"}


@dataclass(frozen=True)
class ComponentOptions:
    """The component basis of ``[bridge] basis = "component"``.

    Attributes
    ----------
    modes_per_span : int, optional
        Fixed-interface modes kept per span of the window.
    max_frequency : float, optional
        Hz: keep each span's fixed-interface modes up to this frequency (with
        ``modes_per_span``: whichever is fewer).
    spans : (first, last), optional
        The window, 1-based span numbers, inclusive; None: every span.
    """

    modes_per_span: int | None = 6
    max_frequency: float | None = None
    spans: tuple | None = None


def _whole(v: Any, low: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= low


def parse_basis(table: dict, problems: ProblemCollector, key: str, btype: str, route: str, n_spans: int) -> dict:
    """Validate ``basis`` and ``[bridge.component]``; returns the BridgeSpec fields they set
    (nothing for the default global basis)."""
    basis = table.get("basis", "global")
    comp = table.get("component")
    if basis not in BASES:
        problems.add(f"{key}.basis", f"expected one of {list(BASES)}, got {basis!r}")
        return {}
    if basis == "global":
        if comp is not None:
            problems.add(f"{key}.component", "the [bridge.component] table needs basis = \"component\" "
                                             "(the basis is \"global\")")
        return {}
    start = len(problems.problems)
    if btype != "beam":
        problems.add(f"{key}.basis", f"basis = \"component\" needs a bridge of type \"beam\" (its spans are the "
                                     f"components), got type {btype!r}")
    if route != "modal":
        problems.add(f"{key}.basis", f"basis = \"component\" is a modal basis: it needs route = \"modal\", "
                                     f"got route {route!r}")
    for name in ("modes", "max_frequency"):
        if name in table:
            problems.add(f"{key}.{name}", f"not used with basis = \"component\" (the basis size follows from "
                                          f"[bridge.component] modes_per_span / max_frequency and its spans); "
                                          f"remove it, got {table[name]!r}")
    comp = {} if comp is None else comp
    if not isinstance(comp, dict):
        problems.add(f"{key}.component", f"expected a table {{modes_per_span, max_frequency, spans}}, got {comp!r}")
        return {}
    ck = f"{key}.component"
    for k in sorted(set(comp) - COMPONENT_KEYS):
        problems.add(f"{ck}.{k}", f"unknown key; [bridge.component] takes {sorted(COMPONENT_KEYS)}")
    mps = comp.get("modes_per_span")
    fmax = comp.get("max_frequency")
    if mps is not None and not _whole(mps, 0):
        problems.add(f"{ck}.modes_per_span", f"expected a whole number >= 0, got {mps!r}")
    if fmax is not None and (not isinstance(fmax, (int, float)) or isinstance(fmax, bool)
                             or not math.isfinite(fmax) or fmax <= 0):
        problems.add(f"{ck}.max_frequency", f"expected a frequency > 0 in Hz, got {fmax!r}")
    if mps is None and fmax is None:
        mps = 6
    window = comp.get("spans")
    if window is not None:
        if not (isinstance(window, list) and len(window) == 2 and all(_whole(s, 1) for s in window)
                and window[0] <= window[1]):
            problems.add(f"{ck}.spans", f"expected [first, last] span numbers, 1 <= first <= last, got {window!r}")
        elif n_spans and window[1] > n_spans:
            problems.add(f"{ck}.spans", f"expected span numbers from 1 to {n_spans} (the beam's spans), "
                                        f"got {window!r}")
    if len(problems.problems) > start:
        return {}
    return {"component": ComponentOptions(mps, None if fmax is None else float(fmax),
                                          None if window is None else (window[0], window[1])),
            "modes": None, "max_frequency": None}
