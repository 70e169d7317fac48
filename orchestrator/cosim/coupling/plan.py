"""The tables of a run: what the compiled loop executes, computed once from an Assembly.

A :class:`Plan` is plain data (numpy arrays): which FMI call reads or writes which
value references into which connection, the settle levels along the declared direct
feedthrough, the Gauss-Seidel order, the stencil weights of
:mod:`orchestrator.cosim.coupling.extrapolation` for every history length, and the recording
(which columns are read by which call, and which are a connection's settled value
already), and the tables of the adaptive steps' error estimate. The loop that
executes it is :mod:`orchestrator.cosim.loop.native` (C).

Groups are in order of first appearance, as every call sequence of the master.
"""

from __future__ import annotations

import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from functools import cached_property

import numpy as np

from orchestrator.cosim.coupling.energy import energy_contacts, vehicle_velocity_ports
from orchestrator.cosim.coupling.extrapolation import EXTRAPOLATION, INTERPOLATION, MAX_ORDER
from orchestrator.cosim.system import Assembly, ResolvedConnection

HISTORY = MAX_ORDER + 1
ROWS = HISTORY + 1
#: Passes of the settling sweep over an algebraic loop before giving up on exactness.
LOOP_PASSES = 50
#: A loop pass changing no source value by more than this (relative) ends the loop.
LOOP_TOLERANCE = 1e-14

JACOBI, GAUSS_SEIDEL, ITERATIVE = 0, 1, 2
REAL, INTEGER, BOOLEAN = 0, 1, 2
#: The loop's value types (enum VbiType of vbi_cosim.h) by FMI 2.0 type; Enumeration values are Integers.
VALUE_TYPES = {"Real": REAL, "Integer": INTEGER, "Enumeration": INTEGER, "Boolean": BOOLEAN,
               **{t: 3 + i for i, t in enumerate(("Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64",
                                                  "UInt64"))}}     # FMI 3.0: VBI_FLOAT32 .. VBI_UINT64
_INDEX = re.compile(r"\[\d+\]")


@dataclass(frozen=True)
class Group:
    """One FMI call on one FMU: value references and the connection (or column) of each."""

    fmu: int
    vrs: np.ndarray    # uint32
    index: np.ndarray  # int32
    #: connection groups with an Integer or Boolean reference: enum VbiType per reference (else None)
    types: np.ndarray | None = None

    @property
    def n(self) -> int:
        return int(self.vrs.size)


@dataclass(frozen=True)
class Level:
    sources: tuple[Group, ...]
    targets: tuple[Group, ...]
    reuse: tuple[bool, ...]  # per source group: take the value read right after a Gauss-Seidel step
    #: per source group: the record group (one of Plan.record_groups) read in the same call on a step
    #: that records, or None (:func:`settle_records`)
    records: tuple[Group | None, ...] = ()


@dataclass(frozen=True)
class Plan:
    """Everything the loop needs to know about a system and a scheme (see vbi_cosim.h)."""

    scheme: int
    n_fmus: int
    n_conn: int
    sources: tuple[Group, ...]
    targets: tuple[Group, ...]
    gradients: tuple[Group, ...]
    derivatives: tuple[Group, ...]
    levels: tuple[Level, ...]
    loop: bool
    order: np.ndarray        # int32 [n_fmus]
    feeds_later: np.ndarray  # int32 [n_fmus]
    value_weights: np.ndarray  # [HISTORY][ROWS][n_conn]
    slope_weights: np.ndarray
    end_weights: np.ndarray    # [HISTORY][HISTORY][n_conn]
    held: np.ndarray           # int32 [n_conn]: 1 = sample "start", the input is y_n
    skip_unchanged: bool
    n_columns: int
    record_groups: tuple[Group, ...]
    record_types: np.ndarray      # int32, per record group
    column_from_conn: np.ndarray  # int32 [n_columns], -1: read by a record group
    #: interface energy (orchestrator/cosim/coupling/energy.py): [n_contacts][3] fz, duz, dduz connections
    energy_conn: np.ndarray = field(default_factory=lambda: np.zeros((0, 3), dtype=np.int32))
    energy_names: tuple[str, ...] = ()
    #: adaptive steps (adaptive_tables), int32 per connection: extrapolation
    #: order, interpolated, carries a slope, Taylor partners [n_conn][2] (-1), scale family
    orders: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    interp: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    carries: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    taylor: np.ndarray = field(default_factory=lambda: np.zeros((0, 2), dtype=np.int32))
    scale_group: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))
    #: the vehicles' contact[k].duz_used (index = contact e) and contact[k].work_error (index n_energy + e)
    #: per FMU; per contact bit 0: duz_used read, bit 1: work_error read
    energy_reads: tuple[Group, ...] = ()
    energy_read: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=np.int32))

    @cached_property   # a plan is immutable and kept per process; each run's buffers ask for it
    def max_group(self) -> int:
        groups = [*self.sources, *self.targets, *self.gradients, *self.derivatives, *self.record_groups,
                  *self.energy_reads]
        groups += [g for lv in self.levels for g in (*lv.sources, *lv.targets)]
        sizes = [g.n for g in groups]
        sizes += [g.n + r.n for lv in self.levels for g, r in zip(lv.sources, lv.records) if r is not None]
        return max(sizes, default=0)


