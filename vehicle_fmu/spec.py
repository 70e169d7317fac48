"""Validate the ``[vehicle]`` table of a scenario into a frozen :class:`VehicleSpec`.

Every problem is collected with its key path (``vehicle.mass``,
``vehicle.irregularity[2].class``) and the offending value; nothing is built from a
table that had problems. See ``VEHICLE_TYPES`` for the keys of each type.
"""

from __future__ import annotations

import csv
import hashlib
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, List, Mapping, Sequence, Tuple

import numpy as np

from orchestrator.errors import ProblemCollector, ScenarioError
from vehicle_fmu.vehicle_kernels import library
from vehicle_fmu.vehicle_kernels.irregularity import FRA_CLASSES, ISO8608_CLASSES, SPECTRA
from vehicle_fmu.vehicle_kernels.model import VehicleModel, contact_forces, static_equilibrium

_MISSING = object()


class _Table:
    """Reads typed keys from one TOML table, recording problems; ``finish`` flags unknown keys."""

    def __init__(self, table: Mapping, problems: ProblemCollector, key: str):
        self.table, self.problems, self.key = table, problems, key
        self.used: set = set()

    def _k(self, name: str) -> str:
        return f"{self.key}.{name}"

    def has(self, name: str) -> bool:
        return name in self.table

    def number(self, name: str, unit: str, default: Any = _MISSING, minimum: float | None = None,
               positive: bool = False, nonnegative: bool = False) -> float | None:
        self.used.add(name)
        if name not in self.table:
            if default is _MISSING:
                self.problems.add(self._k(name), f"required key is missing (a number in {unit})")
                return None
            return default
        return self._check_number(self._k(name), self.table[name], unit, minimum, positive, nonnegative)

    def _check_number(self, key, v, unit, minimum=None, positive=False, nonnegative=False):
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            self.problems.add(key, f"expected a finite number in {unit}, got {v!r}")
            return None
        v = float(v)
        if positive and not v > 0:
            self.problems.add(key, f"must be > 0 {unit}, got {v!r}")
            return None
        if nonnegative and v < 0:
            self.problems.add(key, f"must be >= 0 {unit}, got {v!r}")
            return None
        if minimum is not None and v < minimum:
            self.problems.add(key, f"must be >= {minimum} {unit}, got {v!r}")
            return None
        return v

    def numbers(self, name: str, unit: str, length: int | None = None, scalar_ok: bool = True,
                default: Any = _MISSING, positive: bool = False, nonnegative: bool = False,
                increasing: bool = False) -> Tuple[float, ...] | None:
        """A number (broadcast to ``length``) or a list of numbers."""
        self.used.add(name)
        if name not in self.table:
            if default is _MISSING:
                self.problems.add(self._k(name), f"required key is missing (a list of numbers in {unit})")
                return None
            return tuple(float(default) for _ in range(length or 1))
        v = self.table[name]
        if not isinstance(v, (list, tuple)):
            if not scalar_ok:
                self.problems.add(self._k(name), f"expected a list of numbers in {unit}, got {v!r}")
                return None
            x = self._check_number(self._k(name), v, unit, None, positive, nonnegative)
            return None if x is None else tuple(x for _ in range(length or 1))
        if length is not None and len(v) != length:
            self.problems.add(self._k(name), f"expected {length} values (one per axle), got {len(v)}: {list(v)!r}")
            return None
        if not v:
            self.problems.add(self._k(name), f"expected a non-empty list of numbers in {unit}")
            return None
        out = [self._check_number(f"{self._k(name)}[{i + 1}]", x, unit, None, positive, nonnegative)
               for i, x in enumerate(v)]
        if any(x is None for x in out):
            return None
        if increasing and any(b <= a for a, b in zip(out, out[1:])):
            self.problems.add(self._k(name), f"must be strictly increasing, got {out!r}")
            return None
        return tuple(out)

    def integer(self, name: str, default: Any = _MISSING, minimum: int | None = None) -> int | None:
        self.used.add(name)
        if name not in self.table:
            if default is _MISSING:
                self.problems.add(self._k(name), "required key is missing (an integer)")
                return None
            return default
        v = self.table[name]
        if isinstance(v, bool) or not isinstance(v, int):
            self.problems.add(self._k(name), f"expected an integer, got {v!r}")
            return None
        if minimum is not None and v < minimum:
            self.problems.add(self._k(name), f"must be >= {minimum}, got {v!r}")
            return None
        return v

    def choice(self, name: str, choices: Sequence, default: Any = _MISSING, what: str = "value"):
        self.used.add(name)
        if name not in self.table:
            if default is _MISSING:
                self.problems.add(self._k(name), f"required key is missing (one of {list(choices)!r})")
                return None
            return default
        v = self.table[name]
        if v not in choices or isinstance(v, bool):
            self.problems.add(self._k(name), f"unknown {what} {v!r}; expected one of {list(choices)!r}")
            return None
        return v

    def string(self, name: str, default: Any = _MISSING) -> str | None:
        self.used.add(name)
        if name not in self.table:
            if default is _MISSING:
                self.problems.add(self._k(name), "required key is missing (a string)")
                return None
            return default
        v = self.table[name]
        if not isinstance(v, str) or not v:
            self.problems.add(self._k(name), f"expected a non-empty string, got {v!r}")
            return None
        return v

    def finish(self, allowed_extra: Sequence[str] = ()) -> None:
        for name in self.table:
            if name not in self.used and name not in allowed_extra:
                self.problems.add(self._k(name), f"unknown key (value {self.table[name]!r}); "
                                  f"keys here are {sorted(self.used | set(allowed_extra))!r}")


