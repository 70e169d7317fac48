"""Default keys give right answers or refuse: ``[coupling] contacts = "auto"``, the energy check's
warm-up by time and at the end of the run, and the residual that can fail under implicit contacts
(docs/coupling.md, "Never silent", "Choosing the contact coupling", "A check that can fail under
implicit contacts").

The references are the monolithic peaks of tests/orchestrator/data/stiff_monolithic.json, which
scripts/stiff_set_reference.py computes with solve_monolithic (DOP853, rtol 1e-10; 0.5 to 2
minutes a solve, too long for the suite); the slow test recomputes one and checks the file.
"""

from __future__ import annotations

import contextlib
import io
import json
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli.main import main
from tests.orchestrator.stiff_set import E_STEP, SCHEMES, STEPS, STIFFNESSES, scenario_e_text, stiff_case

REFERENCE = json.loads((Path(__file__).parent / "data" / "stiff_monolithic.json").read_text())
#: Acceptance: within 1 % of the monolithic peak.
TOLERANCE = 0.01


def vbi(tmp_path: Path, name: str, text: str, *extra: str) -> tuple[int, str, dict | None, Path]:
    """``vbi run`` in process: exit code, what it printed, summary.json (None if absent), out dir."""
    path = tmp_path / f"{name}.toml"
    path.write_text(text)
    out = tmp_path / f"out_{name}"
    buf = io.StringIO()
    with contextlib.redirect_stdout(buf), contextlib.redirect_stderr(buf):
        code = main(["run", str(path), "--out", str(out), "--no-plot", *extra])
    summary = out / "summary.json"
    return code, buf.getvalue(), json.loads(summary.read_text()) if summary.is_file() else None, out


def peak_error(summary: dict, k: str) -> float:
    return summary["monitors"]["mid"]["uz_min"] / REFERENCE["stiff_set_peak_mid_uz"][k] - 1.0


@pytest.mark.parametrize("k", STIFFNESSES)
@pytest.mark.parametrize("h", STEPS)
@pytest.mark.parametrize("scheme", SCHEMES)
def test_default_keys_right_answer_or_refusal(tmp_path, k, h, scheme):
    """Every other key at its default: Gauss-Seidel within 1 % with exit 0; Jacobi within 1 % with
    exit 0, or refused before the run (exit 2) naming coupling.scheme. Never exit 0 and wrong."""
    code, text, summary, out = vbi(tmp_path, "case", stiff_case(k, h, scheme))
    if code == 2:
        assert scheme == "jacobi", text
        assert "coupling.scheme" in text and "stiff for the exchange step" in text, text
        assert not out.exists()          # refused before anything ran
        return
    assert code == 0, text
    assert abs(peak_error(summary, k)) < TOLERANCE, (k, h, scheme, peak_error(summary, k))
    choice = summary["coupling"]["contact_coupling"]
    assert choice["requested"] == "auto"
    stiff = choice["contacts"]["contact[1]"]["stiff"]
    assert choice["mode"] == ("implicit" if stiff else "explicit"), choice
    assert "contacts: " + choice["mode"] in text
    if scheme == "gauss-seidel" and k != "1e9":
        assert choice["mode"] == "implicit"


@pytest.mark.parametrize("k", STIFFNESSES)
@pytest.mark.parametrize("h", STEPS)
@pytest.mark.parametrize("scheme", SCHEMES)
def test_forced_explicit_right_answer_or_exit_1(tmp_path, k, h, scheme):
    """``contacts = "explicit"`` forced: within 1 %, or exit code 1 with the message and the results kept."""
    code, text, summary, out = vbi(tmp_path, "case", stiff_case(k, h, scheme, 'contacts = "explicit"'))
    assert code in (0, 1), text
    assert summary is not None and (out / "results.csv").is_file()
    if code == 0:
        assert abs(peak_error(summary, k)) < TOLERANCE, (k, h, scheme, peak_error(summary, k))
    else:
        assert "interface energy residual of bridge.contact[1]" in text and "[coupling] step" in text, text
        assert summary["completed"] is False