def _group(fmu: int, vrs: Sequence[int], index: Sequence[int], types: Sequence[int] | None = None) -> Group:
    typed = None if types is None or not any(types) else np.asarray(types, dtype=np.int32)
    return Group(fmu, np.asarray(vrs, dtype=np.uint32), np.asarray(index, dtype=np.int32), typed)


def group_by_fmu(indices: Sequence[int], fmu_of: Callable[[int], int], vr_of: Callable[[int], int],
                 type_of: Callable[[int], int] | None = None) -> list[Group]:
    """Group indices by FMU, FMUs in order of first appearance (with each reference's value type
    when ``type_of`` is given and one of them is not Real)."""
    found: dict[int, list[int]] = {}
    for j in indices:
        found.setdefault(fmu_of(j), []).append(j)
    return [_group(f, [vr_of(j) for j in js], js, None if type_of is None else [type_of(j) for j in js])
            for f, js in found.items()]


def _per_fmu(n_fmus: int, groups: list[Group]) -> tuple[Group, ...]:
    by = {g.fmu: g for g in groups}
    return tuple(by.get(i, _group(i, [], [])) for i in range(n_fmus))


def feedthrough_levels(conns: Sequence[ResolvedConnection]) -> tuple[list[list[int]], bool]:
    """Connections in settling order; the last group is an algebraic loop when the flag is set.

    A connection's source value depends on the connections into its FMU's inputs that
    the source declares (``ModelStructure``; none declared means all): its level is one
    more than theirs.
    """
    into: dict[int, dict[str, list[int]]] = {}   # instance -> input name -> connections into it
    for k, c in enumerate(conns):
        into.setdefault(c.target.instance, {}).setdefault(c.target.variable.name, []).append(k)
    depends: list[set[int]] = []
    for c in conns:
        inputs = into.get(c.source.instance, {})
        deps = c.source.variable.depends_on
        names = inputs if deps is None else [d for d in deps if d in inputs]
        depends.append({k for name in names for k in inputs[name]})
    level: dict[int, int] = {}
    remaining = set(range(len(conns)))
    depth = 0
    while remaining:
        done = set(level)
        ready = {j for j in remaining if depends[j] <= done}
        if not ready:
            break
        for j in ready:
            level[j] = depth
        remaining -= ready
        depth += 1
    groups = [[j for j in sorted(level) if level[j] == d] for d in range(depth)]
    if remaining:
        groups.append(sorted(remaining))
    return groups, bool(remaining)