def read_csv_columns(path: Path, columns: Sequence[str], problems: ProblemCollector, key: str
                     ) -> Dict[str, np.ndarray] | None:
    """Read numeric columns by header name from a CSV file (``#`` lines are comments)."""
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as e:
        problems.add(key, f"cannot read file {str(path)!r}: {e.strerror or e}")
        return None
    lines = [ln for ln in text.splitlines() if ln.strip() and not ln.lstrip().startswith("#")]
    rows = list(csv.reader(io.StringIO("\n".join(lines))))
    if not rows:
        problems.add(key, f"file {str(path)!r} is empty; expected a header with columns {list(columns)!r}")
        return None
    header = [h.strip() for h in rows[0]]
    missing = [c for c in columns if c not in header]
    if missing:
        problems.add(key, f"file {str(path)!r} has no column {', '.join(map(repr, missing))}; "
                          f"its header is {header!r}, expected columns {list(columns)!r}")
        return None
    idx = [header.index(c) for c in columns]
    data: Dict[str, List[float]] = {c: [] for c in columns}
    for line_no, row in enumerate(rows[1:], start=2):
        for c, i in zip(columns, idx):
            try:
                v = float(row[i])
                if not math.isfinite(v):
                    raise ValueError
            except (IndexError, ValueError):
                problems.add(key, f"file {str(path)!r} row {line_no}, column {c!r}: expected a finite number, "
                                  f"got {row[i] if i < len(row) else ''!r}")
                return None
            data[c].append(v)
    if len(data[columns[0]]) < 1:
        problems.add(key, f"file {str(path)!r} has a header but no data rows")
        return None
    return {c: np.array(v) for c, v in data.items()}


# --- irregularity ---------------------------------------------------------------------
IRREGULARITY_TYPES = ("none", "iso8608", "fra", "german", "step", "ramp", "cosine_bump", "sine", "csv")


