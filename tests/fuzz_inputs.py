"""The engine of the seeded input fuzz tests (tests/test_fuzz_*.py): mutations, a CLI harness, checks.

Every case writes one mutated input file, calls the ``vbi`` CLI in-process
(``orchestrator.cli.main.main(argv)``) under a time limit and checks the promise of
``vbi --help``: exit 0 (and finite results), 1 (the run's own message) or 2 (a message
naming the file and the key); never a traceback, an ``internal error``, another exit
code or a hang.

Environment:

* ``VBI_FUZZ_SEED``: the seed (default :data:`DEFAULT_SEED`; CI uses the default, so a
  failure reproduces);
* ``VBI_FUZZ_SCALE``: multiply the number of cases (e.g. 20 for a longer local run);
* ``VBI_FUZZ_STATS``: a folder; each fuzz test writes its case count and the distinct
  messages (numbers stripped) there as JSON (``scripts/fuzz_stats.py`` sums them up);
* ``VBI_FUZZ_VERBOSE=1`` (or ``pytest -s`` without xdist): print the counts and messages.
"""

from __future__ import annotations

import ast
import contextlib
import copy
import csv
import datetime
import io
import json
import math
import os
import random
import re
import signal
import time
import tomllib
import traceback
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_SEED = 20240611


def seed() -> int:
    return int(os.environ.get("VBI_FUZZ_SEED", DEFAULT_SEED))


def scaled(n: int) -> int:
    return max(1, int(round(n * float(os.environ.get("VBI_FUZZ_SCALE", "1")))))


#: Time limit per case, s, by command (a case over it is a hang).
TIME_LIMIT = {"validate": 10.0, "modes": 20.0, "inspect": 10.0, "build": 30.0, "run": 30.0, "export-ssp": 30.0,
              "sweep": 45.0}


# -- tiny scenarios, cheap to build and run ----------------------------------------------

TINY_BEAM = """\
name = "fuzz: sprung mass over a 10 m beam"

[bridge]
type = "beam"
spans = [10.0]
EI = 2.0e9
mass_per_length = 5000.0
elements_per_span = 4
modes = 2
damping_ratio = 0.01

[[bridge.monitor]]
name = "mid"
s = 5.0

[vehicle]
type = "sprung_mass"
speed = 25.0
start = 0.0
mass = 5000.0
stiffness = 1.0e6
damping = 1.0e3

[coupling]
step = 1e-3
scheme = "gauss-seidel"
extrapolation = 1

[run]
stop_time = 0.02
output_interval = 1e-3

[outputs]
variables = ["monitor.mid.uz", "monitor.mid.az", "contact[1].Fz", "contact[1].uz"]

[sweep]
acceleration_limit = 3.5

[sweep.vary]
"vehicle.speed" = "90:100:10kmh"
"""

TINY_ROUGH = """\
name = "fuzz: quarter car on a rough road"

[bridge]
type = "beam"
spans = [8.0, 8.0]
EI = 2.0e9
mass_per_length = 5000.0
elements_per_span = 3
modes = 2
damping_ratio = 0.02

[[bridge.monitor]]
name = "mid"
s = 4.0

[vehicle]
type = "quarter_car"
speed = 20.0
start = 0.0
body_mass = 3000.0
wheel_mass = 400.0
suspension_stiffness = 3.0e5
suspension_damping = 1.0e4
tyre_stiffness = 1.6e6
tyre_damping = 500.0
irregularity = { type = "iso8608", class = "B", seed = 7, min_frequency = 0.05, max_frequency = 2.0, harmonics = 20 }

[coupling]
step = 1e-3
scheme = "jacobi"
extrapolation = 1

[run]
stop_time = 0.02
"""

TINY_ADAPTIVE = """\
name = "fuzz: adaptive steps"

[bridge]
type = "beam"
spans = [10.0]
EI = 2.0e9
mass_per_length = 5000.0
elements_per_span = 4
modes = 2
damping_ratio = 0.01

[[bridge.monitor]]
name = "mid"
s = 5.0

[vehicle]
type = "moving_force"
speed = 25.0
force = -1.0e5

[coupling]
step = "auto"
step_tolerance = 1e-3
min_step = 1e-4
max_step = 2e-3

[run]
stop_time = 0.02
output_interval = 2e-3
"""

