"""Adaptive exchange steps (``[coupling] step = "auto"``; docs/coupling_error.md).

Runs of the sprung mass on a 20 m beam (tests/orchestrator/issue14.py): steps grow on
a smooth run, shrink and are rejected (state rollback) at a ramp's kink without halving
forever, end exactly on every output time and on a stop_time that is no multiple of
anything, honour min/max_step; without rollback nothing is rejected and the summary
says so; and the peaks agree with the monolithic solution (solve_monolithic, DOP853 at rtol 1e-10,
stored in data/adaptive_monolithic.json by scripts/record_adaptive_references.py with each case's
scenario hash and output times; --run-slow solves both again and checks the file). The histories
of a ramp's run under both schemes are held to golden records (test_golden.py: adaptive_ramp_*).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
from pathlib import Path

import numpy as np
import pytest

import orchestrator as vbi
from orchestrator.cosim import runner
from orchestrator.cosim.coupling.step_control import output_times
from orchestrator.scenarios.parse import load_scenario
from tests.orchestrator.issue14 import issue14_case
from vbi_common.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
#: The monolithic peaks of the two peak cases, stored by scripts/record_adaptive_references.py.
REFERENCE = json.loads((Path(__file__).parent / "data" / "adaptive_monolithic.json").read_text())
MONO_CASES = [(1e6, "gauss-seidel"), (1e8, "jacobi")]


def case(name: str, k: float = 1e6, c: float = 1e3, tol: float = 1e-3, min_step: float = 1e-5,
         max_step: float = 1e-2, scheme: str = "gauss-seidel", run: str = "", irregularity: str = "",
         contacts: str = "") -> str:
    coupling = (f'step = "auto"\nstep_tolerance = {tol}\nmin_step = {min_step}\nmax_step = {max_step}\n'
                f'scheme = "{scheme}"' + (f'\ncontacts = "{contacts}"' if contacts else ""))
    return issue14_case(f"adaptive {name}", k, damping=c, damping_ratio=0.0, vehicle=irregularity,
                        coupling=coupling, run=run)


def scenario(tmp_path: Path, name: str, k: float = 1e6, c: float = 1e3, tol: float = 1e-3, min_step: float = 1e-5,
             max_step: float = 1e-2, scheme: str = "gauss-seidel", run: str = "", irregularity: str = ""):
    p = tmp_path / f"{name}.toml"
    p.write_text(case(name, k, c, tol, min_step, max_step, scheme, run, irregularity))
    return load_scenario(p)


def options(sc, **kw):
    """The scenario's run options with its step control (what scenarios.systems.run_options passes on)."""
    return dataclasses.replace(vbi.run_options(sc), adaptive=sc.coupling.adaptive, plot=False, **kw)


def run(sc, cache: Path, **kw):
    return vbi.Orchestrator(vbi.to_system(sc, cache), options(sc, **kw)).run()


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("adaptive_fmus")


def test_the_output_times_end_exactly_on_stop_time():
    assert output_times(0.0, 0.0105, 1e-3)[-2:].tolist() == [0.01, 0.0105]
    assert output_times(0.0, 0.01, 1e-3)[-1] == 0.01 and output_times(0.0, 0.01, 1e-3).size == 11


# -- runs ---------------------------------------------------------------------------------------
def test_the_step_grows_on_a_smooth_run(cache, tmp_path):
    r = run(scenario(tmp_path, "smooth", run="stop_time = 0.5"), cache)
    c = r.summary()["coupling"]
    assert c["step"] == "auto" and c["rollback"] is True
    assert c["max_step"] > 4e-3                 # it grew far beyond the first step (1.25 ms)
    assert r.steps < 300                        # a fixed 1 ms step takes 500
    assert c["min_step"] >= 1e-5 * (1 - 1e-9) and c["max_step"] <= 1e-2 * (1 + 1e-9)
    assert np.all(np.diff(r.time) > 0) and r.time[-1] == 0.5


def test_a_kink_shrinks_and_rejects_but_never_halves_forever(cache, tmp_path):
    ramp = 'irregularity = { type = "ramp", start = 3.0, end = 6.0, height = 0.01 }'
    smooth = run(scenario(tmp_path, "flat", k=1.6e6, c=4e5, run="stop_time = 0.4"), cache).summary()["coupling"]
    r = run(scenario(tmp_path, "ramp", k=1.6e6, c=4e5, irregularity=ramp, run="stop_time = 0.4"), cache)
    c = r.summary()["coupling"]
    assert r.completed
    # the damper force's kinks at s = 3 m and 6 m (t = 0.1 s, 0.2 s): rejected, and down to min_step there
    assert c["rejected_steps"] > smooth["rejected_steps"] + 4
    assert c["steps_over_tolerance"] > smooth["steps_over_tolerance"]   # accepted at min_step, counted
    assert c["error_estimate_max"] > 0.1                                # of order one: an event, not noise
    assert r.steps < 3 * smooth["steps"]                                 # no halving forever


def test_every_output_time_and_stop_time_are_hit_exactly(cache, tmp_path):
    sc = scenario(tmp_path, "land", run="stop_time = 0.2345\noutput_interval = 3.7e-3")
    r = run(sc, cache)
    expect = np.array([0.0] + [k * 3.7e-3 for k in range(1, 64)] + [0.2345])
    assert r.time.tobytes() == expect.tobytes()
    assert r["contact[1].s"][-1] == pytest.approx(30.0 * 0.2345, rel=1e-13)   # the vehicle's clock landed there
    assert r.summary()["end_time"] == 0.2345


