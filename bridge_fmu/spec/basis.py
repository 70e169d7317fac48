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

from dataclasses import dataclass
from typing import Any

from vbi_common.keys import KeyTable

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


def parse_basis(t: KeyTable, bridge_type: str, route: str, n_spans: int) -> dict:
    """Validate ``basis`` and ``[bridge.component]``; returns the BridgeSpec fields they set
    (nothing for the default global basis)."""
    t.allow("component")
    basis = t.choice("basis", BASES, "global")
    if basis is None:
        return {}
    if basis == "global":
        if t.has("component"):
            t.problem("component", "the [bridge.component] table needs basis = \"component\" (the basis is \"global\")")
        return {}
    start = len(t.problems.problems)
    if bridge_type != "beam":
        t.problem("basis", f"basis = \"component\" needs a bridge of type \"beam\" (its spans are the components), "
                           f"got type {bridge_type!r}")
    if route != "modal":
        t.problem("basis", f"basis = \"component\" is a modal basis: it needs route = \"modal\", got route {route!r}")
    for name in ("modes", "max_frequency"):
        if t.has(name):
            t.problem(name, f"not used with basis = \"component\" (the basis size follows from [bridge.component] "
                            f"modes_per_span / max_frequency and its spans); remove it, got {t.data[name]!r}")
    c = t.subtable("component", COMPONENT_KEYS)
    mps = c.integer("modes_per_span", None, minimum=0)
    fmax = c.number("max_frequency", "Hz", None, positive=True)
    if mps is None and fmax is None:
        mps = 6
    window = c.data.get("spans")
    if window is not None:
        if not (isinstance(window, list) and len(window) == 2 and all(_whole(s, 1) for s in window)
                and window[0] <= window[1]):
            c.problem("spans", f"expected [first, last] span numbers, 1 <= first <= last, got {window!r}")
        elif n_spans and window[1] > n_spans:
            c.problem("spans", f"expected span numbers from 1 to {n_spans} (the beam's spans), got {window!r}")
    c.finish()
    if len(t.problems.problems) > start:
        return {}
    return {"component": ComponentOptions(mps, fmax, None if window is None else (window[0], window[1])),
            "modes": None, "max_frequency": None}


def _whole(v: Any, low: int) -> bool:
    return isinstance(v, int) and not isinstance(v, bool) and v >= low
