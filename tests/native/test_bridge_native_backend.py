"""The backend choice: --backend / [run] backend, the cache key, the fallback message."""

from __future__ import annotations

import pytest
from bridge_native_lib import beam_spec

import bridge_fmu.routes.modal.native_fmu as native_fmu
from bridge_fmu.build_key import bridge_build_key
from vbi_common.errors import ScenarioError


def test_unknown_backend_is_a_scenario_error():
    with pytest.raises(ScenarioError, match=r"run.backend: expected one of \['native', 'python'\], got 'fortran'"):
        native_fmu.resolve_backend("fortran")


def test_scenario_backend_key_is_validated():
    from orchestrator.scenarios.parse import parse_scenario_text

    text = ('[bridge]\ntype = "beam"\nspans = [25.0]\nEI = 4.8654e10\nmass_per_length = 18358.0\n'
            '[vehicle]\ntype = "moving_force"\nspeed = 25.0\nloads = [-1e5]\noffsets = [0.0]\n'
            '[coupling]\nstep = 1e-3\n[run]\nbackend = "{}"\n')
    assert parse_scenario_text(text.format("python"), source=None).run.backend == "python"
    assert parse_scenario_text(text.replace('backend = "{}"\n', ""), source=None).run.backend == "native"
    with pytest.raises(ScenarioError, match="run.backend"):
        parse_scenario_text(text.format("fortran"), source=None)


def test_cache_key_holds_the_backend():
    spec = beam_spec()
    assert bridge_build_key(spec, (1,), "native") != bridge_build_key(spec, (1,), "python")
    assert "backend=native" in bridge_build_key(spec, (1,), "native")


def test_without_the_library_native_falls_back_once_with_a_message(monkeypatch, capsys):
    monkeypatch.setattr(native_fmu, "_native_unavailable", lambda: "no C compiler found")
    monkeypatch.setattr(native_fmu, "_said", set())
    assert native_fmu.resolve_backend("native") == "python"
    assert native_fmu.resolve_backend("native") == "python"
    err = capsys.readouterr().err
    assert err.count("falling back to the Python backend") == 1 and "no C compiler found" in err
    assert native_fmu.resolve_backend("python") == "python"
