"""The ``[bridge]`` keys of ``type = "opensees"`` and the ``[bridge.opensees]`` table.

::

    [bridge]
    type = "opensees"
    model = "bridge_model.py"      # an OpenSeesPy model file (see bridge_fmu.routes.opensees)
    route = "opensees"             # or "modal", "full": M and K from OpenSees' assembly

    [bridge.opensees]              # route = "opensees" only; every key optional
    integrator = "newmark"         # average acceleration (gamma 1/2, beta 1/4), or "hht"
    alpha = 0.9                    # hht: OpenSees' alpha (2/3 .. 1; 1 = Newmark)
    algorithm = "Newton"           # or "ModifiedNewton", "KrylovNewton", "NewtonLineSearch", "Linear"
    test = "NormDispIncr"          # or "NormUnbalance", "EnergyIncr"
    tolerance = 1e-10              # of the convergence test, model units
    max_iterations = 25
    time_step = 5e-4               # s: largest analysis step inside an exchange interval
    max_halvings = 4               # a step that does not converge is halved up to this often

The file is checked to exist here; what it defines (paths, DOFs, units) is checked
when it is run (:mod:`bridge_fmu.model.importers.opensees_layout`), still before anything runs.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from bridge_fmu.spec.basis import BASIS_KEYS, parse_basis
from bridge_fmu.spec.common import COMMON_KEYS, file_key, parse_outputs, parse_reduction, parse_route
from vbi_common.errors import finite_number
from vbi_common.keys import KeyTable

#: Keys of ``type = "opensees"`` beyond the common ones, and all its keys.
OPENSEES_KEYS = {"model", "opensees"}
MODEL_KEYS = COMMON_KEYS | BASIS_KEYS | OPENSEES_KEYS
INTEGRATORS = ("newmark", "hht")
ALGORITHMS = ("Newton", "ModifiedNewton", "KrylovNewton", "NewtonLineSearch", "Linear")
TESTS = ("NormDispIncr", "NormUnbalance", "EnergyIncr")
TABLE_KEYS = {"integrator", "alpha", "algorithm", "test", "tolerance", "max_iterations", "time_step",
              "max_halvings"}


@dataclass(frozen=True)
class OpenSeesSpec:
    """How OpenSees integrates the model in the direct route.

    Attributes
    ----------
    integrator : str
        ``newmark`` (average acceleration) or ``hht`` (Hilber-Hughes-Taylor).
    alpha : float
        HHT parameter in OpenSees' convention (1: Newmark average acceleration;
        2/3 .. 1 damps high frequencies).
    algorithm, test : str
        OpenSees solution algorithm and convergence test.
    tolerance : float
        Convergence tolerance (model units of the test's norm).
    max_iterations : int
    time_step : float, optional
        Largest analysis step, s (default: one step per exchange interval).
    max_halvings : int
        A step that does not converge is retried in halves, this many times at most.
    """

    integrator: str = "newmark"
    alpha: float = 1.0
    algorithm: str = "Newton"
    test: str = "NormDispIncr"
    tolerance: float = 1e-10
    max_iterations: int = 25
    time_step: float | None = None
    max_halvings: int = 4


def parse_opensees_model(t: KeyTable, base_dir: Path) -> dict:
    """The BridgeSpec fields of ``type = "opensees"``: the model file, the route and ``[bridge.opensees]``."""
    kw = parse_reduction(t)
    t.allow("path")
    if t.data.get("path"):
        t.problem("path", "an OpenSees model names its paths in its file (paths = [[node, ...], ...])")
    kw["model"] = _model_file(t, base_dir)
    route, fields = parse_route(t, "opensees")
    kw.update(fields)
    kw["opensees"] = parse_analysis(t, route)
    kw.update(parse_basis(t, "opensees", kw["route"], 0))
    kw.update(parse_outputs(t, 10**6, None))     # the paths are named by the model file, checked when it is run
    return kw


def _model_file(t: KeyTable, base_dir: Path) -> Path | None:
    """The ``model`` key: an existing Python file, relative to the scenario's folder."""
    p = file_key(t, "model", base_dir, "the OpenSeesPy model file, e.g. model = \"bridge_model.py\"")
    if p is not None and p.suffix != ".py":
        t.problem("model", f"{p}: expected an OpenSeesPy model file (.py)")
        return None
    return p


def parse_analysis(t: KeyTable, route: str | None) -> OpenSeesSpec | None:
    """The ``[bridge.opensees]`` table (route ``opensees`` only); not judged after a bad route."""
    t.allow("opensees")
    if route != "opensees":
        if route is not None and t.has("opensees"):
            t.problem("opensees", "the [bridge.opensees] table applies to route = \"opensees\" only")
        return None
    o = t.subtable("opensees", TABLE_KEYS)
    kw: dict[str, Any] = {}
    for name, allowed in (("integrator", INTEGRATORS), ("algorithm", ALGORITHMS), ("test", TESTS)):
        v = o.choice(name, allowed, None)
        if v is not None:
            kw[name] = v
    if o.has("alpha"):
        a = o.data["alpha"]
        if kw.get("integrator") != "hht":
            o.problem("alpha", "applies to integrator = \"hht\" only")
        elif not finite_number(a) or not 2.0 / 3.0 <= a <= 1.0:
            o.problem("alpha", f"expected a number from 2/3 to 1 (OpenSees' HHT alpha), got {a!r}")
        else:
            kw["alpha"] = float(a)
    for name, unit in (("tolerance", ""), ("time_step", "s")):
        v = o.number(name, unit, None, positive=True)
        if v is not None:
            kw[name] = v
    for name, lowest in (("max_iterations", 1), ("max_halvings", 0)):
        v = o.integer(name, None, minimum=lowest)
        if v is not None:
            kw[name] = v
    o.finish()
    return OpenSeesSpec(**kw)
