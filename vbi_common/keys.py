"""Typed keys of one TOML table, every problem collected with its full key path.

The scenario, bridge and vehicle parsers read their tables through :class:`KeyTable`.
A reader returns the value, the default when the key is absent, or None after it
recorded a problem (so a check that combines two keys can skip a bad one). Every key
that no reader asked for and that was not declared ``allowed`` is reported by
:meth:`KeyTable.finish` as unknown::

    problems = ProblemCollector("scenario.toml")
    t = KeyTable(toml["vehicle"], problems, "vehicle")
    speed = t.number("speed", "m/s", nonnegative=True)             # required
    start = t.number("start", "m", 0.0)                             # default 0 m
    kind = t.choice("type", ("quarter_car", "hslm"), what="vehicle type")
    axles = t.numbers("tyre_stiffness", "N/m", 2, positive=True, each="axle")
    t.finish()                        # vehicle.colour: unknown key (value 'red'); allowed here: [...]
    problems.raise_if_any()           # one ScenarioError listing every problem

Messages name the key path, the value and what was expected, e.g. ``vehicle.speed:
must be >= 0 m/s, got -1.0`` or ``vehicle.mass: required key is missing (a number in kg)``.
"""

from __future__ import annotations

from collections.abc import Collection, Mapping, Sequence
from typing import Any

from vbi_common.errors import ProblemCollector, finite_number

__all__ = ["KeyTable", "REQUIRED"]


class _Required:
    def __repr__(self) -> str:
        return "REQUIRED"


#: The default of a reader whose key must be given.
REQUIRED: Any = _Required()


def _in(unit: str) -> str:
    return f" in {unit}" if unit else ""


def _shown(v: Any) -> str:
    """A value as a problem shows it: a table or an array of tables by its kind, not its content."""
    if isinstance(v, Mapping):
        return "a table"
    if isinstance(v, list) and v and all(isinstance(x, Mapping) for x in v):
        return "an array of tables"
    return repr(v)