def _parse_component(t: _Table, base_dir: Path) -> Tuple[Dict[str, Any] | None, int | None]:
    kind = t.choice("type", IRREGULARITY_TYPES, what="irregularity type")
    seed = None
    comp: Dict[str, Any] = {"type": kind}
    if kind in SPECTRA:
        if kind == "iso8608":
            comp["class"] = t.choice("class", list(ISO8608_CLASSES), what="ISO 8608 road class")
        elif kind == "fra":
            comp["class"] = t.choice("class", list(FRA_CLASSES), what="FRA track class")
        lo = t.number("min_frequency", "cycles/m", SPECTRA[kind].min_frequency, positive=True)
        hi = t.number("max_frequency", "cycles/m", SPECTRA[kind].max_frequency, positive=True)
        if lo is not None and hi is not None and hi <= lo:
            t.problems.add(t._k("max_frequency"), f"must exceed min_frequency = {lo!r} cycles/m, got {hi!r}")
        comp.update(min_frequency=lo, max_frequency=hi, harmonics=t.integer("harmonics", 1000, minimum=1))
        seed = t.integer("seed", None, minimum=0)
    elif kind == "step":
        comp.update(position=t.number("position", "m"), height=t.number("height", "m"))
    elif kind == "ramp":
        comp.update(start=t.number("start", "m"), end=t.number("end", "m"), height=t.number("height", "m"))
        if comp["start"] is not None and comp["end"] is not None and comp["end"] <= comp["start"]:
            t.problems.add(t._k("end"), f"must be > start = {comp['start']!r} m, got {comp['end']!r}")
    elif kind == "cosine_bump":
        comp.update(start=t.number("start", "m"), length=t.number("length", "m", positive=True),
                    height=t.number("height", "m"))
    elif kind == "sine":
        comp.update(amplitude=t.number("amplitude", "m"), wavelength=t.number("wavelength", "m", positive=True),
                    phase=t.number("phase", "rad", 0.0))
        for bound in ("start", "end"):
            if t.has(bound):
                comp[bound] = t.number(bound, "m")
    elif kind == "csv":
        fname = t.string("file")
        s_col, z_col = t.string("s_column", "s"), t.string("z_column", "z")
        if fname is not None and s_col and z_col:
            data = read_csv_columns(Path(base_dir) / fname, [s_col, z_col], t.problems, t._k("file"))
            if data is not None:
                s = data[s_col]
                if len(s) < 2 or np.any(np.diff(s) <= 0):
                    t.problems.add(t._k("file"), f"file {fname!r}: column {s_col!r} must be strictly increasing "
                                                 f"with at least 2 rows")
                else:
                    comp = {"type": "table", "s": s.tolist(), "z": data[z_col].tolist()}
    t.finish()
    return comp, seed


def _parse_irregularity(value: Any, problems: ProblemCollector, key: str, base_dir: Path):
    tables = value if isinstance(value, list) else [value]
    comps, seeds = [], []
    for i, tab in enumerate(tables):
        k = f"{key}[{i + 1}]" if isinstance(value, list) else key
        if not isinstance(tab, Mapping):
            problems.add(k, f"expected a table with a 'type' key, got {tab!r}")
            continue
        c, seed = _parse_component(_Table(tab, problems, k), base_dir)
        if seed is not None:
            seeds.append((k, seed))
        if c is not None and c.get("type") not in (None, "none"):
            comps.append(c)
    if len({s for _, s in seeds}) > 1:
        problems.add(key, f"random components must share one seed, got {[(k + '.seed', s) for k, s in seeds]!r}")
    return tuple(comps), (seeds[0][1] if seeds else 0)


def profile_max_frequency(components: Sequence[Mapping]) -> float:
    """Highest spatial frequency of the profile content, cycles/m (sets the substep)."""
    f = 0.0
    for c in components:
        t = c["type"]
        if t in SPECTRA:
            f = max(f, c["max_frequency"])
        elif t == "ramp":
            f = max(f, 1.0 / (c["end"] - c["start"]))
        elif t == "cosine_bump":
            f = max(f, 1.0 / c["length"])
        elif t == "sine":
            f = max(f, 1.0 / c["wavelength"])
        elif t == "table":
            f = max(f, 0.5 / float(np.min(np.diff(c["s"]))))
    return f


# --- vehicle types ------------------------------------------------------------------------
def _axle_keys(t: _Table, n: int | None) -> Dict[str, Any]:
    """Per-axle keys: a number for every axle or a list of ``n`` numbers (n None: unknown)."""
    return dict(
        wheel_mass=t.numbers("wheel_mass", "kg", n, positive=True),
        suspension_stiffness=t.numbers("suspension_stiffness", "N/m", n, positive=True),
        tyre_stiffness=t.numbers("tyre_stiffness", "N/m", n, positive=True),
        suspension_damping=t.numbers("suspension_damping", "N s/m", n, default=0.0, nonnegative=True),
        tyre_damping=t.numbers("tyre_damping", "N s/m", n, default=0.0, nonnegative=True))