TINY = {"tiny_beam": TINY_BEAM, "tiny_rough": TINY_ROUGH, "tiny_adaptive": TINY_ADAPTIVE}


# -- the corpus --------------------------------------------------------------------------

def scenario_corpus() -> list[tuple[str, str]]:
    """(name, TOML text) of the real scenario files, the tiny ones and those written in the tests."""
    out = [(p.stem, p.read_text(encoding="utf-8")) for p in sorted((ROOT / "scenarios").glob("*.toml"))]
    out += list(TINY.items())
    out += harvested_from_tests()
    return out


def harvested_from_tests() -> list[tuple[str, str]]:
    """Every string constant in tests/**/*.py that is a domain scenario or a system file in TOML."""
    found = []
    for f in sorted((ROOT / "tests").rglob("*.py")):
        if f.name.startswith("test_fuzz") or f.name == "fuzz_inputs.py":
            continue
        try:
            tree = ast.parse(f.read_text(encoding="utf-8"))
        except (SyntaxError, UnicodeDecodeError, OSError):
            continue
        for node in ast.walk(tree):
            if not (isinstance(node, ast.Constant) and isinstance(node.value, str) and "\n" in node.value
                    and "[" in node.value):
                continue
            try:
                table = tomllib.loads(node.value)
            except tomllib.TOMLDecodeError:
                continue
            if {"bridge", "vehicle", "fmu"} & set(table):
                found.append((f"{f.relative_to(ROOT)}:{node.lineno}", node.value))
    return found


# -- TOML out ----------------------------------------------------------------------------

_BARE = re.compile(r"^[A-Za-z0-9_-]+$")


def _key(k: str) -> str:
    return k if _BARE.match(k) else json.dumps(k)


