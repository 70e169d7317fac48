"""Scenario files: validation with key paths, the generic system file against fmpy, the
domain scenario (REFERENCES.md R2) through ``vbi run``, and the FMU cache."""

import json

import numpy as np
import pytest

from orchestrator import load_scenario, run_options, to_system
from orchestrator.cli.main import main
from orchestrator.cosim.runner import Orchestrator
from orchestrator.scenarios.builtin import DEFAULT
from orchestrator.scenarios.model import DomainScenario
from orchestrator.scenarios.parse import parse_scenario_text
from vbi_common.errors import ScenarioError

R2_PEAK_MM = -0.41855  # REFERENCES.md R2, smooth road, c_v = 0 (VBI-2D analytical, 100 modes)
R2_PEAK_T = 0.436


def test_domain_problems_are_listed_with_key_paths():
    text = DEFAULT.replace("step = 1e-3", "step = -1e-3\nstepp = 2").replace('scheme = "gauss-seidel"',
                                                                             'scheme = "seidel"')
    text = text.replace("[run]", "[run]\ngravity = 'down'") + "\n[extra]\nx = 1\n"
    with pytest.raises(ScenarioError) as info:
        parse_scenario_text(text)
    msg = str(info.value)
    for line in ("coupling.step: must be > 0 s, got -0.001",
                 "coupling.stepp: unknown key (value 2); allowed here:",
                 "coupling.scheme: unknown scheme 'seidel'; expected one of ['jacobi', 'gauss-seidel', 'iterative']",
                 "run.gravity: expected a finite number in m/s^2, got 'down'",
                 "extra: unknown key (value a table); allowed here: ['bridge', 'coupling',"):
        assert line in msg


def test_bridge_and_vehicle_tables_are_validated_by_their_owners():
    text = DEFAULT.replace("mass = 5750.0", "mass = -5750.0").replace("spans = [25.0]", "spans = [25.0]\nspam = 1")
    with pytest.raises(ScenarioError) as info:
        parse_scenario_text(text)
    keys = {p.key for p in info.value.problems}
    assert "bridge.spam" in keys and any(k.startswith("vehicle.mass") for k in keys)


def test_mixing_bridge_and_fmu_tables_is_an_error(tmp_path):
    with pytest.raises(ScenarioError, match=r"bridge: unknown key \(value a table\); allowed here: "
                                            r".*\(a system file names its FMUs in \[\[fmu\]\]"):
        parse_scenario_text('[[fmu]]\nname = "a"\npath = "a.fmu"\n[bridge]\ntype = "beam"\n[run]\nstop_time = 1.0')
    with pytest.raises(ScenarioError, match=r"run.stop_time: required key is missing \(a number in s\)"):
        parse_scenario_text('[[fmu]]\nname = "a"\npath = "a.fmu"\n')


def test_default_stop_time_is_when_the_vehicle_leaves_the_bridge():
    scenario = parse_scenario_text(DEFAULT)
    assert isinstance(scenario, DomainScenario)
    opts = run_options(scenario)
    assert opts.stop_time == pytest.approx(1.0) and opts.n_steps == 1000


def test_single_fmu_system_file_is_identical_to_fmpy_simulate_fmu(tmp_path, mass_fmu):
    import fmpy

    path = tmp_path / "single.toml"
    path.write_text(f"""
name = "one mass"
[[fmu]]
name = "m"
path = "{mass_fmu}"
parameters = {{ k = 100.0, m = 2.0, x0 = 0.01, v0 = -0.2, F = 3.0, dF = -1.5 }}
[coupling]
step = 1e-3
[run]
stop_time = 1.0
""")
    scenario = load_scenario(path)
    result = Orchestrator(to_system(scenario), run_options(scenario)).run()
    ref = fmpy.simulate_fmu(str(mass_fmu), start_time=0.0, stop_time=1.0, step_size=1e-3, output_interval=1e-3,
                            start_values={"k": 100.0, "m": 2.0, "x0": 0.01, "v0": -0.2, "F": 3.0, "dF": -1.5},
                            output=["x", "v"], fmi_type="CoSimulation")
    assert len(ref) == len(result.time) == 1001
    assert np.array_equal(result.time, ref["time"])
    assert np.array_equal(result["m.x"], ref["x"])
    assert np.array_equal(result["m.v"], ref["v"])
    assert np.ptp(ref["x"]) > 1e-3  # it moved


@pytest.fixture(scope="module")
def r2_file(tmp_path_factory):
    path = tmp_path_factory.mktemp("r2") / "r2_smooth.toml"
    path.write_text(DEFAULT)
    return path