class KeyTable:
    """Reads typed keys from one TOML table; every problem goes to ``problems``.

    Parameters
    ----------
    table : mapping
        The table as read from TOML; anything else is a problem (``expected a table``)
        and the table reads as empty.
    problems : ProblemCollector
        Receives every problem, keyed with the full key path.
    key : str
        Key path of the table, e.g. ``vehicle``, ``fmu[2]``, ``bridge.path[1]``; ``""``
        for the top of a file.
    allowed : collection of str, optional
        Keys known here besides those a reader asks for (read by hand, or only in some
        cases); :meth:`finish` reports every other key.

    Attributes
    ----------
    data : mapping
        The table itself (empty when it was not a table).
    """

    def __init__(self, table: Any, problems: ProblemCollector, key: str, allowed: Collection[str] = ()):
        self.problems, self.key = problems, key
        if not isinstance(table, Mapping):
            problems.add(key, f"expected a table, got {table!r}")
            table = {}
        self.data: Mapping[str, Any] = table
        self.known: set[str] = set(allowed)

    # -- access ----------------------------------------------------------------------------
    def key_of(self, name: str) -> str:
        """Full key path of ``name`` in this table."""
        return f"{self.key}.{name}" if self.key else name

    def has(self, name: str) -> bool:
        """Whether the table gives ``name``."""
        return name in self.data

    def allow(self, *names: str) -> None:
        """Declare ``names`` known keys without reading them (read by hand, or not judged)."""
        self.known.update(names)

    def problem(self, name: str, message: str) -> None:
        """Record a problem of key ``name`` of this table."""
        self.problems.add(self.key_of(name), message)

    def _absent(self, name: str, default: Any, what: str) -> Any:
        self.known.add(name)
        if default is REQUIRED:
            self.problem(name, f"required key is missing ({what})")
            return None
        return default

    # -- scalars ---------------------------------------------------------------------------
    def number(self, name: str, unit: str = "", default: Any = REQUIRED, *, positive: bool = False,
               nonnegative: bool = False, minimum: float | None = None) -> float | None:
        """A finite number in ``unit``: ``default`` when absent (a problem when REQUIRED),
        None after a problem. ``default=None`` makes the key optional."""
        if name not in self.data:
            return self._absent(name, default, f"a number{_in(unit)}")
        self.known.add(name)
        return self._check_number(self.key_of(name), self.data[name], unit, positive, nonnegative, minimum)

    def _check_number(self, key: str, v: Any, unit: str, positive: bool, nonnegative: bool,
                      minimum: float | None) -> float | None:
        space = f" {unit}" if unit else ""
        if not finite_number(v):
            self.problems.add(key, f"expected a finite number{_in(unit)}, got {_shown(v)}")
            return None
        v = float(v)
        if positive and not v > 0:
            self.problems.add(key, f"must be > 0{space}, got {v!r}")
        elif nonnegative and v < 0:
            self.problems.add(key, f"must be >= 0{space}, got {v!r}")
        elif minimum is not None and v < minimum:
            self.problems.add(key, f"must be >= {minimum}{space}, got {v!r}")
        else:
            return v
        return None

    def integer(self, name: str, default: Any = REQUIRED, *, minimum: int | None = None,
                maximum: int | None = None) -> int | None:
        """An integer (not a bool) in ``[minimum, maximum]``."""
        if name not in self.data:
            return self._absent(name, default, "an integer")
        self.known.add(name)
        v = self.data[name]
        if isinstance(v, bool) or not isinstance(v, int):
            bounds = (f" from {minimum} to {maximum}" if minimum is not None and maximum is not None else
                      f" >= {minimum}" if minimum is not None else f" <= {maximum}" if maximum is not None else "")
            self.problem(name, f"expected an integer{bounds}, got {_shown(v)}")
        elif minimum is not None and v < minimum:
            self.problem(name, f"must be >= {minimum}, got {v!r}")
        elif maximum is not None and v > maximum:
            self.problem(name, f"must be <= {maximum}, got {v!r}")
        else:
            return v
        return None

    def string(self, name: str, default: Any = REQUIRED) -> str | None:
        """A non-empty string."""
        if name not in self.data:
            return self._absent(name, default, "a string")
        self.known.add(name)
        v = self.data[name]
        if not isinstance(v, str) or not v:
            self.problem(name, f"expected a non-empty string, got {_shown(v)}")
            return None
        return v

    def choice(self, name: str, choices: Sequence[Any], default: Any = REQUIRED, *, what: str | None = None) -> Any:
        """One of ``choices``; the problem calls the value a ``what`` (default: the key's name)."""
        if name not in self.data:
            return self._absent(name, default, f"one of {list(choices)!r}")
        self.known.add(name)
        v = self.data[name]
        if isinstance(v, bool) or v not in choices:
            self.problem(name, f"unknown {what or name} {_shown(v)}; expected one of {list(choices)!r}")
            return None
        return v

    def boolean(self, name: str, default: Any = REQUIRED) -> bool | None:
        """``true`` or ``false``."""
        if name not in self.data:
            return self._absent(name, default, "true or false")
        self.known.add(name)
        v = self.data[name]
        if not isinstance(v, bool):
            self.problem(name, f"expected true or false, got {_shown(v)}")
            return None
        return v

    # -- lists -----------------------------------------------------------------------------
    def numbers(self, name: str, unit: str = "", length: int | None = None, *, scalar_ok: bool = True,
                default: Any = REQUIRED, positive: bool = False, nonnegative: bool = False,
                increasing: bool = False, each: str = "") -> tuple[float, ...] | None:
        """A list of numbers, or (``scalar_ok``) one number broadcast to ``length`` (1 if None).

        ``length`` None: any non-empty list. ``each`` names what a value stands for in
        the length problem (``expected 3 values (one per axle)``). A default is broadcast
        like a number. Elements are keyed ``name[1]``, ``name[2]``, ...
        """
        if name not in self.data:
            d = self._absent(name, default, f"a list of numbers{_in(unit)}")
            return None if d is None else tuple(float(d) for _ in range(length or 1))
        self.known.add(name)
        key, v = self.key_of(name), self.data[name]
        if not isinstance(v, (list, tuple)):
            if not scalar_ok:
                self.problem(name, f"expected a list of numbers{_in(unit)}, got {_shown(v)}")
                return None
            x = self._check_number(key, v, unit, positive, nonnegative, None)
            return None if x is None else tuple(x for _ in range(length or 1))
        if length is not None and len(v) != length:
            per = f" (one per {each})" if each else ""
            self.problem(name, f"expected {length} values{per}, got {len(v)}: {list(v)!r}")
            return None
        if not v:
            self.problem(name, f"expected a non-empty list of numbers{_in(unit)}")
            return None
        out = [self._check_number(f"{key}[{i + 1}]", x, unit, positive, nonnegative, None) for i, x in enumerate(v)]
        if any(x is None for x in out):
            return None
        if increasing and any(b <= a for a, b in zip(out, out[1:])):
            self.problem(name, f"must be strictly increasing, got {out!r}")
            return None
        return tuple(out)  # type: ignore[arg-type]

    def strings(self, name: str, default: Any = ()) -> tuple[str, ...] | None:
        """A list of strings (empty strings allowed)."""
        if name not in self.data:
            d = self._absent(name, default, "a list of strings")
            return None if d is None else tuple(d)
        self.known.add(name)
        v = self.data[name]
        if not isinstance(v, list) or not all(isinstance(x, str) for x in v):
            self.problem(name, f"expected a list of strings, got {_shown(v)}")
            return None
        return tuple(v)

    # -- nested tables ---------------------------------------------------------------------
    def subtable(self, name: str, allowed: Collection[str] = ()) -> KeyTable:
        """The table ``name`` (``[key.name]``); absent, it reads as empty."""
        self.known.add(name)
        return KeyTable(self.data.get(name, {}), self.problems, self.key_of(name), allowed)

    def tables(self, name: str, allowed: Collection[str] = ()) -> list[KeyTable]:
        """The array of tables ``name`` (``[[key.name]]``), keyed ``name[1]``, ``name[2]``, ...;
        absent, none."""
        self.known.add(name)
        v = self.data.get(name, [])
        if not isinstance(v, list):
            self.problem(name, f"expected an array of tables ([[{self.key_of(name)}]]), got {_shown(v)}")
            return []
        return [KeyTable(t, self.problems, f"{self.key_of(name)}[{i + 1}]", allowed) for i, t in enumerate(v)]

    # -- the end ---------------------------------------------------------------------------
    def finish(self, hints: Mapping[str, str] | None = None) -> None:
        """A problem for every key that no reader asked for and that is not ``allowed``.

        ``hints`` adds advice for particular unknown keys (a key of the other kind of file,
        a renamed key), appended to the problem.
        """
        for name in self.data:
            if name not in self.known:
                hint = (hints or {}).get(name, "")
                self.problem(name, f"unknown key (value {_shown(self.data[name])}); "
                                   f"allowed here: {sorted(self.known)}{hint}")