def _moving_force(t: _Table, base_dir: Path, g: float):
    """``loads`` are Fz values as INTERFACE.md defines them: force on the bridge, weight < 0."""
    if t.has("axle_file"):
        if t.has("loads") or t.has("offsets"):
            t.problems.add(t._k("axle_file"), "give either axle_file or loads and offsets, not both")
        fname = t.string("axle_file")
        t.used.update({"loads", "offsets"})
        if fname is None:
            return None
        data = read_csv_columns(Path(base_dir) / fname, ["offset", "Fz"], t.problems, t._k("axle_file"))
        if data is None:
            return None
        loads, offsets = tuple(data["Fz"].tolist()), tuple(data["offset"].tolist())
        where = f"{fname!r} column 'Fz'"
    else:
        loads = t.numbers("loads", "N", scalar_ok=False)
        offsets = t.numbers("offsets", "m", None if loads is None else len(loads), scalar_ok=False, nonnegative=True)
        where = None
    if loads is None or offsets is None:
        return None
    upward = [(i + 1, f) for i, f in enumerate(loads) if f > 0]
    if upward:
        i, f = upward[0]
        key = t._k("axle_file") if where else f"{t._k('loads')}[{i}]"
        t.problems.add(key, (f"{'row ' + str(i) + ' of ' + where + ': ' if where else ''}a load is Fz, the force on the "
                             f"bridge (weight is negative, e.g. -170e3 N); got {f!r} > 0"))
        return None
    if len(loads) != len(offsets):
        t.problems.add(t._k("offsets"), f"expected {len(loads)} offsets (one per load), got {len(offsets)}")
        return None
    if offsets[0] != 0.0 or any(b < a for a, b in zip(offsets, offsets[1:])):
        t.problems.add(t._k("offsets"), f"must start at 0 (the leading contact) and not decrease, got {list(offsets)!r}")
        return None
    return {"loads": loads, "offsets": offsets}, lambda p: library.moving_forces(p["loads"], p["offsets"])


def _hslm(t, base_dir, g):
    name = t.choice("train", list(library.HSLM_TRAINS), what="HSLM train")
    return None if name is None else ({"train": name}, lambda p: library.hslm(p["train"]))


def _sprung_mass(t, base_dir, g):
    p = dict(mass=t.number("mass", "kg", positive=True), stiffness=t.number("stiffness", "N/m", positive=True),
             damping=t.number("damping", "N s/m", 0.0, nonnegative=True))
    return p, lambda p: library.sprung_mass(gravity=g, **p)


def _quarter_car(t, base_dir, g):
    p = dict(body_mass=t.number("body_mass", "kg", positive=True), wheel_mass=t.number("wheel_mass", "kg", positive=True),
             suspension_stiffness=t.number("suspension_stiffness", "N/m", positive=True),
             tyre_stiffness=t.number("tyre_stiffness", "N/m", positive=True),
             suspension_damping=t.number("suspension_damping", "N s/m", 0.0, nonnegative=True),
             tyre_damping=t.number("tyre_damping", "N s/m", 0.0, nonnegative=True))
    return p, lambda p: library.quarter_car(gravity=g, **p)


def _half_car(t, base_dir, g):
    p = dict(body_mass=t.number("body_mass", "kg", positive=True),
             pitch_inertia=t.number("pitch_inertia", "kg m^2", positive=True),
             wheelbase=t.number("wheelbase", "m", positive=True), cg_offset=t.number("cg_offset", "m", nonnegative=True))
    p.update(_axle_keys(t, 2))
    if p["wheelbase"] is not None and p["cg_offset"] is not None and p["cg_offset"] > p["wheelbase"]:
        t.problems.add(t._k("cg_offset"), f"must lie between the axles (0 .. {p['wheelbase']!r} m behind the front axle), "
                                          f"got {p['cg_offset']!r}")

    def make(p):
        q = dict(p)
        wb = q.pop("wheelbase")
        return library.rigid_truck(axle_offsets=[0.0, wb], gravity=g, kind="half_car", **q)
    return p, make


