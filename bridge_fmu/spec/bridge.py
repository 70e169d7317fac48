"""The ``[bridge]`` table of a scenario, validated into a frozen :class:`BridgeSpec`.

Every problem is collected with its key path (``bridge.EI[2]``) and the offending
value; nothing is built until the whole table is valid. File contents (Matrix
Market matrices, DOF and node tables) are checked when the model is loaded
(:mod:`bridge_fmu.model.importers.matrices`), still before anything runs.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from bridge_fmu.spec.full import FullSpec, parse_full
from bridge_fmu.spec.imported import IMPORT_KEYS, IMPORT_TYPES, ImportSpec, parse_import
from bridge_fmu.spec.opensees import OPENSEES_KEYS, OpenSeesSpec, parse_model_file, parse_opensees
from bridge_fmu.spec.properties import SUPPORTS, Damping, Support
from bridge_fmu.spec.basis import BASIS_KEYS, ComponentOptions, parse_basis
from bridge_fmu.spec.grillage import GrillageSpec, parse_grillage
from bridge_fmu.spec.spatial import SPATIAL_KEYS, SpatialProperties, parse_path_names, parse_spatial
from vbi_common.errors import ProblemCollector, ScenarioError, finite_number

BRIDGE_TYPES = ("beam", "matrices") + IMPORT_TYPES + ("opensees", "grillage")
#: Finer beam meshes lose the lowest frequencies to round-off (see bridge_fmu/model/fe.py).
MAX_ELEMENTS_PER_SPAN = 2000
COMMON_KEYS = {"type", "modes", "max_frequency", "damping_ratio", "rayleigh", "static_modes", "solver",
               "monitor", "path", "contact_paths", "route", "full"} | BASIS_KEYS
BEAM_KEYS = COMMON_KEYS | {"spans", "EI", "mass_per_length", "elements_per_span", "supports", "mass_model",
                           "point_mass"} | SPATIAL_KEYS
MATRIX_KEYS = COMMON_KEYS | {"mass_matrix", "stiffness_matrix", "dofs", "nodes", "vertical_dof"}


@dataclass(frozen=True)
class Monitor:
    """A point on a path whose response the bridge FMU outputs (``monitor.NAME.*``)."""

    name: str
    s: float
    path: int = 1


@dataclass(frozen=True)
class BridgeSpec(SpatialProperties):
    """A validated ``[bridge]`` table. Lengths in m, EI in N m^2, masses in kg(/m).

    ``path_offsets`` (beams) or ``path_nodes`` (matrices) define the paths, path 1
    first; ``contact_paths`` is the 1-based path of each contact when the bridge is
    built without a vehicle.
    """

    type: str
    modes: int | None = 20
    max_frequency: float | None = None
    damping: Damping = Damping()
    static_modes: tuple = ()
    solver: str = "auto"
    monitors: tuple = ()
    contact_paths: tuple | None = None
    # beam
    spans: tuple = ()
    EI: tuple = ()
    mass_per_length: tuple = ()
    elements_per_span: int = 20
    supports: tuple = ()
    lumped_mass: bool = False
    point_masses: tuple = ()
    path_offsets: tuple = (0.0,)
    path_names: tuple = ()                 # one per path; empty: path1, path2, ...
    # spatial beam options (bridge_fmu/spec/spatial.py); none: the planar beam
    GJ: tuple = ()
    polar_mass_moment: tuple = ()
    axial: bool = False
    EA: tuple = ()
    fixed_bearing: int = 1
    horizontal_forces: bool = False
    contact_height: float = 0.0
    reactions: bool = False
    grillage: GrillageSpec | None = None   # type grillage (bridge_fmu/spec/grillage.py)
    # matrices
    mass_matrix: Path | None = None
    stiffness_matrix: Path | None = None
    dofs: Path | None = None
    nodes: Path | None = None
    vertical_dof: str = "UZ"
    path_nodes: tuple = ()
    imported: ImportSpec | None = None     # types ansys, nastran (bridge_fmu.model.importers)
    route: str = "modal"                   # or "full" (bridge_fmu.routes.full), "opensees" (bridge_fmu.routes.opensees)
    full: FullSpec | None = None
    model: Path | None = None              # type opensees: the OpenSeesPy model file
    opensees: OpenSeesSpec | None = None   # route opensees: the transient analysis
    component: ComponentOptions | None = None  # basis = "component" (bridge_fmu/spec/basis.py); None: global modes
    source: str | None = field(default=None, compare=False)

    @property
    def n_paths(self) -> int | None:
        """Number of paths; None for an OpenSees model (its file names them, checked at build)."""
        return None if self.type == "opensees" else len(self.path_offsets) if self.type in ("beam", "grillage") else len(self.path_nodes)

    @property
    def length(self) -> float | None:
        """Total length of a beam, m (None for imported models)."""
        return float(sum(self.spans)) if self.type in ("beam", "grillage") else None


def _is_number(v: Any) -> bool:
    return finite_number(v)


def _positive(problems: ProblemCollector, key: str, v: Any, allow_zero: bool = False) -> float | None:
    if not _is_number(v):
        problems.add(key, f"expected a number, got {v!r}")
        return None
    if v < 0 or (v == 0 and not allow_zero):
        problems.add(key, f"must be {'>= 0' if allow_zero else '> 0'}, got {v!r}")
        return None
    return float(v)


def _per_span(problems: ProblemCollector, key: str, v: Any, n_spans: int) -> tuple:
    values = v if isinstance(v, list) else [v] * n_spans
    if isinstance(v, list) and len(v) != n_spans:
        problems.add(key, f"expected one value per span ({n_spans}), got {len(v)}: {v!r}")
        return ()
    out = [_positive(problems, f"{key}[{i + 1}]" if isinstance(v, list) else key, x) for i, x in enumerate(values)]
    return tuple(out) if None not in out else ()


def _support(problems: ProblemCollector, key: str, v: Any) -> Support | None:
    if isinstance(v, str):
        if v not in SUPPORTS:
            problems.add(key, f"unknown support {v!r}; expected one of {sorted(SUPPORTS)} "
                              f"or a table {{vertical = N/m, rotational = N m/rad}}")
            return None
        return SUPPORTS[v]
    if isinstance(v, dict):
        extra = set(v) - {"vertical", "rotational"}
        if extra:
            problems.add(key, f"unknown keys {sorted(extra)}; an elastic support takes vertical and rotational")
            return None
        kv = _positive(problems, f"{key}.vertical", v.get("vertical", 0.0), allow_zero=True)
        kr = _positive(problems, f"{key}.rotational", v.get("rotational", 0.0), allow_zero=True)
        return Support(kv, kr) if kv is not None and kr is not None else None
    problems.add(key, f"expected a support name or table, got {v!r}")
    return None


def _file(problems: ProblemCollector, key: str, v: Any, base_dir: Path) -> Path | None:
    if not isinstance(v, str) or not v:
        problems.add(key, f"expected a file path, got {v!r}")
        return None
    p = (base_dir / v).resolve()
    if not p.is_file():
        problems.add(key, f"file not found: {p}")
        return None
    return p


def parse_bridge(table: Any, problems: ProblemCollector, key: str = "bridge",
                 base_dir: Path = Path(".")) -> BridgeSpec | None:
    """Validate a ``[bridge]`` table.

    Parameters
    ----------
    table : dict
        The table as parsed from TOML.
    problems : ProblemCollector
        Receives every problem, keyed ``{key}.name``.
    key : str
        Key path of the table, for messages.
    base_dir : Path
        Folder that relative file paths are relative to (the scenario's folder).

    Returns
    -------
    BridgeSpec or None
        None if any problem was found in the table.
    """
    start = len(problems.problems)
    if not isinstance(table, dict):
        problems.add(key, f"expected a table, got {table!r}")
        return None
    btype = table.get("type")
    if btype not in BRIDGE_TYPES:
        problems.add(f"{key}.type", f"unknown bridge type {btype!r}; expected one of {list(BRIDGE_TYPES)}")
        return None
    if btype == "grillage":
        return parse_grillage(table, problems, key, base_dir, parse_bridge)
    allowed = BEAM_KEYS if btype == "beam" else MATRIX_KEYS if btype == "matrices" else \
        COMMON_KEYS | OPENSEES_KEYS if btype == "opensees" else COMMON_KEYS | IMPORT_KEYS[btype]
    for k in sorted(set(table) - allowed):
        problems.add(f"{key}.{k}", f"unknown key for a bridge of type {btype!r}; allowed: {sorted(allowed)}")
    kw: dict[str, Any] = {"type": btype}

    # modes kept
    modes = table.get("modes")
    fmax = table.get("max_frequency")
    if modes is not None:
        if not isinstance(modes, int) or isinstance(modes, bool) or modes < 1:
            problems.add(f"{key}.modes", f"expected a whole number >= 1, got {modes!r}")
    if fmax is not None:
        fmax = _positive(problems, f"{key}.max_frequency", fmax)
    kw["modes"] = modes if modes is not None or fmax is not None else 20
    kw["max_frequency"] = fmax

    # damping
    if "rayleigh" in table and "damping_ratio" in table:
        problems.add(f"{key}.rayleigh", "give either damping_ratio or rayleigh, not both")
    if "rayleigh" in table:
        r = table["rayleigh"]
        if not isinstance(r, dict) or set(r) - {"alpha", "beta"}:
            problems.add(f"{key}.rayleigh", f"expected a table {{alpha = 1/s, beta = s}}, got {r!r}")
        else:
            a = _positive(problems, f"{key}.rayleigh.alpha", r.get("alpha", 0.0), allow_zero=True)
            b = _positive(problems, f"{key}.rayleigh.beta", r.get("beta", 0.0), allow_zero=True)
            kw["damping"] = Damping("rayleigh", alpha=a or 0.0, beta=b or 0.0)
    else:
        d = table.get("damping_ratio", 0.0)
        if isinstance(d, list):
            vals = [_positive(problems, f"{key}.damping_ratio[{i + 1}]", x, allow_zero=True) for i, x in enumerate(d)]
            if not d:
                problems.add(f"{key}.damping_ratio", "the list of damping ratios is empty")
            kw["damping"] = Damping("per_mode", ratios=tuple(v or 0.0 for v in vals))
        else:
            kw["damping"] = Damping("uniform", ratio=_positive(problems, f"{key}.damping_ratio", d, allow_zero=True) or 0.0)

    solver = table.get("solver", "auto")
    if solver not in ("auto", "dense", "sparse"):
        problems.add(f"{key}.solver", f"expected 'auto', 'dense' or 'sparse', got {solver!r}")
    kw["solver"] = solver

    # paths
    paths = table.get("path", [])
    if not isinstance(paths, list) or not all(isinstance(p, dict) for p in paths):
        problems.add(f"{key}.path", f"expected an array of tables [[{key}.path]], got {paths!r}")
        paths = []
    if btype == "beam":
        offsets = []
        for i, p in enumerate(paths):
            pk = f"{key}.path[{i + 1}]"
            for k in sorted(set(p) - {"offset", "name"}):
                problems.add(f"{pk}.{k}", "unknown key; a beam path takes offset (m) and name")
            off = p.get("offset", 0.0)
            if not _is_number(off):
                problems.add(f"{pk}.offset", f"expected a number (m), got {off!r}")
            offsets.append(float(off) if _is_number(off) else 0.0)
        kw["path_offsets"] = tuple(offsets) or (0.0,)
    else:
        nodes = []
        for i, p in enumerate(paths):
            pk = f"{key}.path[{i + 1}]"
            for k in sorted(set(p) - {"nodes", "name"}):
                problems.add(f"{pk}.{k}", "unknown key; a path of an imported model takes nodes (node ids) and name")
            ids = p.get("nodes")
            if not isinstance(ids, list) or len(ids) < 2 or not all(isinstance(n, int) and not isinstance(n, bool) for n in ids):
                problems.add(f"{pk}.nodes", f"expected a list of at least two node ids (integers), got {ids!r}")
            else:
                nodes.append(tuple(ids))
        if not paths and btype == "matrices":
            problems.add(f"{key}.path", "an imported model needs at least one [[bridge.path]] with nodes = [...]")
        kw["path_nodes"] = tuple(nodes)
    n_paths = len(kw.get("path_offsets", ())) if btype == "beam" else len(kw["path_nodes"])
    n_paths = 10**6 if btype == "opensees" else n_paths   # named by the model file, checked when it is run
    if any("name" in p for p in paths):
        kw["path_names"] = parse_path_names(paths, problems, key)

    if btype == "beam":
        spans = table.get("spans")
        spans_l = spans if isinstance(spans, list) else [spans]
        if spans is None:
            problems.add(f"{key}.spans", "missing: span lengths in m, e.g. spans = [25.0]")
            spans_l = []
        sp_vals = [_positive(problems, f"{key}.spans" + (f"[{i + 1}]" if isinstance(spans, list) else ""), s)
                   for i, s in enumerate(spans_l)]
        if isinstance(spans, list) and not spans:
            problems.add(f"{key}.spans", "the list of spans is empty")
        n_spans = len(spans_l)
        kw["spans"] = tuple(sp_vals) if None not in sp_vals else ()
        for name in ("EI", "mass_per_length"):
            if name not in table:
                problems.add(f"{key}.{name}", "missing" + (": flexural rigidity in N m^2" if name == "EI" else ": kg/m"))
            elif n_spans:
                kw[name] = _per_span(problems, f"{key}.{name}", table[name], n_spans)
        eps = table.get("elements_per_span", 20)
        if not isinstance(eps, int) or isinstance(eps, bool) or eps < 1:
            problems.add(f"{key}.elements_per_span", f"expected a whole number >= 1, got {eps!r}")
        elif eps > MAX_ELEMENTS_PER_SPAN:
            problems.add(f"{key}.elements_per_span", f"{eps} is more than {MAX_ELEMENTS_PER_SPAN}: the stiffness of "
                         f"such short Hermite elements is too ill-conditioned for double precision")
        else:
            kw["elements_per_span"] = eps
        sups = table.get("supports", ["pinned"] + ["roller"] * n_spans)
        if not isinstance(sups, list) or len(sups) != n_spans + 1:
            problems.add(f"{key}.supports", f"expected a list of {n_spans + 1} supports (one per span end), got {sups!r}")
        else:
            parsed = [_support(problems, f"{key}.supports[{i + 1}]", s) for i, s in enumerate(sups)]
            kw["supports"] = tuple(parsed)
        mm = table.get("mass_model", "consistent")
        if mm not in ("consistent", "lumped"):
            problems.add(f"{key}.mass_model", f"expected 'consistent' or 'lumped', got {mm!r}")
        kw["lumped_mass"] = mm == "lumped"
        pms = table.get("point_mass", [])
        total = sum(x for x in kw["spans"]) if kw["spans"] else None
        out = []
        for i, pm in enumerate(pms if isinstance(pms, list) else [None]):
            pk = f"{key}.point_mass[{i + 1}]"
            if not isinstance(pm, dict) or set(pm) != {"s", "mass"}:
                problems.add(pk, f"expected a table {{s = m, mass = kg}}, got {pm!r}")
                continue
            s = pm["s"]
            m = _positive(problems, f"{pk}.mass", pm["mass"])
            if not _is_number(s) or (total is not None and not 0 <= s <= total):
                problems.add(f"{pk}.s", f"expected a position on the beam, 0 <= s <= {total} m, got {s!r}")
                continue
            if m is not None:
                out.append((float(s), m))
        kw["point_masses"] = tuple(out)
    elif btype in IMPORT_TYPES:
        kw["imported"] = parse_import(table, problems, key, Path(base_dir), kw["path_nodes"])
    elif btype == "opensees":
        kw["model"] = parse_model_file(table.get("model"), problems, key, Path(base_dir), paths)
    else:
        base_dir = Path(base_dir)
        for name in ("mass_matrix", "stiffness_matrix", "dofs", "nodes"):
            if name not in table:
                problems.add(f"{key}.{name}", "missing: " + {
                    "mass_matrix": "Matrix Market file of M", "stiffness_matrix": "Matrix Market file of K",
                    "dofs": "CSV file with columns node,dof (one row per matrix row)",
                    "nodes": "CSV file with columns node,x,y,z"}[name])
            else:
                kw[name] = _file(problems, f"{key}.{name}", table[name], base_dir)
        vd = table.get("vertical_dof", "UZ")
        if not isinstance(vd, str) or not vd:
            problems.add(f"{key}.vertical_dof", f"expected a DOF name such as 'UZ', got {vd!r}")
        kw["vertical_dof"] = vd

    route = table.get("route", "modal")
    kw["route"], kw["full"] = parse_full(table.get("full"), route, problems, key)
    # a bad route is reported once: [bridge.opensees] is not judged against parse_full's "modal" stand-in
    kw["opensees"] = parse_opensees(table.get("opensees") if kw["route"] == route else None, kw["route"], btype,
                                    problems, key)
    kw.update(parse_basis(table, problems, key, btype, kw["route"], len(kw.get("spans", ()))))
    if btype == "beam":
        kw.update(parse_spatial(table, problems, key, len(kw["spans"]), _per_span))

    # static correction modes: a count (equally spaced per path) or positions on path 1.. (m)
    sm = table.get("static_modes", [])
    if isinstance(sm, int) and not isinstance(sm, bool):
        if sm < 0:
            problems.add(f"{key}.static_modes", f"expected a count >= 0 or a list of positions s (m), got {sm!r}")
        kw["static_modes"] = ("count", max(sm, 0))
    elif isinstance(sm, list) and all(_is_number(s) for s in sm):
        kw["static_modes"] = ("positions",) + tuple(float(s) for s in sm)
    else:
        problems.add(f"{key}.static_modes", f"expected a count or a list of positions s in m, got {sm!r}")

    mons = table.get("monitor", [])
    names = set()
    monitors = []
    for i, m in enumerate(mons if isinstance(mons, list) else [None]):
        mk = f"{key}.monitor[{i + 1}]"
        if not isinstance(m, dict):
            problems.add(mk, f"expected a table {{name, s, path}}, got {m!r}")
            continue
        for k in sorted(set(m) - {"name", "s", "path"}):
            problems.add(f"{mk}.{k}", "unknown key; a monitor takes name, s (m) and path (1-based)")
        name = m.get("name")
        if not isinstance(name, str) or not name.isidentifier():
            problems.add(f"{mk}.name", f"expected a name of letters, digits and _, got {name!r}")
            continue
        if name in names:
            problems.add(f"{mk}.name", f"monitor name {name!r} is used twice")
        names.add(name)
        s = m.get("s")
        total = sum(kw["spans"]) if btype == "beam" and kw.get("spans") else None
        if not _is_number(s) or s < 0 or (total is not None and s > total):
            problems.add(f"{mk}.s", f"expected a position on the bridge (0 <= s{' <= ' + str(total) if total else ''} m), got {s!r}")
            continue
        path = m.get("path", 1)
        if not isinstance(path, int) or isinstance(path, bool) or not 1 <= path <= max(n_paths, 1):
            problems.add(f"{mk}.path", f"expected a path number from 1 to {n_paths}, got {path!r}")
            continue
        monitors.append(Monitor(name, float(s), path))
    kw["monitors"] = tuple(monitors)

    cp = table.get("contact_paths")
    if cp is not None:
        if not isinstance(cp, list) or not cp or not all(isinstance(p, int) and not isinstance(p, bool) and 1 <= p <= n_paths for p in cp):
            problems.add(f"{key}.contact_paths", f"expected a non-empty list of path numbers from 1 to {n_paths}, got {cp!r}")
        else:
            kw["contact_paths"] = tuple(cp)

    if len(problems.problems) > start:
        return None
    return BridgeSpec(source=str(problems.source) if problems.source else None, **kw)


def load_bridge_spec(path: str | Path) -> BridgeSpec:
    """Read the ``[bridge]`` table of a scenario file on its own (for tools and tests)."""
    try:
        import tomllib
    except ImportError:  # Python 3.10
        import tomli as tomllib

    path = Path(path)
    problems = ProblemCollector(path)
    try:
        data = tomllib.loads(path.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"cannot read the scenario: {exc}", path) from None
    if "bridge" not in data:
        raise ScenarioError("bridge: missing [bridge] table", path)
    spec = parse_bridge(data["bridge"], problems, "bridge", path.parent)
    problems.raise_if_any()
    return spec
