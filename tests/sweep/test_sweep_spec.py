"""--vary values, the [sweep] table and applying keys: no runs."""

from __future__ import annotations

import pytest

from orchestrator.sweeps.spec import apply, merge, parse_sweep_table, parse_vary
from vbi_common.errors import ScenarioError


def test_numeric_range_is_inclusive_and_clean():
    v = parse_vary("vehicle.speed=40:41:0.1")
    assert v.key == "vehicle.speed"
    assert v.values == tuple(round(40 + 0.1 * k, 10) for k in range(11))
    assert v.values[3] == 40.3      # not 40.300000000000004
    assert v.is_speed and not v.is_seed


def test_speeds_are_floats_and_kmh_converts_to_m_per_s():
    assert parse_vary("vehicle.speed=40:42").values == (40.0, 41.0, 42.0)
    assert all(isinstance(x, float) for x in parse_vary("vehicle.speed=40:42").values)
    v = parse_vary("vehicle.speed=360:396:36kmh")
    assert v.values == (100.0, 110.0)
    assert parse_vary("vehicle.speed=180km/h").values == (50.0,)


def test_seed_range_gives_integers():
    v = parse_vary("vehicle.irregularity.seed=1:50")
    assert v.values == tuple(range(1, 51)) and all(type(x) is int for x in v.values)
    assert v.is_seed


def test_trains_and_lists_merge_and_sort():
    assert parse_vary("vehicle.train=HSLM-A1..A10").values == tuple(f"A{i}" for i in range(1, 11))
    assert parse_vary("vehicle.train=A1..A3").values == ("A1", "A2", "A3")
    assert parse_vary("vehicle.train=A3,HSLM-A1").values == ("A3", "A1")
    # a coarse grid with a fine window around a resonance; duplicates dropped, sorted
    v = parse_vary("vehicle.speed=100:120:10,108:110:1")
    assert v.values == (100.0, 108.0, 109.0, 110.0, 120.0)


@pytest.mark.parametrize("arg, message", [
    ("vehicle.speed=120:100:5", "empty range (stop 100 < start 120)"),
    ("vehicle.speed=100:120:0", "the step must be > 0"),
    ("vehicle.speed=100:120:-5", "the step must be > 0"),
    ("vehicle.train=A5..A2", "empty range"),
    ("vehicle.speed=", "no values given"),
    ("vehicle.speed=1,,2", "an empty item between commas"),
    ("vehicle.speed", "expected KEY=VALUES"),
    ("vehicle..speed=1", "not a scenario key path"),
    ("sweep.vary=1", "cannot be varied"),
    ("bridge.damping_ratio=0.01:0.02:0.005kmh", "only understood on speeds"),
    ("vehicle.speed=100:120:5mph", "unknown speed unit 'mph'"),
])
def test_bad_values(arg, message):
    with pytest.raises(ScenarioError) as e:
        parse_vary(arg)
    assert message in str(e.value)


def test_sweep_table():
    s = parse_sweep_table({"acceleration_limit": 5.0, "vary": {"vehicle.train": "A1..A2", "vehicle.speed": [100, 110]}})
    assert s.acceleration_limit == 5.0
    assert [(v.key, v.values) for v in s.variations] == [("vehicle.train", ("A1", "A2")),
                                                         ("vehicle.speed", (100, 110))]
    with pytest.raises(ScenarioError) as e:
        parse_sweep_table({"limit": 1, "vary": {"vehicle.speed": "9:1"}})
    text = str(e.value)
    assert "sweep.limit: unknown key" in text and "sweep.vary.vehicle.speed=9:1: empty range" in text


def test_command_line_replaces_the_file_s_values():
    file = parse_sweep_table({"vary": {"vehicle.train": "A1..A10", "vehicle.speed": "100:110"}}).variations
    merged = merge(file, [parse_vary("vehicle.train=A1")])
    assert [(v.key, len(v.values)) for v in merged] == [("vehicle.train", 1), ("vehicle.speed", 11)]
    with pytest.raises(ScenarioError, match="given twice"):
        merge(file, [parse_vary("vehicle.train=A1"), parse_vary("vehicle.train=A2")])


def test_apply_sets_nested_and_array_keys_on_a_copy():
    table = {"vehicle": {"speed": 1.0, "irregularity": [{"type": "iso8608", "seed": 1}, {"type": "step"}]}}
    out = apply(table, {"vehicle.speed": 2.0, "vehicle.irregularity.seed": 5, "bridge.damping_ratio": 0.02})
    assert out["vehicle"]["speed"] == 2.0 and table["vehicle"]["speed"] == 1.0
    assert out["vehicle"]["irregularity"] == [{"type": "iso8608", "seed": 5}, {"type": "step"}]
    assert out["bridge"] == {"damping_ratio": 0.02}
    out = apply(table, {"vehicle.irregularity[2].height": 0.01})
    assert out["vehicle"]["irregularity"][1] == {"type": "step", "height": 0.01}
    with pytest.raises(ScenarioError, match=r"irregularity\[3\] does not exist"):
        apply(table, {"vehicle.irregularity[3].seed": 1})
    with pytest.raises(ScenarioError, match="is a value"):
        apply(table, {"vehicle.speed.x": 1})
