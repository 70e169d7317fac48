"""Validate the ``[vehicle]`` table of a scenario into a frozen :class:`VehicleSpec`.

Every problem is collected with its key path (``vehicle.mass``,
``vehicle.irregularity[2].class``) and the offending value; nothing is built from a
table that had problems. See ``VEHICLE_TYPES`` for the keys of each type.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Dict, Mapping, Tuple

import numpy as np

from vbi_common.errors import ProblemCollector
from vehicle_fmu.irregularity_spec import parse_irregularity, profile_max_frequency
from vehicle_fmu.tables import MISSING, Table, read_csv_columns
from vehicle_fmu.vehicle_kernels import library
from vehicle_fmu.vehicle_kernels.model import VehicleModel, contact_forces, static_equilibrium

__all__ = ["VEHICLE_TYPES", "VehicleSpec", "parse_vehicle", "check_contact_paths", "load_vehicle",
           "profile_max_frequency"]


# --- vehicle types ------------------------------------------------------------------------
def _axle_keys(t: Table, n: int | None) -> Dict[str, Any]:
    """Per-axle keys: a number for every axle or a list of ``n`` numbers (n None: unknown)."""
    return dict(
        wheel_mass=t.numbers("wheel_mass", "kg", n, positive=True),
        suspension_stiffness=t.numbers("suspension_stiffness", "N/m", n, positive=True),
        tyre_stiffness=t.numbers("tyre_stiffness", "N/m", n, positive=True),
        suspension_damping=t.numbers("suspension_damping", "N s/m", n, default=0.0, nonnegative=True),
        tyre_damping=t.numbers("tyre_damping", "N s/m", n, default=0.0, nonnegative=True))


def _moving_force(t: Table, base_dir: Path, g: float):
    """``loads`` are Fz values as INTERFACE.md defines them: force on the bridge, weight < 0."""
    loads: Tuple[float, ...] | None
    offsets: Tuple[float, ...] | None
    if t.has("axle_file"):
        if t.has("loads") or t.has("offsets"):
            t.problems.add(t.key_of("axle_file"), "give either axle_file or loads and offsets, not both")
        fname = t.string("axle_file")
        t.used.update({"loads", "offsets"})
        if fname is None:
            return None
        data = read_csv_columns(Path(base_dir) / fname, ["offset", "Fz"], t.problems, t.key_of("axle_file"))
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
        key = t.key_of("axle_file") if where else f"{t.key_of('loads')}[{i}]"
        t.problems.add(key, (f"{'row ' + str(i) + ' of ' + where + ': ' if where else ''}a load is Fz, the force on the "
                             f"bridge (weight is negative, e.g. -170e3 N); got {f!r} > 0"))
        return None
    if len(loads) != len(offsets):
        t.problems.add(t.key_of("offsets"), f"expected {len(loads)} offsets (one per load), got {len(offsets)}")
        return None
    if offsets[0] != 0.0 or any(b < a for a, b in zip(offsets, offsets[1:])):
        t.problems.add(t.key_of("offsets"), f"must start at 0 (the leading contact) and not decrease, got {list(offsets)!r}")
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
        t.problems.add(t.key_of("cg_offset"), f"must lie between the axles (0 .. {p['wheelbase']!r} m behind the front axle), "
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
        t.problems.add(t.key_of("axle_offsets"), f"expected at least 2 offsets starting at 0 (the front axle), got {list(off)!r}")
    p = dict(body_mass=t.number("body_mass", "kg", positive=True),
             pitch_inertia=t.number("pitch_inertia", "kg m^2", positive=True),
             axle_offsets=off, cg_offset=t.number("cg_offset", "m", nonnegative=True))
    p.update(_axle_keys(t, n))
    return p, lambda p: library.rigid_truck(gravity=g, **p)


def _tractor_semitrailer(t, base_dir, g):
    t_off = t.numbers("tractor_axle_offsets", "m", scalar_ok=False, nonnegative=True, increasing=True)
    s_off = t.numbers("trailer_axle_offsets", "m", scalar_ok=False, positive=True, increasing=True)
    if t_off is not None and t_off[0] != 0.0:
        t.problems.add(t.key_of("tractor_axle_offsets"), f"must start at 0 (the front axle), got {list(t_off)!r}")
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


def _rail_data(t: Table) -> Dict[str, Any]:
    preset = t.choice("preset", list(library.RAIL_CAR_PRESETS), None, what="rail car preset")
    base = library.RAIL_CAR_PRESETS[preset].__dict__ if preset else {}
    p: Dict[str, Any] = {}
    for name, unit in _RAIL_UNITS.items():
        damping = name.endswith("damping")
        p[name] = t.number(name, unit, base.get(name, 0.0 if damping else MISSING),
                           positive=not damping, nonnegative=damping)
    return p


def _rail_contact(t: Table) -> str | None:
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
    n_gaps = None if p["cars"] is None else max(p["cars"] - 1, 1)
    spacing = t.numbers("car_spacing", "m", n_gaps, positive=True)
    p["car_spacing"] = spacing
    car_length = (None if None in (p["bogie_spacing"], p["bogie_wheelbase"])
                  else p["bogie_spacing"] + p["bogie_wheelbase"])
    if spacing is not None and car_length is not None and min(spacing) <= car_length:
        t.problems.add(t.key_of("car_spacing"), f"must exceed bogie_spacing + bogie_wheelbase = {car_length!r} m "
                                                f"(leading wheelset to leading wheelset), got {list(spacing)!r}")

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
        """Content hash of :meth:`build_data`."""
        return hashlib.sha256(json.dumps(self.build_data(), sort_keys=True).encode()).hexdigest()

    def __hash__(self) -> int:  # the profile components are dicts: hash their content
        return hash((self.build_key(), self.speed, self.start, self.acceleration, self.seed))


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
    t = Table(table, problems, key)
    kind = t.choice("type", list(VEHICLE_TYPES), what="vehicle type")
    speed = t.number("speed", "m/s", nonnegative=True)
    start = t.number("start", "m", 0.0)
    accel = t.number("acceleration", "m/s^2", 0.0)
    patch = t.number("patch_length", "m", 0.0, nonnegative=True)
    max_sub = t.number("max_substep", "s", 1e-3, positive=True)
    if speed is not None and accel is not None and speed == 0.0 and accel < 0.0:
        problems.add(f"{key}.acceleration", f"a vehicle at rest cannot brake (speed 0, acceleration {accel!r})")
    comps: Tuple[Dict[str, Any], ...] = ()
    seed = 0
    t.used.add("irregularity")
    if "irregularity" in table:
        comps, seed = parse_irregularity(table["irregularity"], problems, f"{key}.irregularity", base_dir)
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
    # no problems: every reader returned a value
    assert built is not None and kind is not None and speed is not None and start is not None
    assert accel is not None and patch is not None and max_sub is not None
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
