"""Numeric columns of a CSV file by header name (axle lists, measured profiles), every
problem collected with the key path of the key that named the file."""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from vbi_common.errors import ProblemCollector


def read_csv_columns(path: Path, columns: Sequence[str], problems: ProblemCollector, key: str
                     ) -> dict[str, np.ndarray] | None:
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
    data: dict[str, list[float]] = {c: [] for c in columns}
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
