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

from vbi_common.errors import ProblemCollector, finite_number

#: Keys of ``type = "opensees"`` beyond the common ones.
OPENSEES_KEYS = {"model", "opensees"}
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


def _number(v: Any) -> bool:
    return finite_number(v)


def parse_model_file(value: Any, problems: ProblemCollector, key: str, base_dir: Path,
                     paths: Any = ()) -> Path | None:
    """The ``model`` key: an existing Python file, relative to the scenario's folder.

    ``paths`` is the table's ``[[bridge.path]]`` list: an OpenSees model names its paths
    in its file, so there must be none.
    """
    if paths:
        problems.add(f"{key}.path", "an OpenSees model names its paths in its file (paths = [[node, ...], ...])")
    if value is None:
        problems.add(f"{key}.model", "missing: the OpenSeesPy model file, e.g. model = \"bridge_model.py\"")
        return None
    if not isinstance(value, str) or not value:
        problems.add(f"{key}.model", f"expected a file path, got {value!r}")
        return None
    p = (Path(base_dir) / value).resolve()
    if not p.is_file():
        problems.add(f"{key}.model", f"file not found: {p}")
        return None
    if p.suffix != ".py":
        problems.add(f"{key}.model", f"{p}: expected an OpenSeesPy model file (.py)")
        return None
    return p


def parse_opensees(table: Any, route: str, bridge_type: str, problems: ProblemCollector,
                   key: str = "bridge") -> OpenSeesSpec | None:
    """Validate the ``[bridge.opensees]`` table (route ``opensees``, type ``opensees`` only)."""
    if route == "opensees" and bridge_type != "opensees":
        problems.add(f"{key}.route", "route = \"opensees\" needs type = \"opensees\" (an OpenSeesPy model file)")
    if route != "opensees":
        if table is not None:
            problems.add(f"{key}.opensees", "the [bridge.opensees] table applies to route = \"opensees\" only")
        return None
    table = {} if table is None else table
    if not isinstance(table, dict):
        problems.add(f"{key}.opensees", f"expected a table {{{', '.join(sorted(TABLE_KEYS))}}}, got {table!r}")
        return None
    k = f"{key}.opensees"
    for extra in sorted(set(table) - TABLE_KEYS):
        problems.add(f"{k}.{extra}", f"unknown key; [bridge.opensees] takes {sorted(TABLE_KEYS)}")
    kw: dict[str, Any] = {}
    for name, allowed in (("integrator", INTEGRATORS), ("algorithm", ALGORITHMS), ("test", TESTS)):
        if name in table:
            if table[name] not in allowed:
                problems.add(f"{k}.{name}", f"expected one of {list(allowed)}, got {table[name]!r}")
            else:
                kw[name] = table[name]
    if "alpha" in table:
        a = table["alpha"]
        if kw.get("integrator") != "hht":
            problems.add(f"{k}.alpha", "applies to integrator = \"hht\" only")
        elif not _number(a) or not 2.0 / 3.0 <= a <= 1.0:
            problems.add(f"{k}.alpha", f"expected a number from 2/3 to 1 (OpenSees' HHT alpha), got {a!r}")
        else:
            kw["alpha"] = float(a)
    for name, what in (("tolerance", "a tolerance (> 0)"), ("time_step", "a step size in s (> 0)")):
        if name in table:
            v = table[name]
            if not _number(v) or v <= 0:
                problems.add(f"{k}.{name}", f"expected {what}, got {v!r}")
            else:
                kw[name] = float(v)
    for name, lo in (("max_iterations", 1), ("max_halvings", 0)):
        if name in table:
            v = table[name]
            if not isinstance(v, int) or isinstance(v, bool) or v < lo:
                problems.add(f"{k}.{name}", f"expected a whole number >= {lo}, got {v!r}")
            else:
                kw[name] = v
    return OpenSeesSpec(**kw)
