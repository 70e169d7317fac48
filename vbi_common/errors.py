"""The two error types users see.

``ScenarioError`` is raised before anything runs: it lists every problem found in an
input (file, key path, value, what was expected). ``SimulationError`` is raised during
a run: it names the simulation time, the FMU instance and the variable.
"""

from __future__ import annotations

import math
import sys
from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any


@dataclass(frozen=True)
class Problem:
    """One problem in an input.

    Parameters
    ----------
    key : str
        Key path inside the input, e.g. ``bridge.EI[1]`` or ``contact[2].Fz``.
    message : str
        What is wrong and what was expected, including the offending value.
    """

    key: str
    message: str

    def __str__(self) -> str:
        message = _elide(self.message)
        return f"{self.key}: {message}" if self.key else message


#: A problem's message longer than this (a very long list echoed as the value) is shown cut in the middle.
MAX_MESSAGE = 1000


def _elide(message: str) -> str:
    if len(message) <= MAX_MESSAGE:
        return message
    head, tail = message[:600], message[-300:]
    return f"{head} ... [{len(message) - 900} characters] ... {tail}"


class ScenarioError(ValueError):
    """Bad input, found before anything runs.

    Parameters
    ----------
    problems : sequence of Problem or str
        Every problem found; a plain string is taken as a problem without a key.
    source : str or Path, optional
        The file the input came from.
    """

    def __init__(self, problems: Sequence[Problem | str] | Problem | str, source: str | Path | None = None):
        if isinstance(problems, (Problem, str)):
            problems = [problems]
        self.problems: list[Problem] = [p if isinstance(p, Problem) else Problem("", p) for p in problems]
        self.source = str(source) if source is not None else None
        super().__init__(self._format())

    def _format(self) -> str:
        head = f"{self.source}: " if self.source else ""
        if len(self.problems) == 1:
            return head + str(self.problems[0])
        lines = [f"{head}{len(self.problems)} problems:"] + [f"  - {p}" for p in self.problems]
        return "\n".join(lines)

    def with_source(self, source: str | Path) -> ScenarioError:
        """Return the same error attributed to ``source`` (if it has none yet)."""
        if self.source is not None:
            return self
        return ScenarioError(self.problems, source)


class ProblemCollector:
    """Collect problems while validating, then raise them all at once."""

    def __init__(self, source: str | Path | None = None):
        self.source = source
        self.problems: list[Problem] = []

    def add(self, key: str, message: str) -> None:
        self.problems.append(Problem(key, message))

    def extend(self, problems: Iterable[Problem]) -> None:
        self.problems.extend(problems)

    def __bool__(self) -> bool:
        return bool(self.problems)

    def raise_if_any(self) -> None:
        if self.problems:
            raise ScenarioError(self.problems, self.source)


class SimulationError(RuntimeError):
    """A run that failed: when, where and why.

    Parameters
    ----------
    message : str
        What happened.
    time : float, optional
        Simulation time in s at which it happened.
    fmu : str, optional
        Instance name of the FMU involved.
    variable : str, optional
        Variable involved, if any.
    function : str, optional
        FMI function that failed, if any.
    """

    def __init__(self, message: str, *, time: float | None = None, fmu: str | None = None,
                 variable: str | None = None, function: str | None = None):
        self.message = message
        self.time = time
        self.fmu = fmu
        self.variable = variable
        self.function = function
        self.results_path: str | None = None  # set by the orchestrator when partial results were written
        super().__init__(self._format())

    def _format(self) -> str:
        where = []
        if self.time is not None:
            where.append(f"t = {self.time:.6g} s")
        if self.fmu:
            where.append(f"FMU '{self.fmu}'")
        if self.function:
            where.append(f"in {self.function}")
        if self.variable:
            where.append(f"variable '{self.variable}'")
        return (", ".join(where) + ": " if where else "") + self.message


def finite_number(v: Any) -> bool:
    """Whether ``v`` is a finite number a double can hold: not a bool, not nan or inf, and not an
    integer beyond 1.8e308 (TOML integers arrive as Python ints of any size; ``float()`` of
    those raises)."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return False
    return abs(v) <= sys.float_info.max if isinstance(v, int) else math.isfinite(v)