def test_min_and_max_step_are_honoured(cache, tmp_path):
    ramp = 'irregularity = { type = "ramp", start = 3.0, end = 6.0, height = 0.01 }'
    sc = scenario(tmp_path, "bounds", k=1.6e6, c=4e5, min_step=2e-4, max_step=2e-3, irregularity=ramp,
                  run="stop_time = 0.3")
    c = run(sc, cache).summary()["coupling"]
    assert 2e-4 * (1 - 1e-9) <= c["min_step"] < 3e-4 and 1.9e-3 < c["max_step"] <= 2e-3 * (1 + 1e-9)
    assert c["step_bounds"] == [2e-4, 2e-3] and c["steps_over_tolerance"] > 0


def test_without_rollback_nothing_is_rejected_and_the_summary_says_so(cache, tmp_path, monkeypatch):
    real = runner.adaptive_run
    monkeypatch.setattr(runner, "adaptive_run", lambda c, t0, ts, oi, rb: real(c, t0, ts, oi, False))
    ramp = 'irregularity = { type = "ramp", start = 3.0, end = 6.0, height = 0.01 }'
    r = run(scenario(tmp_path, "norollback", k=1.6e6, c=4e5, irregularity=ramp, run="stop_time = 0.3"), cache)
    c = r.summary()["coupling"]
    assert c["rollback"] is False and c["rejected_steps"] == 0 and "canGetAndSetFMUstate" in c["note"]
    assert c["steps_over_tolerance"] > 0 and r.completed


def test_iterative_with_auto_is_refused_naming_the_key(tmp_path):
    sc = scenario(tmp_path, "iter", scheme="iterative", run="stop_time = 0.1")
    with pytest.raises(ScenarioError, match="coupling.scheme"):
        vbi.Orchestrator(vbi.to_system(sc, tmp_path / "fmus"), options(sc))


@pytest.mark.parametrize("k, scheme", MONO_CASES)
def test_auto_peaks_agree_with_the_monolithic_solution(cache, tmp_path, k, scheme):
    """Against the stored monolithic peak at the run's output times (the file names the case's
    scenario text by its hash and the times: a changed case or output grid is refused, to re-record)."""
    ref = REFERENCE["cases"][f"{k:g}-{scheme}"]
    sc = scenario(tmp_path, f"mono_{k:g}_{scheme}", k=k, scheme=scheme, run="output_interval = 1e-2")
    assert hashlib.sha256(sc.source.read_bytes()).hexdigest() == ref["scenario_sha256"], \
        "the case changed: python scripts/record_adaptive_references.py"
    r = run(sc, cache)
    assert r.time.tobytes() == np.array(ref["times"]).tobytes()
    peak, mono = np.abs(r["monitor.mid.uz"]).max(), ref["peak_abs_mid_uz"]
    assert abs(peak - mono) <= 1e-3 * mono
    assert r.steps < r.time[-1] / 1e-3     # and fewer steps than a fixed 1 ms step


@pytest.mark.slow
def test_the_stored_monolithic_peaks_against_fresh_solves():
    """data/adaptive_monolithic.json against solve_monolithic now (DOP853, rtol 1e-10): the same hash,
    times and peaks. The default route is test_auto_peaks_agree_with_the_monolithic_solution."""
    import importlib.util

    spec = importlib.util.spec_from_file_location("record_adaptive_references",
                                                  ROOT / "scripts" / "record_adaptive_references.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    for k, scheme in MONO_CASES:
        fresh, stored = module.solve_case(k, scheme), REFERENCE["cases"][module.case_key(k, scheme)]
        assert fresh["scenario_sha256"] == stored["scenario_sha256"] and fresh["times"] == stored["times"]
        assert fresh["peak_abs_mid_uz"] == pytest.approx(stored["peak_abs_mid_uz"], rel=1e-7)


def test_vbi_run_takes_step_auto_from_the_file(tmp_path, capsys):
    import json

    from orchestrator.cli.main import main

    sc = scenario(tmp_path, "cli", run="stop_time = 0.3")
    out = tmp_path / "out"
    assert main(["run", str(sc.source), "-o", str(out), "--no-plot"]) == 0
    c = json.loads((out / "summary.json").read_text())["coupling"]
    assert c["step"] == "auto" and c["steps"] < 0.3 / 1e-3 and c["max_step"] > 4e-3   # fewer than at 1 ms
    assert "adaptive steps" in capsys.readouterr().out


def test_auto_with_implicit_contacts_is_refused_naming_coupling_step(tmp_path):
    p = tmp_path / "implicit.toml"
    p.write_text(case("implicit", k=1e9, contacts="implicit"))
    with pytest.raises(ScenarioError, match="coupling.step"):
        vbi.to_system(load_scenario(p), tmp_path / "fmus")


def test_run_options_pass_the_step_control_on(tmp_path):
    sc = scenario(tmp_path, "opts", tol=2e-4, min_step=3e-5, max_step=4e-3)
    a = vbi.run_options(sc).adaptive
    assert (a.tolerance, a.min_step, a.max_step) == (2e-4, 3e-5, 4e-3)