@pytest.mark.parametrize("scheme", ["jacobi", "gauss-seidel", "iterative"])
def test_r2_smooth_sprung_mass_with_vbi_run(tmp_path, r2_file, scheme, capsys, fmu_dir):
    text = r2_file.read_text().replace('scheme = "gauss-seidel"', f'scheme = "{scheme}"')
    path = tmp_path / f"r2_{scheme}.toml"
    path.write_text(text)
    out = tmp_path / "out"
    code = main(["run", str(path), "--out", str(out), "--cache", str(fmu_dir / "cache"), "--quiet"])
    assert code == 0, capsys.readouterr().err
    summary = json.loads((out / "summary.json").read_text())
    peak_mm = summary["monitors"]["mid"]["uz_min"] * 1e3
    print(f"R2 {scheme} 1 ms: peak {peak_mm:.5f} mm at {summary['monitors']['mid']['uz_min_time']:.3f} s, "
          f"reference {R2_PEAK_MM} mm: {100 * (peak_mm / R2_PEAK_MM - 1):+.3f} %")
    assert peak_mm == pytest.approx(R2_PEAK_MM, rel=5e-3)
    assert summary["monitors"]["mid"]["uz_min_time"] == pytest.approx(R2_PEAK_T, abs=5e-3)
    assert summary["steps"] == 1000
    # the minimum INTERFACE.md promises
    assert {"uz_min", "uz_max", "az_absmax"} <= set(summary["monitors"]["mid"])
    assert summary["wall_time_s"] > 0 and summary["monitors"]["mid"]["az_absmax"] > 0
    header = (out / "results.csv").read_text().splitlines()[0].split(",")
    assert header[:2] == ["time", "monitor.mid.uz"] and "contact[1].Fz" in header
    assert (out / "plot.png").is_file()


def test_fmu_cache_reuses_and_rebuilds(tmp_path, r2_file):
    cache = tmp_path / "cache"
    s1 = load_scenario(r2_file)
    sys1 = to_system(s1, cache)
    files = sorted(p.name for p in cache.glob("*.fmu"))
    mtimes = {p: p.stat().st_mtime_ns for p in cache.glob("*.fmu")}
    sys2 = to_system(load_scenario(r2_file), cache)
    assert [i.path for i in sys1.instances] == [i.path for i in sys2.instances]
    assert {p: p.stat().st_mtime_ns for p in cache.glob("*.fmu")} == mtimes
    # speed is an FMU parameter: no rebuild; the number of modes is not: a new bridge FMU
    other = r2_file.parent / "r2_other.toml"
    other.write_text(r2_file.read_text().replace("speed = 25.0", "speed = 20.0").replace("modes = 20", "modes = 10"))
    sys3 = to_system(load_scenario(other), cache)
    names3 = {i.name: i.path.name for i in sys3.instances}
    assert names3["vehicle"] in files and names3["bridge"] not in files
    assert dict(sys3.instances[0].parameters)["speed"] == 20.0


def test_run_default_writes_the_three_files(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["run", "--default"]) == 0
    out = capsys.readouterr().out
    assert "results in results/default" in out
    for name in ("results.csv", "summary.json", "plot.png"):
        assert (tmp_path / "results" / "default" / name).is_file()
    assert list((tmp_path / "fmus").glob("bridge-*.fmu")) and list((tmp_path / "fmus").glob("vehicle-*.fmu"))


def test_modes_build_and_validate_commands(tmp_path, r2_file, capsys):
    assert main(["modes", str(r2_file)]) == 0
    out = capsys.readouterr().out
    assert "4.09" in out  # f1 = 4.0915 Hz (REFERENCES.md R2)
    assert main(["build", "bridge", str(r2_file), "-o", str(tmp_path / "b")]) == 0
    assert main(["build", "vehicle", str(r2_file), "-o", str(tmp_path / "v")]) == 0
    assert list((tmp_path / "b").glob("*.fmu")) and list((tmp_path / "v").glob("*.fmu"))
    assert main(["build", str(r2_file), "--cache", str(tmp_path / "c")]) == 0
    assert len(list((tmp_path / "c").glob("*.fmu"))) == 2
    assert main(["validate", str(r2_file)]) == 0
    assert "OK - R2 smooth" in capsys.readouterr().out
    assert main(["build", "bridge", str(r2_file)]) == 2
    assert "the output folder -o is required" in capsys.readouterr().err


def test_domain_gauss_seidel_order_can_be_given(tmp_path):
    text = DEFAULT.replace('scheme = "gauss-seidel"', 'scheme = "gauss-seidel"\norder = ["bridge", "vehicle"]')
    system = to_system(parse_scenario_text(text), tmp_path / "cache")
    assert system.gauss_seidel_order == ("bridge", "vehicle")
    assert to_system(parse_scenario_text(DEFAULT), tmp_path / "cache").gauss_seidel_order == ("vehicle", "bridge")
    bad = DEFAULT.replace('scheme = "gauss-seidel"', 'scheme = "gauss-seidel"\norder = ["bridge"]')
    with pytest.raises(ScenarioError, match="coupling.order: must list every instance exactly once"):
        Orchestrator(to_system(parse_scenario_text(bad), tmp_path / "cache"), run_options(parse_scenario_text(bad)))


def test_stop_time_is_required_when_the_vehicle_never_leaves():
    text = DEFAULT.replace("start = 0.0 ", "acceleration = -40.0\nstart = 0.0 ")
    with pytest.raises(ScenarioError, match="run.stop_time: required here: the vehicle never leaves the bridge"):
        parse_scenario_text(text)
    scenario = parse_scenario_text(text.replace("[run]", "[run]\nstop_time = 0.5"))
    assert run_options(scenario).stop_time == 0.5
