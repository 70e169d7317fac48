"""vbi_common.keys.KeyTable: every reader, its default, its problems and their key paths."""

import pytest

from vbi_common.errors import ProblemCollector, ScenarioError
from vbi_common.keys import REQUIRED, KeyTable


def read(data, key="vehicle", allowed=()):
    problems = ProblemCollector()
    return KeyTable(data, problems, key, allowed), problems


def texts(problems):
    return [str(p) for p in problems.problems]


def test_number_default_required_and_bounds():
    t, p = read({"speed": 20, "mass": "heavy", "k": -1.0, "c": -0.5, "m": 0.5})
    assert t.number("speed", "m/s") == 20.0 and isinstance(t.number("speed", "m/s"), float)
    assert t.number("start", "m", 0.0) == 0.0
    assert t.number("gap", "m", None) is None
    assert t.number("mass", "kg") is None
    assert t.number("k", "N/m", positive=True) is None
    assert t.number("c", "N s/m", 0.0, nonnegative=True) is None
    assert t.number("m", "", minimum=1.0) is None
    assert t.number("tyre", "N/m") is None
    assert texts(p) == ["vehicle.mass: expected a finite number in kg, got 'heavy'",
                        "vehicle.k: must be > 0 N/m, got -1.0",
                        "vehicle.c: must be >= 0 N s/m, got -0.5",
                        "vehicle.m: must be >= 1.0, got 0.5",
                        "vehicle.tyre: required key is missing (a number in N/m)"]


@pytest.mark.parametrize("bad", [True, float("nan"), float("inf"), 10 ** 400, [1.0], {"a": 1}])
def test_number_refuses_what_a_double_cannot_hold(bad):
    t, p = read({"x": bad})
    assert t.number("x", "m") is None
    assert texts(p)[0].startswith("vehicle.x: expected a finite number in m, got ")
    if isinstance(bad, dict):
        assert texts(p) == ["vehicle.x: expected a finite number in m, got a table"]


def test_numbers_broadcast_length_elements_and_order():
    t, p = read({"k": 2.0, "c": [1, 2], "d": [1, "x", 3], "e": [3.0, 1.0], "f": [], "g": 1.0})
    assert t.numbers("k", "N/m", 3) == (2.0, 2.0, 2.0)
    assert t.numbers("c", "N/m") == (1.0, 2.0)
    assert t.numbers("c", "N/m", 3, each="axle") is None
    assert t.numbers("d", "m") is None
    assert t.numbers("e", "m", increasing=True) is None
    assert t.numbers("f", "m") is None
    assert t.numbers("g", "m", scalar_ok=False) is None
    assert t.numbers("h", "m", 2, default=0.0) == (0.0, 0.0)
    assert t.numbers("i", "m") is None
    assert texts(p) == ["vehicle.c: expected 3 values (one per axle), got 2: [1, 2]",
                        "vehicle.d[2]: expected a finite number in m, got 'x'",
                        "vehicle.e: must be strictly increasing, got [3.0, 1.0]",
                        "vehicle.f: expected a non-empty list of numbers in m",
                        "vehicle.g: expected a list of numbers in m, got 1.0",
                        "vehicle.i: required key is missing (a list of numbers in m)"]


def test_integer_string_choice_boolean_strings():
    t, p = read({"n": 3, "b": True, "big": 101, "s": "", "kind": "boat", "flag": 1, "names": ["a", 1],
                 "order": ["a", "b"]})
    assert t.integer("n", minimum=1) == 3
    assert t.integer("b", 1, minimum=0, maximum=2) is None
    assert t.integer("big", maximum=100) is None
    assert t.integer("absent", 7) == 7
    assert t.string("s") is None
    assert t.string("file", "x.csv") == "x.csv"
    assert t.choice("kind", ("car", "train"), what="vehicle type") is None
    assert t.choice("mode", ("a", "b"), "a") == "a"
    assert t.boolean("flag", False) is None
    assert t.boolean("plot", True) is True
    assert t.strings("names") is None
    assert t.strings("order") == ("a", "b") and t.strings("none") == ()
    assert texts(p) == ["vehicle.b: expected an integer from 0 to 2, got True",
                        "vehicle.big: must be <= 100, got 101",
                        "vehicle.s: expected a non-empty string, got ''",
                        "vehicle.kind: unknown vehicle type 'boat'; expected one of ['car', 'train']",
                        "vehicle.flag: expected true or false, got 1",
                        "vehicle.names: expected a list of strings, got ['a', 1]"]


def test_choice_names_the_key_by_default():
    t, p = read({"scheme": "seidel"}, key="coupling")
    assert t.choice("scheme", ["jacobi"]) is None
    assert texts(p) == ["coupling.scheme: unknown scheme 'seidel'; expected one of ['jacobi']"]


def test_unknown_keys_allowed_and_hints():
    t, p = read({"speed": 1.0, "colour": "red", "path": 2, "sub": {"x": 1}}, allowed=("path",))
    t.number("speed", "m/s")
    t.finish(hints={"colour": " (did you mean color?)"})
    assert texts(p) == ["vehicle.colour: unknown key (value 'red'); allowed here: ['path', 'speed'] "
                        "(did you mean color?)",
                        "vehicle.sub: unknown key (value a table); allowed here: ['path', 'speed']"]


def test_allow_and_read_keys_are_known():
    t, p = read({"a": 1, "b": 2})
    t.allow("a")
    t.number("b", "", None)
    t.finish()
    assert not p


def test_top_level_keys_have_no_prefix():
    t, p = read({"fmu": [{"name": "b", "path": "b.fmu", "x": 1}, 3], "connection": 5}, key="")
    fmus = t.tables("fmu", allowed={"path"})
    assert [f.key for f in fmus] == ["fmu[1]", "fmu[2]"]
    assert fmus[0].string("name") == "b" and fmus[1].string("name") is None
    fmus[0].finish()
    assert t.tables("connection") == []
    assert texts(p) == ["fmu[2]: expected a table, got 3",
                        "fmu[2].name: required key is missing (a string)",
                        "fmu[1].x: unknown key (value 1); allowed here: ['name', 'path']",
                        "connection: expected an array of tables ([[connection]]), got 5"]


def test_subtable_keys_and_not_a_table():
    t, p = read({"rayleigh": {"alpha": 0.1}, "vary": 3}, key="bridge")
    r = t.subtable("rayleigh")
    assert r.key == "bridge.rayleigh" and r.number("alpha", "1/s") == 0.1
    assert t.subtable("vary").data == {} and t.subtable("absent").data == {}
    t.finish()
    assert texts(p) == ["bridge.vary: expected a table, got 3"]


def test_required_sentinel_and_collector_raise():
    assert repr(REQUIRED) == "REQUIRED"
    t, p = read({}, key="run")
    t.number("stop_time", "s", positive=True)
    with pytest.raises(ScenarioError, match=r"run.stop_time: required key is missing \(a number in s\)"):
        p.raise_if_any()
