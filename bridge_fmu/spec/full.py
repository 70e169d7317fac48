"""The ``[bridge.full]`` table: how the full-order route integrates the FE equations.

::

    [bridge]
    route = "full"

    [bridge.full]
    integrator = "average_acceleration"   # or "generalized_alpha", "linear_acceleration"
    rho_infinity = 0.9                    # generalized_alpha: spectral radius at h -> inf
    time_step = 2.5e-4                    # s: largest integration step inside an exchange interval
                                          # (default: one step per exchange interval)
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from vbi_common.errors import finite_number
from vbi_common.keys import KeyTable

ROUTES = ("modal", "full", "opensees")   # opensees: type = "opensees" only (bridge_fmu/spec/opensees.py)
INTEGRATORS = ("average_acceleration", "generalized_alpha", "linear_acceleration")
FULL_KEYS = {"integrator", "rho_infinity", "time_step"}


@dataclass(frozen=True)
class FullSpec:
    """Integration options of the full-order route.

    Attributes
    ----------
    integrator : str
        One of :data:`INTEGRATORS`.
    rho_infinity : float
        Spectral radius of generalized-alpha as h -> infinity (1: no numerical damping).
    time_step : float, optional
        Largest integration step, s; an exchange interval is split into equal
        sub-steps no longer than this.
    """

    integrator: str = "average_acceleration"
    rho_infinity: float = 0.9
    time_step: float | None = None


def parse_full(t: KeyTable) -> tuple[str | None, FullSpec | None]:
    """``route`` and the ``[bridge.full]`` table of a ``[bridge]`` table; the route is None after a bad one."""
    t.allow("full")
    route = t.choice("route", ROUTES, "modal")
    if route is None:
        return None, None
    if t.has("full") and route != "full":
        t.problem("full", "the [bridge.full] table applies to route = \"full\" only")
    if route != "full":
        return route, None
    f = t.subtable("full", FULL_KEYS)
    kw: dict[str, Any] = {"integrator": f.choice("integrator", INTEGRATORS, "average_acceleration")}
    if f.has("rho_infinity"):
        r = f.data["rho_infinity"]
        if kw["integrator"] != "generalized_alpha":
            f.problem("rho_infinity", "applies to integrator = \"generalized_alpha\" only")
        elif not finite_number(r) or not 0.0 <= r <= 1.0:
            f.problem("rho_infinity", f"expected a number from 0 to 1, got {r!r}")
        else:
            kw["rho_infinity"] = float(r)
    time_step = f.number("time_step", "s", None, positive=True)
    if time_step is not None:
        kw["time_step"] = time_step
    f.finish()
    return route, FullSpec(**kw)
