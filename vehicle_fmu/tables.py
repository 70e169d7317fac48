"""Typed reading of TOML tables and CSV columns, every problem collected with its key path."""

from __future__ import annotations

import csv
import io
import math
from pathlib import Path
from typing import Any, Dict, List, Mapping, Sequence, Tuple

import numpy as np

from vbi_common.errors import ProblemCollector, finite_number

MISSING = object()


class Table:
    """Reads typed keys from one TOML table, recording problems; ``finish`` flags unknown keys.

    Parameters
    ----------
    table : mapping
        The table as read from TOML.
    problems : ProblemCollector
    key : str
        Key path of the table, e.g. ``vehicle`` or ``vehicle.irregularity[2]``.
    """

    def __init__(self, table: Mapping, problems: ProblemCollector, key: str):
        self.table, self.problems, self.key = table, problems, key
        self.used: set = set()

    def key_of(self, name: str) -> str:
        """Full key path of ``name`` in this table."""
        return f"{self.key}.{name}"

    def has(self, name: str) -> bool:
        """Whether the table gives ``name``."""
        return name in self.table

    def number(self, name: str, unit: str, default: Any = MISSING, minimum: float | None = None,
               positive: bool = False, nonnegative: bool = False) -> float | None:
        """A finite number in ``unit`` (default when absent; None and a problem when bad)."""
        self.used.add(name)
        if name not in self.table:
            if default is MISSING:
                self.problems.add(self.key_of(name), f"required key is missing (a number in {unit})")
                return None
            return default
        return self._check_number(self.key_of(name), self.table[name], unit, minimum, positive, nonnegative)

    def _check_number(self, key, v, unit, minimum=None, positive=False, nonnegative=False):
        if not finite_number(v):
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
                default: Any = MISSING, positive: bool = False, nonnegative: bool = False,
                increasing: bool = False) -> Tuple[float, ...] | None:
        """A number (broadcast to ``length``) or a list of numbers."""
        self.used.add(name)
        if name not in self.table:
            if default is MISSING:
                self.problems.add(self.key_of(name), f"required key is missing (a list of numbers in {unit})")
                return None
            return tuple(float(default) for _ in range(length or 1))
        v = self.table[name]
        if not isinstance(v, (list, tuple)):
            if not scalar_ok:
                self.problems.add(self.key_of(name), f"expected a list of numbers in {unit}, got {v!r}")
                return None
            x = self._check_number(self.key_of(name), v, unit, None, positive, nonnegative)
            return None if x is None else tuple(x for _ in range(length or 1))
        if length is not None and len(v) != length:
            self.problems.add(self.key_of(name), f"expected {length} values (one per axle), got {len(v)}: {list(v)!r}")
            return None
        if not v:
            self.problems.add(self.key_of(name), f"expected a non-empty list of numbers in {unit}")
            return None
        out = [self._check_number(f"{self.key_of(name)}[{i + 1}]", x, unit, None, positive, nonnegative)
               for i, x in enumerate(v)]
        if any(x is None for x in out):
            return None
        if increasing and any(b <= a for a, b in zip(out, out[1:])):
            self.problems.add(self.key_of(name), f"must be strictly increasing, got {out!r}")
            return None
        return tuple(out)

    def integer(self, name: str, default: Any = MISSING, minimum: int | None = None,
                maximum: int | None = None) -> int | None:
        """An integer (not a bool), at least ``minimum`` and at most ``maximum``."""
        self.used.add(name)
        if name not in self.table:
            if default is MISSING:
                self.problems.add(self.key_of(name), "required key is missing (an integer)")
                return None
            return default
        v = self.table[name]
        if isinstance(v, bool) or not isinstance(v, int):
            self.problems.add(self.key_of(name), f"expected an integer, got {v!r}")
            return None
        if minimum is not None and v < minimum:
            self.problems.add(self.key_of(name), f"must be >= {minimum}, got {v!r}")
            return None
        if maximum is not None and v > maximum:
            self.problems.add(self.key_of(name), f"must be <= {maximum}, got {v!r}")
            return None
        return v

    def choice(self, name: str, choices: Sequence, default: Any = MISSING, what: str = "value") -> Any:
        """One of ``choices``; the problem names the value and lists the choices."""
        self.used.add(name)
        if name not in self.table:
            if default is MISSING:
                self.problems.add(self.key_of(name), f"required key is missing (one of {list(choices)!r})")
                return None
            return default
        v = self.table[name]
        if v not in choices or isinstance(v, bool):
            self.problems.add(self.key_of(name), f"unknown {what} {v!r}; expected one of {list(choices)!r}")
            return None
        return v

    def boolean(self, name: str, default: Any = MISSING) -> bool | None:
        """``true`` or ``false``."""
        self.used.add(name)
        if name not in self.table:
            if default is MISSING:
                self.problems.add(self.key_of(name), "required key is missing (true or false)")
                return None
            return default
        v = self.table[name]
        if not isinstance(v, bool):
            self.problems.add(self.key_of(name), f"expected true or false, got {v!r}")
            return None
        return v

    def string(self, name: str, default: Any = MISSING) -> str | None:
        """A non-empty string."""
        self.used.add(name)
        if name not in self.table:
            if default is MISSING:
                self.problems.add(self.key_of(name), "required key is missing (a string)")
                return None
            return default
        v = self.table[name]
        if not isinstance(v, str) or not v:
            self.problems.add(self.key_of(name), f"expected a non-empty string, got {v!r}")
            return None
        return v

    def finish(self, allowed_extra: Sequence[str] = ()) -> None:
        """A problem for every key that no reader asked for (unknown keys)."""
        for name in self.table:
            if name not in self.used and name not in allowed_extra:
                self.problems.add(self.key_of(name), f"unknown key (value {self.table[name]!r}); "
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


