"""Typed access to one TOML table, every problem collected with its key path."""

from __future__ import annotations

from typing import Any, Mapping

from vbi_common.errors import ProblemCollector, finite_number


class Table:
    """Typed access to one TOML table; every problem goes to the collector."""

    def __init__(self, table: Any, problems: ProblemCollector, key: str, allowed: set[str]):
        self.problems = problems
        self.key = key
        if not isinstance(table, Mapping):
            problems.add(key, f"expected a table, got {table!r}")
            table = {}
        self.table = table
        for k in sorted(set(table) - allowed):
            problems.add(self._k(k), f"unknown key; allowed here: {sorted(allowed)}")

    def _k(self, name: str) -> str:
        return f"{self.key}.{name}" if self.key else name

    def number(self, name: str, default: float, *, positive: bool = False, nonnegative: bool = False,
               unit: str = "") -> float:
        """A number with a default (returned when the key is absent or wrong)."""
        v = self.optional_number(name, positive=positive, nonnegative=nonnegative, unit=unit)
        return default if v is None else v

    def optional_number(self, name: str, *, positive: bool = False, nonnegative: bool = False,
                        required: bool = False, unit: str = "") -> float | None:
        """A number, or None when absent (a problem when ``required``) or wrong."""
        default = None
        if name not in self.table:
            if required:
                self.problems.add(self._k(name), f"required key missing ({unit or 'a number'})")
            return default
        v = self.table[name]
        if not finite_number(v):
            self.problems.add(self._k(name), f"expected a number{f' in {unit}' if unit else ''}, got {v!r}")
            return default
        if positive and not v > 0:
            self.problems.add(self._k(name), f"must be > 0{f' {unit}' if unit else ''}, got {v!r}")
            return default
        if nonnegative and v < 0:
            self.problems.add(self._k(name), f"must be >= 0{f' {unit}' if unit else ''}, got {v!r}")
            return default
        return float(v)

    def integer(self, name: str, default: int, lo: int, hi: int | None = None) -> int:
        if name not in self.table:
            return default
        v = self.table[name]
        if isinstance(v, bool) or not isinstance(v, int) or v < lo or (hi is not None and v > hi):
            rng = f"{lo}..{hi}" if hi is not None else f">= {lo}"
            self.problems.add(self._k(name), f"expected an integer {rng}, got {v!r}")
            return default
        return v

    def string(self, name: str, default: str, choices: tuple[str, ...] | None = None) -> str:
        """A string with a default (returned when the key is absent or wrong)."""
        v = self.optional_string(name, choices)
        return default if v is None else v

    def optional_string(self, name: str, choices: tuple[str, ...] | None = None,
                        required: bool = False) -> str | None:
        """A string, or None when absent (a problem when ``required``) or wrong."""
        default = None
        if name not in self.table:
            if required:
                self.problems.add(self._k(name), "required key missing (a string)")
            return default
        v = self.table[name]
        if not isinstance(v, str):
            self.problems.add(self._k(name), f"expected a string, got {v!r}")
            return default
        if choices is not None and v not in choices:
            self.problems.add(self._k(name), f"expected one of {list(choices)}, got {v!r}")
            return default
        return v

    def boolean(self, name: str, default: bool) -> bool:
        v = self.table.get(name, default)
        if not isinstance(v, bool):
            self.problems.add(self._k(name), f"expected true or false, got {v!r}")
            return default
        return v

    def strings(self, name: str) -> tuple[str, ...]:
        v = self.table.get(name, [])
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            self.problems.add(self._k(name), f"expected a list of strings, got {v!r}")
            return ()
        return tuple(v)

    def tables(self, name: str) -> list[Any]:
        v = self.table.get(name, [])
        if not isinstance(v, list):
            self.problems.add(self._k(name), f"expected an array of tables ([[{name}]]), got {v!r}")
            return []
        return v