def _scalar(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if math.isnan(v):
            return "nan"
        if math.isinf(v):
            return "inf" if v > 0 else "-inf"
        return repr(v)
    if isinstance(v, str):
        return json.dumps(v)
    if isinstance(v, (datetime.datetime, datetime.date, datetime.time)):
        return v.isoformat()
    if isinstance(v, list):
        return "[" + ", ".join(_scalar(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{ " + ", ".join(f"{_key(k)} = {_scalar(x)}" for k, x in v.items()) + " }" if v else "{}"
    raise TypeError(type(v))


def _is_aot(v: Any) -> bool:
    return isinstance(v, list) and bool(v) and all(isinstance(x, dict) for x in v)


def dumps(table: dict) -> str:
    """TOML text of a table (nan and inf as TOML writes them)."""
    lines: list[str] = []
    _emit(lines, [], table, header=None)
    return "\n".join(lines) + "\n"


def _emit(lines: list[str], path: list[str], table: dict, header: str | None) -> None:
    if header is not None:
        lines.append("")
        lines.append(header)
    for k, v in table.items():
        if not isinstance(v, dict) and not _is_aot(v):
            lines.append(f"{_key(k)} = {_scalar(v)}")
    for k, v in table.items():
        sub = path + [_key(k)]
        if isinstance(v, dict):
            _emit(lines, sub, v, "[" + ".".join(sub) + "]")
        elif _is_aot(v):
            for item in v:
                _emit(lines, sub, item, "[[" + ".".join(sub) + "]]")


# -- mutations ---------------------------------------------------------------------------

def key_text(path: Sequence[Any]) -> str:
    """``bridge.monitor[1].s``: the key path as the product names it (1-based indices)."""
    out = ""
    for seg in path:
        if isinstance(seg, int):
            out += f"[{seg + 1}]"
        else:
            out += ("." if out else "") + str(seg)
    return out


def all_paths(node: Any, prefix: tuple = ()) -> list[tuple]:
    """Every path below ``node`` (tables, arrays, their items and values)."""
    out = []
    if isinstance(node, dict):
        for k, v in node.items():
            p = prefix + (k,)
            out.append(p)
            out += all_paths(v, p)
    elif isinstance(node, list):
        for i, v in enumerate(node[:8]):
            p = prefix + (i,)
            out.append(p)
            out += all_paths(v, p)
    return out


def get(node: Any, path: Sequence[Any]) -> Any:
    for seg in path:
        node = node[seg]
    return node


def put(node: Any, path: Sequence[Any], value: Any) -> None:
    get(node, path[:-1])[path[-1]] = value


def delete(node: Any, path: Sequence[Any]) -> None:
    parent = get(node, path[:-1])
    del parent[path[-1]]


UNIT_STRINGS = ["300kmh", "3 furlongs", "", "1e400 m", "25 m/s", " ", "nan", "inf", "-0", "1,5", "0x10", "∞",
                "12.5 m", "1e-400"]
HUGE = [1e308, -1e308, 10 ** 30, 2 ** 63 - 1, -(2 ** 63), 1.7976931348623157e308, 10 ** 400, -(10 ** 400)]
TINY_VALUES = [1e-308, 5e-324, -5e-324, 1e-300]
NONFINITE = [math.nan, math.inf, -math.inf]
TYPES: list[Any] = ["a string", True, False, [], [1.0, 2.0], {}, {"x": 1}, datetime.date(1979, 5, 27),
                    datetime.datetime(1979, 5, 27, 7, 32), [[1, 2], [3]], ["a", 1, True]]
UNKNOWN = ["unknown_key", "colour", "Speed", "spans2", "stifness", "élément", "type ", "__class__", ""]


@dataclass
class Mutation:
    kind: str
    key: str           # the key path the mutation touched ("" for whole-file mutations)
    detail: str = ""
    more: list = field(default_factory=list)   # further mutations of the same file
    nonfinite: bool = False                    # the written file holds a nan or inf number


    @property
    def keys(self) -> list[str]:
        return [m.key for m in [self, *self.more] if m.key]

    def __str__(self) -> str:
        own = f"{self.kind} {self.key or '(file)'} {self.detail}".strip()
        return "; ".join([own] + [str(m) for m in self.more])


def _number_like(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def new_value(rng: random.Random, old: Any, cheap: bool) -> tuple[Any, str]:
    """A replacement value for ``old``; ``cheap``: no huge numbers (the case is going to run)."""
    classes = ["zero", "negative", "nonfinite", "type", "unit", "tiny"]
    if not cheap:
        classes += ["huge", "huge", "long_list"]
    if _number_like(old):
        classes += ["scaled", "negative", "zero", "nonfinite"] + ["scaled"] * (4 if cheap else 0)
    c = rng.choice(classes)
    if c == "zero":
        v = rng.choice([0, 0.0, -0.0])
    elif c == "negative":
        v = -abs(old) if _number_like(old) and old != 0 else rng.choice([-1, -1.0, -1e-3])
    elif c == "nonfinite":
        v = rng.choice(NONFINITE)
    elif c == "type":
        v = copy.deepcopy(rng.choice(TYPES))
    elif c == "unit":
        v = rng.choice(UNIT_STRINGS)
    elif c == "tiny":
        v = rng.choice(TINY_VALUES)
    elif c == "huge":
        v = rng.choice(HUGE)
    elif c == "scaled":
        factor = rng.choice([1e6, 1e-6, 1e12, 1e-12, -1, 1.5] if not cheap else [1e3, 1e-3, 1e6, 1e-6, -1, 0.5, 2])
        if isinstance(old, int):     # integer arithmetic: an int may be beyond a double already
            v = _scale_int(old, factor)
        else:
            v = old * factor
    else:  # long_list
        n = rng.choice([300, 2000])
        base = old if _number_like(old) else 1.0
        v = [base] * n if rng.random() < 0.7 else list(range(n))
    return v, f"{c} -> {_short(v)}"


def _scale_int(old: int, factor: float) -> int:
    """``old * factor`` in integers (``old`` may be beyond the range of a double)."""
    if abs(factor) >= 1:
        return (old * int(round(factor * 2))) // 2
    return old // int(round(1 / factor))


def _short(v: Any) -> str:
    s = repr(v)
    return s if len(s) <= 40 else s[:37] + "..."


def mutate_table(rng: random.Random, table: dict, cheap: bool = False,
                 protect: Callable[[tuple], bool] = lambda p: False) -> Mutation:
    """Mutate ``table`` in place once; returns what was done."""
    paths = [p for p in all_paths(table) if not protect(p)]
    kinds = ["delete", "value", "value", "value", "value", "unknown", "empty_table", "long_list", "dup_table"]
    if cheap:   # the case runs: mostly other numbers in the physics
        kinds = ["delete", "value", "value", "value", "value", "value", "value", "value", "unknown", "empty_table"]
    kind = rng.choice(kinds)
    if not paths:
        kind = "unknown"
    if kind == "delete":
        p = rng.choice(paths)
        delete(table, p)
        return Mutation("delete", key_text(p))
    if kind == "value":
        leaves = [p for p in paths if not isinstance(get(table, p), (dict, list)) or
                  (isinstance(get(table, p), list) and not _is_aot(get(table, p)))] or paths
        numbers = [p for p in leaves if _number_like(get(table, p))]
        p = rng.choice(numbers if numbers and cheap and rng.random() < 0.7 else leaves)
        v, detail = new_value(rng, get(table, p), cheap)
        put(table, p, v)
        return Mutation("value", key_text(p), detail)
    if kind == "unknown":
        tables = [()] + [p for p in paths if isinstance(get(table, p), dict)]
        p = rng.choice(tables)
        name = rng.choice(UNKNOWN)
        get(table, p)[name] = rng.choice([1, "x", True, 1.5])
        return Mutation("unknown", key_text(p + (name,)))
    if kind == "empty_table":
        tables = [p for p in paths if isinstance(get(table, p), (dict, list))] or paths
        p = rng.choice(tables)
        put(table, p, {} if isinstance(get(table, p), dict) else [])
        return Mutation("empty", key_text(p))
    if kind == "long_list":
        lists = [p for p in paths if isinstance(get(table, p), list)]
        if not lists:
            p = rng.choice(paths)
        else:
            p = rng.choice(lists)
        old = get(table, p)
        n = rng.choice([500, 2000])
        if isinstance(old, list) and old:
            v = [copy.deepcopy(old[i % len(old)]) for i in range(n)]
        else:
            v = [1.0] * n
        put(table, p, v)
        return Mutation("long_list", key_text(p), f"{n} items")
    # dup_table: many copies of an array of tables (monitors, references, paths, fmus, connections)
    aots = [p for p in paths if _is_aot(get(table, p))]
    if not aots:
        p = rng.choice(paths)
        put(table, p, [{"name": f"m{i}"} for i in range(200)])
        return Mutation("dup_table", key_text(p), "200 tables")
    p = rng.choice(aots)
    old = get(table, p)
    n = rng.choice([30, 150])
    put(table, p, [copy.deepcopy(old[i % len(old)]) for i in range(n)])
    return Mutation("dup_table", key_text(p), f"{n} tables")


def mutate_physics(rng: random.Random, table: dict) -> Mutation:
    """Scale one number of the physics (bridge, vehicle, an FMU's parameters) by a wild factor: a file
    that still validates, and runs stiff, soft, fast or slow."""
    paths = [p for p in all_paths(table) if p and p[0] in ("bridge", "vehicle", "fmu")
             and _number_like(get(table, p)) and get(table, p) != 0 and "monitor" not in p]
    if not paths:
        return mutate_table(rng, table, cheap=True)
    p = rng.choice(paths)
    old = get(table, p)
    factor = rng.choice([1e-9, 1e-6, 1e-3, 1e3, 1e6, 1e9, 1e12])
    if isinstance(old, int):
        v = _scale_int(old, factor)
        if not 1 <= abs(v) < 2 ** 31:
            v = old + rng.choice([1, -1, 10])
    else:
        v = old * factor
    put(table, p, v)
    return Mutation("physics", key_text(p), f"x{factor:g} -> {_short(v)}")


def has_nonfinite(node: Any) -> bool:
    """Whether a table holds a nan or inf number anywhere."""
    if isinstance(node, float):
        return not math.isfinite(node)
    if isinstance(node, dict):
        return any(has_nonfinite(v) for v in node.values())
    if isinstance(node, list):
        return any(has_nonfinite(v) for v in node)
    return False


def mutate_text(rng: random.Random, text: str) -> tuple[str | bytes, Mutation]:
    """A file-level mutation: broken TOML, empty files, bad encodings."""
    kind = rng.choice(["truncate", "insert", "dup_line", "empty", "blank", "colon", "bytes", "bom", "nul",
                       "unclosed", "truncate"])
    if kind == "truncate":
        n = rng.randrange(0, max(1, len(text)))
        return text[:n], Mutation("truncate", "", f"at {n}")
    if kind == "insert":
        n = rng.randrange(0, max(1, len(text)))
        ch = rng.choice(["[", "]", "{", "}", "=", '"', "'", "\n", "#", ",", ".", "\\", "[[", "]]", "= =", "\t"])
        return text[:n] + ch + text[n:], Mutation("insert", "", f"{ch!r} at {n}")
    if kind == "dup_line":
        lines = text.splitlines()
        idx = [i for i, ln in enumerate(lines) if "=" in ln and not ln.lstrip().startswith("#")]
        if idx:
            i = rng.choice(idx)
            lines.insert(i + 1, lines[i])
        return "\n".join(lines) + "\n", Mutation("dup_line", "")
    if kind == "empty":
        return "", Mutation("empty", "")
    if kind == "blank":
        return rng.choice(["   \n\n", "# only a comment\n", "\n"]), Mutation("blank", "")
    if kind == "colon":
        return text.replace(" = ", ": ", 1), Mutation("colon", "")
    if kind == "bytes":
        return text.encode("utf-8")[:50] + b"\xff\xfe\x80" + text.encode("utf-8")[50:], Mutation("bad_utf8", "")
    if kind == "bom":
        return "\ufeff" + text, Mutation("bom", "")
    if kind == "nul":
        n = rng.randrange(0, max(1, len(text)))
        return text[:n] + "\x00" + text[n:], Mutation("nul", "", f"at {n}")
    return text + '\n[bridge\nx = "', Mutation("unclosed", "")


# -- the harness -------------------------------------------------------------------------

class CaseTimeout(BaseException):
    """A case ran past its time limit (a BaseException: the CLI's ``except Exception`` must not eat it)."""


@contextlib.contextmanager
def time_limit(seconds: float):
    def on_alarm(signum, frame):
        raise CaseTimeout(f"over the time limit of {seconds:g} s")

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)


@dataclass
class Outcome:
    argv: list[str]
    code: int | None
    out: str
    err: str
    seconds: float
    exception: str = ""
    internal: str = ""     # the traceback behind an "internal error"


def call_cli(argv: Sequence[str], limit: float) -> Outcome:
    """``main(argv)`` in this process, its output captured, under a time limit."""
    from orchestrator.cli import main as cli
    from vbi_common.errors import ScenarioError, SimulationError

    out, err = io.StringIO(), io.StringIO()
    argv = [str(a) for a in argv]
    t0 = time.perf_counter()
    code: int | None = None
    exc_text = ""
    internal: list[str] = []
    command = cli.COMMANDS.get(argv[0]) if argv else None

    def traced(args):   # the traceback of what main() prints as an internal error, for the report
        try:
            return command(args)
        except (ScenarioError, SimulationError, KeyboardInterrupt):
            raise
        except Exception:
            internal.append(traceback.format_exc())
            raise

    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            with time_limit(limit):
                if command is not None:
                    cli.COMMANDS[argv[0]] = traced
                try:
                    code = cli.main(argv)
                finally:
                    if command is not None:
                        cli.COMMANDS[argv[0]] = command
        except SystemExit as exc:
            code = exc.code if isinstance(exc.code, int) else None
            if code not in (0, 1, 2):
                exc_text = f"SystemExit({exc.code!r})"
        except CaseTimeout as exc:
            exc_text = f"hang: {exc}"
        except BaseException:  # noqa: BLE001 - the harness reports every escape
            exc_text = traceback.format_exc()
    return Outcome(argv, code, out.getvalue(), err.getvalue(), time.perf_counter() - t0, exc_text,
                   internal[0] if internal else "")


_NUMBER = re.compile(r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?")


def normalise(line: str, roots: Iterable[str] = ()) -> str:
    """A message with paths and numbers stripped, so equal messages count once."""
    for r in roots:
        if r:
            line = line.replace(r, "<tmp>")
    line = re.sub(r"vbi_fuzz_evil_\w+", "<token>", line)
    line = re.sub(r"(?:<tmp>|/)[^\s:'\"(),]*", "<path>", line)
    line = _NUMBER.sub("#", line)
    return re.sub(r"\s+", " ", line).strip()


def messages_of(err: str) -> list[str]:
    """The error lines of a run's stderr (each problem of a multi-problem error on its own)."""
    out = []
    for line in err.splitlines():
        s = line.strip()
        error_line = (s.startswith(("error:", "simulation failed:", "- ", "vbi: error", "vbi run:", "vbi build:",
                                    "vbi:", "usage:")) or re.search(r"run\(s\) (failed|missing)", s))
        if error_line and not s.startswith("vbi: warning"):
            if re.search(r"\d+ problems:$", s):
                continue
            out.append(s)
    return out


_KEYISH = re.compile(r"(?:^|[\s'\"(\[])(?:[A-Za-z_][\w\-]*(?:\[\d+\])?(?:\.[\w\-\"\[\]]+)*)(?:\[\d+\])?: |"
                     r"\[[A-Za-z_][\w.]*\]|line \d+, column \d+|position \d+|--\w[\w-]*")


def names_a_key(err: str, mutation: Mutation | None) -> bool:
    if mutation is not None:
        for key in mutation.keys:
            parts = [p for p in re.split(r"[.\[\]]", key) if p.strip() and not p.isdigit()]
            if any(p in err for p in parts):
                return True
    return bool(_KEYISH.search(err))


def _finite_csv(path: Path) -> str | None:
    with open(path, newline="", encoding="utf-8") as f:
        for i, row in enumerate(csv.reader(f)):
            if i == 0:
                continue
            for cell in row:
                try:
                    x = float(cell)
                except ValueError:
                    continue
                if not math.isfinite(x):
                    return f"{path.name} row {i}: {cell}"
    return None


def _finite_json(path: Path) -> str | None:
    bad: list[str] = []

    def walk(x, where):
        if isinstance(x, float) and not math.isfinite(x):
            bad.append(where)
        elif isinstance(x, dict):
            for k, v in x.items():
                walk(v, f"{where}.{k}")
        elif isinstance(x, list):
            for i, v in enumerate(x):
                walk(v, f"{where}[{i}]")

    walk(json.loads(path.read_text(encoding="utf-8")), path.name)
    return f"non-finite {bad[0]}" if bad else None


def nonfinite_results(out_dir: Path) -> str | None:
    """A description of the first non-finite number in the result files of ``out_dir``, or None."""
    for name in ("results.csv", "sweep.csv"):
        if (out_dir / name).is_file():
            bad = _finite_csv(out_dir / name)
            if bad:
                return bad
    for name in ("summary.json", "sweep_summary.json"):
        if (out_dir / name).is_file():
            bad = _finite_json(out_dir / name)
            if bad:
                return bad
    return None


@dataclass
class Ledger:
    """What a fuzz test saw: cases, distinct messages, failures."""

    name: str
    roots: list[str] = field(default_factory=list)
    cases: int = 0
    by_command: dict[str, int] = field(default_factory=dict)
    by_code: dict[str, int] = field(default_factory=dict)
    by_command_code: dict[str, int] = field(default_factory=dict)
    messages: dict[str, int] = field(default_factory=dict)
    failures: list[str] = field(default_factory=list)
    slowest: list[tuple[float, str]] = field(default_factory=list)

    def check(self, outcome: Outcome, *, file: Path | str | None, mutation: Mutation | None,
              out_dir: Path | None = None, file_in_exit_1: bool = False,
              allowed: Sequence[int] = (0, 1, 2)) -> Outcome:
        """Record one case and every broken promise of it."""
        command = outcome.argv[0] if outcome.argv else "?"
        self.cases += 1
        self.by_command[command] = self.by_command.get(command, 0) + 1
        self.by_code[str(outcome.code)] = self.by_code.get(str(outcome.code), 0) + 1
        cc = f"{command} {outcome.code}"
        self.by_command_code[cc] = self.by_command_code.get(cc, 0) + 1
        self.slowest = sorted(self.slowest + [(outcome.seconds, " ".join(outcome.argv[:1]) + f" {mutation}")],
                              reverse=True)[:5]
        for m in messages_of(outcome.err):
            n = normalise(m, self.roots)
            self.messages[n] = self.messages.get(n, 0) + 1
        problems = []
        text = outcome.out + outcome.err
        if outcome.exception:
            problems.append(f"escaped the CLI: {outcome.exception.strip()}")
        if "Traceback (most recent call last)" in text:
            problems.append("a traceback in the output")
        if "internal error" in outcome.err:
            problems.append("internal error" + (f"\n  {outcome.internal.strip()[-1200:]}" if outcome.internal else ""))
        if outcome.code not in allowed and not outcome.exception:
            problems.append(f"exit code {outcome.code} (expected one of {list(allowed)})")
        if outcome.seconds > TIME_LIMIT.get(command, 30.0):
            problems.append(f"took {outcome.seconds:.1f} s")
        if outcome.code == 2:
            if file is not None and str(file) not in outcome.err and Path(file).name not in outcome.err:
                problems.append("exit 2 without naming the file")
            if not names_a_key(outcome.err, mutation):
                problems.append("exit 2 without naming a key")
        if outcome.code == 1:
            if not messages_of(outcome.err):
                problems.append("exit 1 without a message")
            elif file_in_exit_1 and Path(file).name not in outcome.err:
                problems.append("exit 1 without naming the file")
        if outcome.code == 0 and command == "validate" and mutation is not None and mutation.nonfinite:
            problems.append("a non-finite number accepted")
        if outcome.code == 0 and out_dir is not None and command in ("run", "sweep"):
            bad = nonfinite_results(out_dir)
            if bad:
                problems.append(f"exit 0 with a non-finite result: {bad}")
        if problems:
            self.failures.append(f"[{self.name} case {self.cases}] vbi {' '.join(outcome.argv)}\n"
                                 f"  mutation: {mutation}\n  exit {outcome.code} in {outcome.seconds:.2f} s: "
                                 + "; ".join(problems)
                                 + "\n  stderr: " + outcome.err.strip()[:1500].replace("\n", "\n    "))
        return outcome

    def report(self) -> str:
        lines = [f"{self.name}: {self.cases} mutated files, {len(self.messages)} distinct messages; "
                 f"by command {self.by_command}, by exit code {self.by_code}, "
                 f"by command and exit code {dict(sorted(self.by_command_code.items()))}"]
        lines += [f"  slowest {s:.2f} s: {c}" for s, c in self.slowest]
        return "\n".join(lines)

    def finish(self, verbose: bool = False) -> None:
        """Write the stats (``VBI_FUZZ_STATS``), print them when asked, fail on any broken promise."""
        folder = os.environ.get("VBI_FUZZ_STATS")
        if folder:
            Path(folder).mkdir(parents=True, exist_ok=True)
            (Path(folder) / f"{self.name}.json").write_text(json.dumps(
                {"name": self.name, "seed": seed(), "cases": self.cases, "by_command": self.by_command,
                 "by_code": self.by_code, "messages": self.messages, "failures": self.failures}, indent=1))
        if verbose or os.environ.get("VBI_FUZZ_VERBOSE") == "1":
            print("\n" + self.report())
            for m, n in sorted(self.messages.items()):
                print(f"  {n:4d}  {m}")
        if self.failures:
            raise AssertionError(f"{len(self.failures)} of {self.cases} fuzz cases broke the CLI's promise "
                                 f"(seed {seed()}; VBI_FUZZ_SEED reproduces):\n\n" + "\n\n".join(self.failures[:25]))


# -- FMUs of the tiny scenario, and a system file naming them ----------------------------

@dataclass(frozen=True)
class Built:
    """The tiny scenario's FMUs, built once by ``vbi build`` (and its SSP package, when asked)."""

    folder: Path
    cache: Path
    scenario: Path
    bridge: Path
    vehicle: Path
    system: Path
    ssp: Path | None = None


def shared_cache(tmp_path_factory) -> Path:
    """An FMU cache the fuzz modules share (all xdist workers of the run: builds are atomic renames)."""
    base = tmp_path_factory.getbasetemp()
    root = base.parent if os.environ.get("PYTEST_XDIST_WORKER") else base
    return root / "vbi_fuzz_fmu_cache"


def build_tiny(folder: Path, cache: Path, ssp: bool = False) -> Built:
    """``vbi build`` the tiny beam scenario into ``folder`` (through ``cache``), a system file naming the
    FMUs, and (``ssp``) ``vbi export-ssp`` of it."""
    folder.mkdir(parents=True, exist_ok=True)
    scenario = folder / "tiny_beam.toml"
    scenario.write_text(TINY_BEAM, encoding="utf-8")
    o = call_cli(["build", scenario, "-o", folder / "fmus", "--cache", cache], 120.0)
    assert o.code == 0, o.err + o.exception
    bridge, vehicle = folder / "fmus" / "VbiBridge.fmu", folder / "fmus" / "VbiVehicle.fmu"
    assert bridge.is_file() and vehicle.is_file(), o.out
    system = folder / "tiny_system.toml"
    system.write_text(system_text(scenario, bridge, vehicle, cache), encoding="utf-8")
    package = None
    if ssp:
        package = folder / "tiny.ssp"
        o = call_cli(["export-ssp", scenario, "-o", package, "--cache", cache], 120.0)
        assert o.code == 0, o.err + o.exception
    return Built(folder, cache, scenario, bridge, vehicle, system, package)


def system_text(scenario: Path, bridge: Path, vehicle: Path, cache: Path) -> str:
    """A system file with the connections and parameters ``vbi run`` gives the tiny scenario."""
    from orchestrator.scenarios.parse import load_scenario
    from orchestrator.scenarios.systems import to_system

    system = to_system(load_scenario(scenario), cache)
    paths = {"bridge": bridge, "vehicle": vehicle}
    table: dict[str, Any] = {"name": "fuzz: the tiny scenario as a system file", "fmu": [], "connection": [],
                             "gradient": []}
    for inst in system.instances:
        entry: dict[str, Any] = {"name": inst.name, "path": str(paths[inst.name])}
        if inst.parameters:
            entry["parameters"] = {k: (float(v) if isinstance(v, float) else v) for k, v in inst.parameters.items()}
        table["fmu"].append(entry)
    for c in system.connections:
        entry = {"from": c.source, "to": c.target, "sample": c.sample}
        if c.extrapolation is not None:
            entry["extrapolation"] = c.extrapolation
        table["connection"].append(entry)
    for g in system.gradients:
        table["gradient"].append({"value": g.value, "slope": g.slope})
    if not table["gradient"]:
        del table["gradient"]
    table["coupling"] = {"step": 1e-3, "scheme": "gauss-seidel", "order": list(system.gauss_seidel_order),
                         "auto_gradients": False}
    table["run"] = {"stop_time": 0.02, "output_interval": 1e-3}
    table["outputs"] = {"variables": [r.variable for r in system.record][:4]}
    return dumps(table)


def steps_estimate(table: Any) -> float:
    """Roughly how many exchange steps a (mutated) scenario table asks for (inf: unknown or unbounded)."""
    def num(t, k, default):
        v = t.get(k, default) if isinstance(t, dict) else default
        return float(v) if _number_like(v) and math.isfinite(v) else default

    if not isinstance(table, dict):
        return 0.0
    c, r = table.get("coupling", {}), table.get("run", {})
    step = num(c, "step", 1e-3)
    if isinstance(c, dict) and c.get("step") == "auto":
        step = num(c, "min_step", 1e-5)
    stop = num(r, "stop_time", 1.0) if isinstance(r, dict) and "stop_time" in r else 1.0   # derived: the exit
    start = num(r, "start_time", 0.0)
    oi = num(r, "output_interval", step)
    if step <= 0:
        return 0.0       # refused before anything runs
    span = stop - start
    return max(span / step, span / oi if oi > 0 else 0.0)