def test_scenario_e_at_5_ms_default_keys(tmp_path):
    """Scenario e with only step = 5e-3: the deck-deflection and wheel-load peaks within 1 % of monolithic."""
    code, text, summary, out = vbi(tmp_path, "e5", scenario_e_text(E_STEP), "--quiet")
    assert code == 0, text
    ref = REFERENCE["scenario_e_5ms"]
    assert summary["coupling"]["contact_coupling"]["mode"] == "implicit"
    for name in ("mid", "span1"):
        got = summary["monitors"][name]["uz_min"]
        assert abs(got / ref[f"monitor.{name}.uz"] - 1.0) < TOLERANCE, (name, got, ref[f"monitor.{name}.uz"])
    import csv

    with open(out / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    cols = [c for c in rows[0] if c.endswith(".wheel_load")]
    assert len(cols) == 12
    loads = np.array([[float(r[c]) for c in cols] for r in rows])
    assert abs(loads.max() / ref["wheel_load_max"] - 1.0) < TOLERANCE
    assert abs(loads.min() / ref["wheel_load_min"] - 1.0) < TOLERANCE
    assert summary["coupling"]["energy_residual_rel"] < 1e-3


def test_implicit_residual_can_fail(tmp_path):
    """Under implicit contacts the residual is the work the held mean leaves out: not zero, and
    a limit below it stops the run with exit 1."""
    code, text, summary, _ = vbi(tmp_path, "ok", stiff_case("1e11", "5e-3", "gauss-seidel"))
    assert code == 0 and summary["coupling"]["contact_coupling"]["mode"] == "implicit"
    residual = summary["coupling"]["energy_residual_rel"]
    assert 0.0 < residual < 1e-3
    code, text, summary, _ = vbi(tmp_path, "tight", stiff_case("1e11", "5e-3", "gauss-seidel",
                                                               f"energy_limit = {residual / 10:g}"))
    assert code == 1, text
    assert "interface energy residual" in text


def test_end_of_run_check_cannot_be_outrun(tmp_path):
    """A run shorter than the warm-up is still checked at its end (exit 1, "at the end of the run")."""
    text = stiff_case("1e12", "5e-3", "gauss-seidel", 'contacts = "explicit"\nenergy_warmup_time = 10.0')
    code, printed, summary, out = vbi(tmp_path, "short", text)
    assert code == 1, printed
    assert "at the end of the run" in printed and "bridge.contact[1]" in printed
    assert summary["completed"] is False and (out / "results.csv").is_file()


def test_energy_warmup_in_steps_is_refused(tmp_path):
    code, text, _, out = vbi(tmp_path, "old", stiff_case("1e9", "1e-3", "gauss-seidel", "energy_warmup = 100"))
    assert code == 2
    assert "coupling.energy_warmup" in text and "energy_warmup_time" in text
    assert not out.exists()


def test_contact_choice_figures():
    """The criterion's figures for the stiff set: omega_c = sqrt(k (1/m_v + 1/m_b)), m_b one element of deck."""
    from orchestrator.scenarios.contact_choice import STIFF_OMEGA_H, contact_rows
    from orchestrator.scenarios.parse import parse_scenario_text

    sc = parse_scenario_text(stiff_case("1e9", "1e-3", "gauss-seidel"))
    (row,) = contact_rows(sc, 1e-3)
    assert row.vehicle_mass == pytest.approx(10000.0)
    assert row.bridge_mass == pytest.approx(8000.0)            # 8000 kg/m x 1 m elements
    assert row.stiffness == pytest.approx(1e9)
    assert row.omega_h == pytest.approx(np.sqrt(1e9 * (1 / 1e4 + 1 / 8e3)) * 1e-3)
    assert row.omega_h < STIFF_OMEGA_H < 5 * row.omega_h


@pytest.mark.slow
def test_reference_file_against_a_fresh_monolithic_solve():
    """The stored monolithic peak of 1e9 N/m against a fresh solve (DOP853, rtol 1e-10)."""
    import importlib.util

    spec = importlib.util.spec_from_file_location(
        "stiff_set_reference", Path(__file__).resolve().parents[2] / "scripts" / "stiff_set_reference.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    assert module.stiff_peak("1e9") == pytest.approx(REFERENCE["stiff_set_peak_mid_uz"]["1e9"], rel=1e-7)
