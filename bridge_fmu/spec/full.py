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

import math
from dataclasses import dataclass
from typing import Any

from vbi_common.errors import ProblemCollector

ROUTES = ("modal", "full", "opensees")   # opensees: type = "opensees" only (bridge_fmu.routes.opensees)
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


def parse_full(table: Any, route: Any, problems: ProblemCollector, key: str = "bridge") -> tuple[str, FullSpec | None]:
    """Validate ``route`` and the ``full`` sub-table of a ``[bridge]`` table."""
    if route not in ROUTES:
        problems.add(f"{key}.route", f"expected one of {list(ROUTES)}, got {route!r}")
        return "modal", None
    if table is not None and route != "full":
        problems.add(f"{key}.full", "the [bridge.full] table applies to route = \"full\" only")
    if route != "full":
        return route, None
    table = {} if table is None else table
    if not isinstance(table, dict):
        problems.add(f"{key}.full", f"expected a table {{integrator, rho_infinity, time_step}}, got {table!r}")
        return route, None
    for k in sorted(set(table) - FULL_KEYS):
        problems.add(f"{key}.full.{k}", f"unknown key; [bridge.full] takes {sorted(FULL_KEYS)}")
    kw: dict[str, Any] = {}
    integ = table.get("integrator", "average_acceleration")
    if integ not in INTEGRATORS:
        problems.add(f"{key}.full.integrator", f"expected one of {list(INTEGRATORS)}, got {integ!r}")
    kw["integrator"] = integ
    if "rho_infinity" in table:
        r = table["rho_infinity"]
        if integ != "generalized_alpha":
            problems.add(f"{key}.full.rho_infinity", "applies to integrator = \"generalized_alpha\" only")
        elif not isinstance(r, (int, float)) or isinstance(r, bool) or not 0.0 <= r <= 1.0:
            problems.add(f"{key}.full.rho_infinity", f"expected a number from 0 to 1, got {r!r}")
        else:
            kw["rho_infinity"] = float(r)
    if "time_step" in table:
        h = table["time_step"]
        if not isinstance(h, (int, float)) or isinstance(h, bool) or not math.isfinite(h) or h <= 0:
            problems.add(f"{key}.full.time_step", f"expected a step size in s (> 0), got {h!r}")
        else:
            kw["time_step"] = float(h)
    return route, FullSpec(**kw)