def stencil_weights(conns: Sequence[ResolvedConnection], interpolate: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Value and slope weights over the stack, [HISTORY][ROWS][n_conn].

    A connection marked in ``interpolate`` (its source is already at t_{n+1}) weighs
    rows 0..2 with an INTERPOLATION stencil, the others rows 1..3 with an EXTRAPOLATION
    stencil; ``sample = start`` connections take row 1, y_n. Inputs that carry a slope
    get the stencil's value at t_n and its impulse-preserving slope, the others its mean.
    """
    nc = len(conns)
    wv = np.zeros((HISTORY, ROWS, nc))
    ws = np.zeros((HISTORY, ROWS, nc))
    for available in range(1, HISTORY + 1):
        for j, c in enumerate(conns):
            if c.sample == "start":
                wv[available - 1, 1, j] = 1.0
                continue
            interp = bool(interpolate[j])
            avail = min(available + (1 if interp else 0), HISTORY)
            table = INTERPOLATION if interp else EXTRAPOLATION
            st = table[max(0, min(int(c.order), avail - 1))]
            first = 0 if interp else 1
            rows = slice(first, first + len(st.nodes))
            if c.carries_slope and not (interp and st.order == 0):
                wv[available - 1, rows, j] = st.start
                ws[available - 1, rows, j] = st.slope
            else:
                wv[available - 1, rows, j] = st.mean
    return wv, ws


def end_weights(conns: Sequence[ResolvedConnection]) -> np.ndarray:
    """The extrapolation's end value P(1) over y_n, y_{n-1}, y_{n-2}: [HISTORY][HISTORY][n_conn]."""
    we = np.zeros((HISTORY, HISTORY, len(conns)))
    for available in range(1, HISTORY + 1):
        for j, c in enumerate(conns):
            st = EXTRAPOLATION[max(0, min(int(c.order), available - 1))]
            we[available - 1, :len(st.nodes), j] = st.end
    return we


def adaptive_tables(conns: Sequence[ResolvedConnection]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Per connection: extrapolation order, carries a slope, Taylor partners ([n][2], -1) and scale family.

    The adaptive steps' local error estimate (``loop/native/cosim_adaptive.c``) compares every
    connection's settled value with what its target predicted: the master's extrapolation
    end value (a connection it extrapolates) or, for a kinematic input the target extends
    itself (``sample = "start"``), the target's own Taylor polynomial
    ``uz + h duz + h^2/2 dduz`` (the surface polynomial of docs/interface.md; its partners
    found by name: ``P.uz`` with ``P.duz`` and ``P.dduz`` from the same source into the
    same target). It is relative to the largest magnitude so far of the connection's
    *family* (the same variable of every contact, ``contact[*].uz``: the first connection
    of the family indexes it), so a contact first loaded is measured against the contacts
    already on the deck.
    """
    orders = np.array([int(c.order) for c in conns], dtype=np.int32)
    carries = np.array([bool(c.carries_slope) for c in conns], dtype=np.int32)
    held = {(c.source.instance, c.target.instance, c.target.variable.name): j
            for j, c in enumerate(conns) if c.sample == "start"}
    taylor = np.full((len(conns), 2), -1, dtype=np.int32)
    for (src, dst, name), j in held.items():
        if name == "uz" or name.endswith(".uz"):
            stem = name[:-2]
            d1, d2 = held.get((src, dst, stem + "duz")), held.get((src, dst, stem + "dduz"))
            if d1 is not None:
                taylor[j] = (d1, -1 if d2 is None else d2)
    family: dict[tuple[int, int, str], int] = {}
    group = np.array([family.setdefault((c.source.instance, c.target.instance,
                                         _INDEX.sub("[]", c.source.variable.name)), j)
                      for j, c in enumerate(conns)], dtype=np.int32)
    return orders, carries, taylor, group


def _recording(assembly: Assembly, loop_conns: set[int]) -> tuple[tuple[Group, ...], np.ndarray, np.ndarray]:
    """Record groups by (FMU, type) and the columns that are a settled connection value.

    A Real output that is the source of a connection outside an algebraic loop was read
    by the settle sweep, and no input it depends on is set after that read (those are
    set at lower levels), so its recorded value is that connection's ``y``.
    """
    conns = assembly.connections
    settled = {}
    for j, c in enumerate(conns):
        if j not in loop_conns:
            settled.setdefault((c.source.instance, c.source.vr), j)
    from_conn = np.full(len(assembly.record), -1, dtype=np.int32)
    found: dict[tuple[int, int], tuple[list[int], list[int]]] = {}
    for col, (_, ep) in enumerate(assembly.record):
        j = settled.get((ep.instance, ep.vr)) if ep.variable.type == "Real" else None
        if j is not None:
            from_conn[col] = j
            continue
        vrs, cols = found.setdefault((ep.instance, VALUE_TYPES[ep.variable.type]), ([], []))
        vrs.append(ep.vr)
        cols.append(col)
    groups = tuple(_group(fmu, vrs, cols) for (fmu, _), (vrs, cols) in found.items())
    types = np.array([kind for (_, kind) in found], dtype=np.int32)
    return groups, types, from_conn


def settle_records(levels: Sequence[Level], loop: bool, record_groups: Sequence[Group],
                   record_types: np.ndarray) -> tuple[Level, ...]:
    """The levels with each Real record group read together with its FMU's last settle read (Level.records).

    On a step that records, the settle sweep's last read of an FMU's sources also reads the FMU's
    recorded Reals, one fmi2GetReal instead of two, when nothing sets an input of that FMU after
    it: the FMU is no target at that level (its targets are set after its sources are read) or
    any later one, the read is no algebraic loop's (swept again) and no Gauss-Seidel reuse (not
    read at all). The step's check, history and energy sums call no FMU but to read, so the values
    are those the row read after them.
    """
    records: list[list[Group | None]] = [[None] * len(lv.sources) for lv in levels]
    for r, kind in zip(record_groups, record_types):
        if kind != REAL or r.n == 0:
            continue
        last = max((k for k, lv in enumerate(levels) for g in lv.sources if g.fmu == r.fmu), default=None)
        if last is None or (loop and last == len(levels) - 1):
            continue
        if any(g.fmu == r.fmu for lv in levels[last:] for g in lv.targets):
            continue
        lv = levels[last]
        for i, g in enumerate(lv.sources):
            if g.fmu == r.fmu and g.types is None and not lv.reuse[i] and records[last][i] is None:
                records[last][i] = r
                break
    return tuple(Level(lv.sources, lv.targets, lv.reuse, tuple(rs)) for lv, rs in zip(levels, records))


def build_plan(assembly: Assembly, scheme: int, interpolate: np.ndarray) -> Plan:
    """The plan of ``assembly`` under ``scheme`` (JACOBI, GAUSS_SEIDEL or ITERATIVE).

    Parameters
    ----------
    interpolate : ndarray of bool, shape (n_conn,)
        Connections whose source has stepped to t_{n+1} when their target's inputs are
        set (Gauss-Seidel: the source is earlier in the order; iterative: all).
    """
    conns = assembly.connections
    n_fmus = len(assembly.infos)
    src = lambda j: conns[j].source.instance  # noqa: E731
    dst = lambda j: conns[j].target.instance  # noqa: E731
    kind = lambda j: VALUE_TYPES[conns[j].source.variable.type]  # noqa: E731
    everything = range(len(conns))
    with_gradient = [j for j in everything if conns[j].gradient is not None]
    gradients = group_by_fmu(with_gradient, dst, lambda j: conns[j].gradient.vr)  # type: ignore[union-attr]
    derivatives = group_by_fmu([j for j in everything if conns[j].derivative], dst, lambda j: conns[j].target.vr)
    order = np.asarray(assembly.order, dtype=np.int32)
    feeds_later = np.zeros(n_fmus, dtype=np.int32)
    if scheme == GAUSS_SEIDEL:
        for j in everything:
            if interpolate[j]:
                feeds_later[src(j)] = 1
    level_lists, loop = feedthrough_levels(conns)
    levels = []
    for k, js in enumerate(level_lists):
        sources = group_by_fmu(js, src, lambda j: conns[j].source.vr, kind)
        targets = group_by_fmu(js, dst, lambda j: conns[j].target.vr, kind)
        # right after its Gauss-Seidel step an FMU that feeds later ones had every source
        # read; first-level sources depend on no connected input, and nothing calls the
        # FMU before the settle sweep, so those values are still its outputs
        first = k == 0 and not (loop and k == len(level_lists) - 1)
        reuse = tuple(bool(first and scheme == GAUSS_SEIDEL and feeds_later[g.fmu]) for g in sources)
        levels.append(Level(tuple(sources), tuple(targets), reuse))
    wv, ws = stencil_weights(conns, interpolate)
    loop_conns = set(level_lists[-1]) if loop else set()
    record_groups, record_types, from_conn = _recording(assembly, loop_conns)
    levels = list(settle_records(levels, loop, record_groups, record_types))
    energy_conn, energy_names = energy_contacts(assembly)
    orders, carries, taylor, scale_group = adaptive_tables(conns)
    used = vehicle_velocity_ports(assembly, energy_conn)
    ne = energy_conn.shape[0]
    energy_read = np.zeros(ne, dtype=np.int32)
    by_fmu: dict[int, list[tuple[int, int]]] = {}
    for e, fmu, vr, vr_work in used:
        energy_read[e] = 1 | (2 if vr_work >= 0 else 0)
        by_fmu.setdefault(fmu, []).append((vr, e))
        if vr_work >= 0:
            by_fmu[fmu].append((vr_work, ne + e))
    energy_reads = _per_fmu(n_fmus, [_group(f, [v for v, _ in ve], [e for _, e in ve]) for f, ve in by_fmu.items()])
    return Plan(
        scheme=scheme, n_fmus=n_fmus, n_conn=len(conns),
        sources=_per_fmu(n_fmus, group_by_fmu(everything, src, lambda j: conns[j].source.vr, kind)),
        targets=_per_fmu(n_fmus, group_by_fmu(everything, dst, lambda j: conns[j].target.vr, kind)),
        gradients=_per_fmu(n_fmus, gradients), derivatives=_per_fmu(n_fmus, derivatives),
        levels=tuple(levels), loop=loop, order=order, feeds_later=feeds_later,
        value_weights=wv, slope_weights=ws, end_weights=end_weights(conns),
        held=np.array([c.sample == "start" for c in conns], dtype=np.int32),
        skip_unchanged=scheme != ITERATIVE, n_columns=len(assembly.record),
        record_groups=record_groups, record_types=record_types, column_from_conn=from_conn,
        energy_conn=energy_conn, energy_names=energy_names, orders=orders,
        interp=np.asarray(interpolate, dtype=np.int32), carries=carries, taylor=taylor, scale_group=scale_group,
        energy_reads=energy_reads, energy_read=energy_read,
    )
