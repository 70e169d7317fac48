"""The issue 14 keys of ``[coupling]``: ``step = "auto"`` with its bounds, and ``contacts``."""

from __future__ import annotations

import copy

import pytest

from orchestrator.scenarios.model import AdaptiveStep
from orchestrator.scenarios.parse import parse_scenario
from vbi_common.errors import ScenarioError

BASE = {"bridge": {"type": "beam", "spans": [20.0], "EI": 1e10, "mass_per_length": 8000.0},
        "vehicle": {"type": "moving_force", "speed": 30.0, "loads": [-1e5], "offsets": [0.0]}}


def parsed(coupling: dict):
    table = copy.deepcopy(BASE)
    table["coupling"] = coupling
    return parse_scenario(table).coupling


def test_a_fixed_step_has_no_controller_and_auto_contacts_by_default():
    c = parsed({"step": 2e-3})
    assert c.step == 2e-3 and c.adaptive is None and c.contacts == "auto"


def test_auto_takes_defaults_and_its_largest_interval_is_max_step():
    c = parsed({"step": "auto"})
    assert c.adaptive == AdaptiveStep() and c.step == AdaptiveStep().max_step
    c = parsed({"step": "auto", "step_tolerance": 1e-4, "min_step": 1e-4, "max_step": 5e-3})
    assert c.adaptive == AdaptiveStep(1e-4, 1e-4, 5e-3) and c.step == 5e-3


@pytest.mark.parametrize("coupling, key, says", [
    ({"step": 1e-3, "min_step": 1e-4}, "coupling.min_step", 'applies only to step = "auto"'),
    ({"step": "auto", "min_step": 1e-2, "max_step": 1e-3}, "coupling.min_step", "must not exceed max_step"),
    ({"step": "auto", "step_tolerance": 2.0}, "coupling.step_tolerance", "< 1"),
    ({"step": "auto", "max_step": -1.0}, "coupling.max_step", "must be > 0"),
    ({"step": "fast"}, "coupling.step", 'a number in s or "auto"'),
    ({"contacts": "both"}, "coupling.contacts", "'explicit', 'implicit'"),
])
def test_bad_values_name_the_key_the_value_and_what_was_expected(coupling, key, says):
    with pytest.raises(ScenarioError) as err:
        parsed(coupling)
    text = str(err.value)
    assert key in text and says in text


def auto_file(tmp_path):
    path = tmp_path / "auto.toml"
    path.write_text('[bridge]\ntype = "beam"\nspans = [20.0]\nEI = 1e10\nmass_per_length = 8000.0\n'
                    '[vehicle]\ntype = "moving_force"\nspeed = 30.0\nloads = [-1e5]\noffsets = [0.0]\n'
                    '[coupling]\nstep = "auto"\nmax_step = 5e-3\n')
    return path


def test_an_auto_step_is_not_exported_as_a_fixed_one(tmp_path):
    from orchestrator.ssp.package import export_ssp

    with pytest.raises(ScenarioError) as err:
        export_ssp(auto_file(tmp_path), tmp_path / "x.ssp", cache_dir=tmp_path / "cache")
    assert "coupling.step" in str(err.value) and "no SSP equivalent" in str(err.value)
    assert not (tmp_path / "x.ssp").exists()


def test_validate_says_the_step_is_automatic(tmp_path, capsys):
    from orchestrator.cli.main import main

    assert main(["validate", str(auto_file(tmp_path))]) == 0
    out = capsys.readouterr().out
    assert "h = auto (1e-05 .. 0.005 s, step_tolerance 0.001)" in out


@pytest.mark.parametrize("coupling, key, says", [
    ('step = "auto"\ncontacts = "implicit"', "coupling.step", "expected a fixed step"),
    ('step = 1e-3\ncontacts = "implicit"\nscheme = "jacobi"', "coupling.scheme", 'expected "gauss-seidel"'),
])
def test_validate_refuses_what_run_refuses_with_implicit_contacts(tmp_path, capsys, coupling, key, says):
    from orchestrator.cli.main import main

    path = tmp_path / "implicit.toml"
    path.write_text('[bridge]\ntype = "beam"\nspans = [20.0]\nEI = 1e10\nmass_per_length = 8000.0\n'
                    '[vehicle]\ntype = "sprung_mass"\nspeed = 30.0\nmass = 1e4\nstiffness = 1e6\ndamping = 1e3\n'
                    f'[coupling]\n{coupling}\n')
    assert main(["validate", str(path)]) != 0
    err = capsys.readouterr().err
    assert str(path) in err and key in err and says in err


def test_min_step_longer_than_the_output_interval_is_refused():
    table = copy.deepcopy(BASE)
    table["coupling"] = {"step": "auto", "min_step": 1e-3}
    table["run"] = {"output_interval": 1e-4}
    with pytest.raises(ScenarioError) as err:
        parse_scenario(table)
    assert "coupling.min_step" in str(err.value) and "run.output_interval = 0.0001" in str(err.value)
