"""Shared bridge fixtures: the R2 beam (../shared/REFERENCES.md) and spec helpers."""

from pathlib import Path

import pytest

from bridge_fmu.spec.bridge import parse_bridge
from vbi_common.errors import ProblemCollector

L = 25.0
EI = 3.5e10 * 1.3901
MU = 18358.0


def make_spec(**overrides):
    """A valid beam BridgeSpec (R2 beam) with overrides, or raise ScenarioError."""
    table = {"type": "beam", "spans": [L], "EI": EI, "mass_per_length": MU, "elements_per_span": 40,
             "modes": 10, "monitor": [{"name": "mid", "s": L / 2}]}
    table.update(overrides)
    table = {k: v for k, v in table.items() if v is not None}
    problems = ProblemCollector("test.toml")
    spec = parse_bridge(table, problems, "bridge", Path("."))
    problems.raise_if_any()
    return spec


@pytest.fixture
def spec_factory():
    return make_spec