def _truck(t, base_dir, g):
    off = t.numbers("axle_offsets", "m", scalar_ok=False, nonnegative=True, increasing=True)
    n = len(off) if off else None
    if off is not None and (off[0] != 0.0 or len(off) < 2):
        t.problems.add(t._k("axle_offsets"), f"expected at least 2 offsets starting at 0 (the front axle), got {list(off)!r}")
    p = dict(body_mass=t.number("body_mass", "kg", positive=True),
             pitch_inertia=t.number("pitch_inertia", "kg m^2", positive=True),
             axle_offsets=off, cg_offset=t.number("cg_offset", "m", nonnegative=True))
    p.update(_axle_keys(t, n))
    return p, lambda p: library.rigid_truck(gravity=g, **p)


def _tractor_semitrailer(t, base_dir, g):
    t_off = t.numbers("tractor_axle_offsets", "m", scalar_ok=False, nonnegative=True, increasing=True)
    s_off = t.numbers("trailer_axle_offsets", "m", scalar_ok=False, positive=True, increasing=True)
    if t_off is not None and t_off[0] != 0.0:
        t.problems.add(t._k("tractor_axle_offsets"), f"must start at 0 (the front axle), got {list(t_off)!r}")
    n = len(t_off) + len(s_off) if t_off and s_off else None
    p = dict(tractor_mass=t.number("tractor_mass", "kg", positive=True),
             tractor_pitch_inertia=t.number("tractor_pitch_inertia", "kg m^2", positive=True),
             tractor_axle_offsets=t_off, tractor_cg_offset=t.number("tractor_cg_offset", "m", nonnegative=True),
             kingpin_offset=t.number("kingpin_offset", "m", nonnegative=True),
             trailer_mass=t.number("trailer_mass", "kg", positive=True),
             trailer_pitch_inertia=t.number("trailer_pitch_inertia", "kg m^2", positive=True),
             trailer_cg_offset=t.number("trailer_cg_offset", "m", positive=True), trailer_axle_offsets=s_off)
    p.update(_axle_keys(t, n))
    return p, lambda p: library.tractor_semitrailer(gravity=g, **p)


_RAIL_UNITS = {"body_mass": "kg", "body_pitch_inertia": "kg m^2", "bogie_mass": "kg", "bogie_pitch_inertia": "kg m^2",
               "wheelset_mass": "kg", "bogie_spacing": "m", "bogie_wheelbase": "m", "primary_stiffness": "N/m",
               "primary_damping": "N s/m", "secondary_stiffness": "N/m", "secondary_damping": "N s/m",
               "hertz_constant": "N/m^1.5"}


def _rail_data(t: _Table) -> Dict[str, Any]:
    preset = t.choice("preset", list(library.RAIL_CAR_PRESETS), None, what="rail car preset")
    base = library.RAIL_CAR_PRESETS[preset].__dict__ if preset else {}
    p: Dict[str, Any] = {}
    for name, unit in _RAIL_UNITS.items():
        damping = name.endswith("damping")
        p[name] = t.number(name, unit, base.get(name, 0.0 if damping else _MISSING),
                           positive=not damping, nonnegative=damping)
    return p


def _rail_contact(t: _Table) -> str | None:
    return t.choice("contact", ["hertz", "rigid"], "hertz", what="rail contact model")


def _rail_car(t, base_dir, g):
    p = _rail_data(t)
    p["contact"] = _rail_contact(t)

    def make(p):
        q = dict(p)
        contact = q.pop("contact")
        return library.rail_car(library.RailCarData(**q), gravity=g, contact=contact)
    return p, make


