"""The ``[[reference]]`` tables: their validation and statistics (tier 1)."""

import numpy as np
import pytest

import orchestrator as vbi
from orchestrator.references.checks import statistic
from orchestrator.scenarios.builtin import DEFAULT


def test_bad_reference_entries_are_named():
    text = DEFAULT + """
[[reference]]
quantity = "monitor.mid.uz"
statistic = "median"
expected = "low"
tolerance = -1
colour = "red"

[[reference]]
quantity = "monitor.mid.uz"
method = "guess"
tolerance = 0.1
"""
    with pytest.raises(vbi.ScenarioError) as e:
        vbi.parse_scenario_text(text)
    msg = str(e.value)
    for part in ("reference[1].statistic: expected one of", "reference[1].expected: expected a number",
                 "reference[1].tolerance: expected a positive number", "reference[1].colour: unknown key",
                 "reference[1].source: missing", "reference[2].method: expected one of"):
        assert part in msg


def test_statistics():
    t = np.array([0.0, 1.0, 2.0, 3.0])
    x = np.array([1.0, -4.0, 3.0, 2.0])
    assert statistic("min", t, x) == -4.0 and statistic("time_of_min", t, x) == 1.0
    assert statistic("max", t, x) == 3.0 and statistic("time_of_max", t, x) == 2.0
    assert statistic("absmax", t, x) == 4.0 and statistic("time_of_absmax", t, x) == 1.0


def test_a_valid_reference_is_kept():
    sc = vbi.parse_scenario_text(DEFAULT + """
[[reference]]
quantity = "monitor.mid.uz"
statistic = "min"
expected = -0.41855e-3
tolerance = 0.005
source = "R2"
""")
    (ref,) = sc.reference
    assert ref.holds(-0.4184e-3, ref.expected) and not ref.holds(-0.43e-3, ref.expected)
