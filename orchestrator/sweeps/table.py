"""The sweep table (one row per run: variant values, peaks, static sag, DAF) and its peaks.

    DIR/sweep.csv           one row per run (and sweep.parquet with pyarrow), when all are done
"""

from __future__ import annotations

import csv
import io
import itertools
import math
import os
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from orchestrator.sweeps.plan import SweepPlan, parse_variant
from orchestrator.sweeps.records import write_atomic
from vbi_common.errors import ScenarioError

TABLE_CSV = "sweep.csv"
TABLE_PARQUET = "sweep.parquet"
#: Per monitor, the figures of a run's summary that go into the table.
FIGURES = ("az_absmax", "uz_min", "uz_max", "uz_absmax", "My_absmax")
# -- the table ------------------------------------------------------------------------
def static_deflections_by_variant(plan: SweepPlan) -> dict[tuple, dict[str, float]]:
    """Structural values -> monitor -> static sag (m), for the DAF (:mod:`orchestrator.references.static`).

    A variant whose static deflection cannot be computed gets none (its DAF stays
    empty) and a warning: the sweep's runs are not lost over it.
    """
    import sys

    from orchestrator.references.static import static_deflections

    structural = [v for v in plan.variations if v.key in plan.structural]
    out: dict[tuple, dict[str, float]] = {}
    for combo in itertools.product(*(v.values for v in structural)):
        scenario = parse_variant(plan.source, dict(zip(plan.structural, combo)), "structural variant")
        try:
            out[combo] = static_deflections(scenario)
        except (ScenarioError, ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
            print(f"warning: no static deflection (DAF) for {dict(zip(plan.structural, combo))}: {exc}",
                  file=sys.stderr)
            out[combo] = {}
    return out


def table_rows(plan: SweepPlan, records: Sequence[dict],
               static: Mapping[tuple, Mapping[str, float]] | None = None) -> list[dict[str, Any]]:
    """One row per run, in run order: ``run``, the varied values, the figures.

    Per monitor ``monitor.NAME.az_absmax`` (m/s^2), ``uz_min``, ``uz_max``,
    ``uz_absmax`` (m), ``My_absmax`` (N m) where recorded, and with ``static``
    (structural values -> monitor -> static sag) ``uz_static`` (m) and
    ``DAF = uz_min / uz_static``; ``deck.az_absmax``, ``deck.uz_absmax`` and
    ``deck.DAF`` are the largest over the monitors. No wall times: the table is the
    same whichever executor ran it.
    """
    monitors: list[str] = []
    for r in records:
        for m in r["monitors"]:
            if m not in monitors:
                monitors.append(m)
    rows = []
    for r in records:
        row: dict[str, Any] = {"run": r["index"]}
        row.update({v.key: r["values"][v.key] for v in plan.variations})
        row["completed"] = r["completed"]
        row["steps"] = r["steps"]
        az, uz, dafs = [], [], []
        for m in monitors:
            entry = r["monitors"].get(m, {})
            for q in FIGURES:
                if any(rr["monitors"].get(m, {}).get(q) is not None for rr in records):
                    row[f"monitor.{m}.{q}"] = entry.get(q)
            if static is not None:
                u_static = static.get(tuple(r["values"][k] for k in plan.structural), {}).get(m)
                daf = (entry["uz_min"] / u_static if u_static and entry.get("uz_min") is not None else None)
                row[f"monitor.{m}.uz_static"] = u_static
                row[f"monitor.{m}.DAF"] = daf
                if daf is not None:
                    dafs.append(daf)
            if entry.get("az_absmax") is not None:
                az.append(entry["az_absmax"])
            if entry.get("uz_absmax") is not None:
                uz.append(entry["uz_absmax"])
        row["deck.az_absmax"] = max(az) if az else None
        row["deck.uz_absmax"] = max(uz) if uz else None
        if static is not None:
            row["deck.DAF"] = max(dafs) if dafs else None
        row["error"] = r["error"] or ""
        rows.append(row)
    return rows


def write_table(rows: Sequence[dict[str, Any]], out: Path) -> Path:
    """``sweep.csv`` (floats in full precision) and, with pyarrow, ``sweep.parquet``."""
    columns = list(rows[0]) if rows else ["run"]
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for row in rows:
        w.writerow(["" if row.get(c) is None else repr(row[c]) if isinstance(row[c], float) else row[c]
                    for c in columns])
    path = out / TABLE_CSV
    write_atomic(path, buf.getvalue())
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return path
    data = {c: [row.get(c) for row in rows] for c in columns}
    for c, vals in data.items():
        kinds = {type(v) for v in vals if v is not None}
        if kinds == {int, float}:       # a column of ints and floats is a float column
            data[c] = [None if v is None else float(v) for v in vals]
        elif len(kinds) > 1:            # e.g. --vary KEY=A1,5: a column of text
            data[c] = [None if v is None else str(v) for v in vals]
    fd, tmp = tempfile.mkstemp(dir=out, prefix=f".{TABLE_PARQUET}.", suffix=".tmp")
    os.close(fd)
    pq.write_table(pa.Table.from_pydict(data), tmp)
    os.replace(tmp, out / TABLE_PARQUET)
    return path


def read_table(path: str | Path) -> list[dict[str, str]]:
    """The rows of a ``sweep.csv`` as strings (for tests and scripts)."""
    with open(path, newline="", encoding="utf-8") as f:
        return list(csv.DictReader(f))


# -- peaks ----------------------------------------------------------------------------
def curve_peaks(plan: SweepPlan, rows: Sequence[dict[str, Any]], quantity: str = "deck.az_absmax") -> list[dict]:
    """Per curve (the values of every varied key but speed and seed), the speed of the largest ``quantity``.

    ``speed_refined`` is the vertex of the parabola through the largest grid value and
    its two neighbours (the grid speed when the largest is at an end). Seeds: the
    largest over all seeds at each speed.
    """
    speed = next((v.key for v in plan.variations if v.is_speed), None)
    if speed is None:
        return []
    group_keys = [v.key for v in plan.variations if not v.is_speed and not v.is_seed]
    curves: dict[tuple, dict[float, float]] = {}
    for row in rows:
        if row.get(quantity) is None:
            continue
        g = tuple(row[k] for k in group_keys)
        s = float(row[speed])
        cur = curves.setdefault(g, {})
        cur[s] = max(cur.get(s, -math.inf), float(row[quantity]))
    peaks = []
    for g, cur in curves.items():
        xs = sorted(cur)
        k = max(range(len(xs)), key=lambda j: cur[xs[j]])
        refined = xs[k]
        if 0 < k < len(xs) - 1:
            refined = _parabola_vertex(xs[k - 1:k + 2], [cur[x] for x in xs[k - 1:k + 2]])
        peaks.append({"curve": dict(zip(group_keys, g)), "quantity": quantity, "speed": xs[k],
                      "speed_refined": refined, "value": cur[xs[k]]})
    return peaks


def _parabola_vertex(x: Sequence[float], y: Sequence[float]) -> float:
    (x0, x1, x2), (y0, y1, y2) = x, y
    d = (x0 - x1) * (x0 - x2) * (x1 - x2)
    a = (x2 * (y1 - y0) + x1 * (y0 - y2) + x0 * (y2 - y1)) / d
    b = (x2 * x2 * (y0 - y1) + x1 * x1 * (y2 - y0) + x0 * x0 * (y1 - y2)) / d
    if a >= 0:
        return x1
    return min(max(-b / (2 * a), x0), x2)