def _train(t, base_dir, g):
    p = _rail_data(t)
    p["contact"] = _rail_contact(t)
    p["cars"] = t.integer("cars", minimum=1)
    p["car_spacing"] = t.number("car_spacing", "m", positive=True)
    if None not in (p["car_spacing"], p["bogie_spacing"], p["bogie_wheelbase"]) and \
            p["car_spacing"] <= p["bogie_spacing"] + p["bogie_wheelbase"]:
        t.problems.add(t._k("car_spacing"), f"must exceed bogie_spacing + bogie_wheelbase = "
                                            f"{p['bogie_spacing'] + p['bogie_wheelbase']!r} m, got {p['car_spacing']!r}")

    def make(p):
        q = dict(p)
        n, spacing, contact = q.pop("cars"), q.pop("car_spacing"), q.pop("contact")
        return library.train(library.RailCarData(**q), n, spacing, gravity=g, contact=contact)
    return p, make


#: Vehicle types and their parsers (keys read by each parser are its allowed keys).
VEHICLE_TYPES: Dict[str, Callable] = {
    "moving_force": _moving_force, "hslm": _hslm, "sprung_mass": _sprung_mass, "quarter_car": _quarter_car,
    "half_car": _half_car, "truck": _truck, "tractor_semitrailer": _tractor_semitrailer,
    "rail_car": _rail_car, "train": _train,
}


@dataclass(frozen=True)
class VehicleSpec:
    """A validated vehicle.

    Attributes
    ----------
    type : str
        Key of :data:`VEHICLE_TYPES`.
    speed : float
        Initial speed, m/s.
    start : float
        Path coordinate of the leading contact at t = 0, m.
    acceleration : float
        m/s^2 (negative: braking to rest).
    parameters : tuple of (str, value)
        The type-specific keys, validated.
    irregularity : tuple of dict
        Profile components (CSV data embedded), JSON-able.
    seed : int
        Seed of the random profile components.
    patch_length : float
        Tyre-patch smoothing length, m (0: none).
    gravity : float
        m/s^2.
    contact_paths : tuple of int
        1-based path index of each contact, in contact order.
    max_substep : float
        Upper bound of the integrator substep, s.
    model : VehicleModel
        The assembled model (not compared).
    """

    type: str
    speed: float
    start: float
    acceleration: float
    parameters: Tuple[Tuple[str, Any], ...]
    irregularity: Tuple[Dict[str, Any], ...]
    seed: int
    patch_length: float
    gravity: float
    contact_paths: Tuple[int, ...]
    max_substep: float
    model: VehicleModel = field(compare=False, repr=False)

    @property
    def n_contacts(self) -> int:
        return len(self.contact_paths)

    @property
    def contact_offsets(self) -> Tuple[float, ...]:
        return tuple(self.model.contact_offsets.tolist())

    def build_data(self) -> Dict[str, Any]:
        """Everything fixed at build (no speed, start, acceleration or seed), JSON-able."""
        return {"type": self.type, "parameters": [[k, list(v) if isinstance(v, tuple) else v] for k, v in self.parameters],
                "irregularity": list(self.irregularity), "patch_length": self.patch_length, "gravity": self.gravity,
                "contact_paths": list(self.contact_paths), "max_substep": self.max_substep}

    def build_key(self) -> str:
        return hashlib.sha256(json.dumps(self.build_data(), sort_keys=True).encode()).hexdigest()


_COMMON = ("type", "speed", "start", "acceleration", "irregularity", "patch_length", "path", "paths", "max_substep")


def parse_vehicle(table: dict, problems: ProblemCollector, key: str = "vehicle", base_dir: Path = Path("."),
                  gravity: float = 9.81) -> VehicleSpec | None:
    """Validate a ``[vehicle]`` table.

    Parameters
    ----------
    table : dict
        The table as read from TOML.
    problems : ProblemCollector
        Receives every problem, keyed ``{key}.NAME``.
    key : str
        Key path of the table.
    base_dir : Path
        Folder that relative file names (axle lists, profiles) are relative to.
    gravity : float
        m/s^2.

    Returns
    -------
    VehicleSpec or None
        None when there were problems.
    """
    n_before = len(problems.problems)
    if not isinstance(table, Mapping):
        problems.add(key, f"expected a table, got {table!r}")
        return None
    t = _Table(table, problems, key)
    kind = t.choice("type", list(VEHICLE_TYPES), what="vehicle type")
    speed = t.number("speed", "m/s", nonnegative=True)
    start = t.number("start", "m", 0.0)
    accel = t.number("acceleration", "m/s^2", 0.0)
    patch = t.number("patch_length", "m", 0.0, nonnegative=True)
    max_sub = t.number("max_substep", "s", 1e-3, positive=True)
    if speed is not None and accel is not None and speed == 0.0 and accel < 0.0:
        problems.add(f"{key}.acceleration", f"a vehicle at rest cannot brake (speed 0, acceleration {accel!r})")
    comps, seed = (), 0
    t.used.add("irregularity")
    if "irregularity" in table:
        comps, seed = _parse_irregularity(table["irregularity"], problems, f"{key}.irregularity", base_dir)
    built = None
    if kind is not None:
        built = VEHICLE_TYPES[kind](t, base_dir, gravity)
        t.finish(allowed_extra=("path", "paths"))
    else:
        t.used.update(k for k in table if k not in _COMMON)  # unknown type: its keys cannot be judged
        t.finish(allowed_extra=("path", "paths"))
    model = None
    if built is not None and len(problems.problems) == n_before:
        params, make = built
        try:
            model = make(params)
            if model.n_dofs:
                x = static_equilibrium(model)
                F = contact_forces(model, -model.contact_map @ x, np.zeros(model.n_contacts))
                if np.any(F <= 0.0):
                    raise ValueError(f"at rest on a flat road contact(s) {[int(k) + 1 for k in np.nonzero(F <= 0)[0]]} "
                                     f"carry no load (contact forces {F.tolist()} N)")
        except (ValueError, np.linalg.LinAlgError) as e:
            problems.add(key, f"the {kind} parameters give no static equilibrium: {e}")
            model = None
    paths = _parse_paths(table, problems, key, model.n_contacts if model is not None else None)
    if model is None or paths is None or len(problems.problems) != n_before:
        return None
    params, _ = built
    return VehicleSpec(type=kind, speed=speed, start=start, acceleration=accel,
                       parameters=tuple(sorted(params.items())), irregularity=comps, seed=seed,
                       patch_length=patch, gravity=gravity, contact_paths=paths, max_substep=max_sub, model=model)


def _parse_paths(table: Mapping, problems: ProblemCollector, key: str, n_contacts: int | None):
    if "path" in table and "paths" in table:
        problems.add(f"{key}.paths", "give either path (all contacts) or paths (one per contact), not both")
        return None
    if "paths" in table:
        v = table["paths"]
        if not isinstance(v, list) or any(isinstance(p, bool) or not isinstance(p, int) or p < 1 for p in v):
            problems.add(f"{key}.paths", f"expected a list of path indices >= 1, got {v!r}")
            return None
        if n_contacts is not None and len(v) != n_contacts:
            problems.add(f"{key}.paths", f"expected {n_contacts} path indices (one per contact), got {len(v)}: {v!r}")
            return None
        return tuple(v)
    p = table.get("path", 1)
    if isinstance(p, bool) or not isinstance(p, int) or p < 1:
        problems.add(f"{key}.path", f"expected a path index >= 1, got {p!r}")
        return None
    return None if n_contacts is None else tuple([p] * n_contacts)


def check_contact_paths(spec: VehicleSpec, n_paths: int, problems: ProblemCollector, key: str = "vehicle") -> None:
    """Add a problem for every contact on a path the bridge does not have (paths 1..n_paths)."""
    for k, p in enumerate(spec.contact_paths, start=1):
        if not 1 <= p <= n_paths:
            problems.add(f"{key}.paths[{k}]" if len(set(spec.contact_paths)) > 1 else f"{key}.path",
                         f"contact {k} runs on path {p}, but the bridge has {n_paths} path(s) (1..{n_paths})")


def load_vehicle(table: dict, base_dir: Path = Path("."), gravity: float = 9.81, source=None) -> VehicleSpec:
    """:func:`parse_vehicle` that raises :class:`ScenarioError` on any problem."""
    problems = ProblemCollector(source)
    spec = parse_vehicle(table, problems, base_dir=base_dir, gravity=gravity)
    problems.raise_if_any()
    assert spec is not None
    return spec
