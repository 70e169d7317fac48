"""Tier 3: SSP 1.0 export of a scenario (orchestrator/ssp.py, vbi export-ssp), read by fmpy, run by libcosim and
by our master.

The system is R2's smooth sprung mass (../shared/REFERENCES.md) with the scheme
libcosim's fixed-step algorithm uses: Jacobi, inputs held over the step
(extrapolation order 0, so the bridge's dFz is 0).
"""

from __future__ import annotations

import importlib.util
import zipfile
from pathlib import Path
from xml.etree import ElementTree as ET

import numpy as np
import pytest

from orchestrator.cli.main import main as vbi_main

from .interop_fmus import fmpy_jacobi_history, max_relative_difference

pytestmark = pytest.mark.integration

R2_PEAK, R2_PEAK_TIME = -0.41855e-3, 0.436      # m, s (R2 smooth road)
SCENARIO = """
name = "R2 smooth, Jacobi"

[bridge]
type = "beam"
spans = [25.0]
EI = 4.865350e10
mass_per_length = 18358.0
elements_per_span = 40
modes = 20

[[bridge.monitor]]
name = "mid"
s = 12.5

[vehicle]
type = "sprung_mass"
speed = {speed}
start = 0.0
mass = 5750.0
stiffness = 1.595e6

[coupling]
step = 1e-3
scheme = "jacobi"
extrapolation = 0

[run]
stop_time = 1.0
"""


@pytest.fixture(scope="module")
def ssp(tmp_path_factory):
    from orchestrator.ssp import package as module
    return module


@pytest.fixture(scope="module")
def r2(tmp_path_factory, ssp):
    """(scenario file, SSP package, FMU cache) of R2 at 25 m/s."""
    folder = tmp_path_factory.mktemp("ssp")
    scenario = folder / "r2.toml"
    scenario.write_text(SCENARIO.format(speed=25.0))
    cache = folder / "cache"
    package = ssp.export_ssp(scenario, folder / "r2.ssp", cache)
    return scenario, package, cache


@pytest.fixture(scope="module")
def vbi_run(r2):
    """`vbi run` of the scenario file (the Python API of the CLI's run command)."""
    import orchestrator as vbi

    scenario, _, cache = r2
    sc = vbi.load_scenario(scenario)
    return vbi.Orchestrator(vbi.to_system(sc, cache), vbi.run_options(sc)).run()


def libcosim_midspan(package):
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_ssp_file(ssp_path=str(package))      # step from the OSP annotation
    bridge = execution.slave_index_from_instance_name("bridge")
    vehicle = execution.slave_index_from_instance_name("vehicle")
    vb = {v.name.decode(): v.reference for v in execution.slave_variables(bridge)}
    vv = {v.name.decode(): v.reference for v in execution.slave_variables(vehicle)}
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    mid, s = np.empty(1000), np.empty(1000)
    for n in range(1000):
        assert execution.step()
        mid[n] = observer.last_real_values(bridge, [vb["monitor.mid.uz"]])[0]
        s[n] = observer.last_real_values(vehicle, [vv["contact[1].s"]])[0]
    assert execution.status().current_time == 1_000_000_000        # 1000 steps of 1 ms: the step came through
    return mid, s


def test_package_layout_and_fmpy_reads_it(r2):
    from fmpy.ssp.ssd import read_ssd

    _, package, _ = r2
    with zipfile.ZipFile(package) as z:
        assert sorted(z.namelist()) == ["SystemStructure.ssd", "resources/bridge.fmu", "resources/vehicle.fmu"]
        root = ET.fromstring(z.read("SystemStructure.ssd"))
    ssd = read_ssd(str(package), validate=True)          # fmpy checks it against the SSP 1.0 schema
    assert ssd.version == "1.0"
    components = {e.name: e for e in ssd.system.elements}
    assert set(components) == {"bridge", "vehicle"}
    pairs = {(c.startElement, c.startConnector, c.endElement, c.endConnector) for c in ssd.system.connections}
    assert pairs == {("vehicle", f"contact[1].{p}", "bridge", f"contact[1].{p}") for p in ("s", "v", "a", "Fz")} | \
                    {("bridge", f"contact[1].{p}", "vehicle", f"contact[1].{p}") for p in ("uz", "duz", "dduz")}
    kinds = {c.name: c.kind for c in components["bridge"].connectors}
    assert kinds["contact[1].dFz"] == "input" and kinds["monitor.mid.uz"] == "output"
    params = {p.name: p.value for b in components["vehicle"].parameterBindings for s in b.parameterValues
              for p in s.parameters}
    assert float(params["speed"]) == 25.0 and float(params["start"]) == 0.0
    assert {u.name for u in ssd.units} >= {"m", "m/s", "m/s2", "N", "N/s"}
    ns = {"ssd": "http://ssp-standard.org/SSP1/SystemStructureDescription"}
    de = root.find("ssd:DefaultExperiment", ns)
    assert float(de.get("startTime")) == 0.0 and float(de.get("stopTime")) == 1.0


def test_fmpy_simulates_the_package(r2):
    """fmpy's own SSP simulator (a plain Jacobi loop whose connectors start at 0) runs it too."""
    from fmpy.ssp.simulation import simulate_ssp

    _, package, _ = r2
    rows = simulate_ssp(str(package), stop_time=1.0, step_size=1e-3)
    mid = rows["bridge.monitor.mid.uz"]
    print(f"SSP in fmpy.ssp: peak {mid.min() * 1e3:.5f} mm (R2 -0.41855 mm)")
    assert mid.min() == pytest.approx(R2_PEAK, rel=5e-3)
    assert rows["time"][mid.argmin()] == pytest.approx(R2_PEAK_TIME, abs=3e-3)


def test_our_master_runs_the_package_like_the_scenario(ssp, r2, vbi_run, tmp_path):
    _, package, _ = r2
    assert vbi_main(["run", str(package), "--out", str(tmp_path / "out"), "-q"]) == 0
    header = (tmp_path / "out" / "results.csv").read_text().splitlines()[0].split(",")
    assert header[0] == "time" and "monitor.mid.uz" in header and "contact[1].Fz" in header
    result = ssp.run_ssp(package)
    assert np.array_equal(result.time, vbi_run.time)
    for column in ("monitor.mid.uz", "monitor.mid.az", "contact[1].Fz", "contact[1].uz"):
        assert np.array_equal(result[column], vbi_run[column]), column


def test_libcosim_runs_the_package(r2, vbi_run):
    pytest.importorskip("libcosimpy", reason="libcosimpy (PyPI) is not installed: pip install libcosimpy")
    _, package, _ = r2
    mid, s = libcosim_midspan(package)
    assert s[-1] == pytest.approx(25.0, rel=1e-12)          # the vehicle's speed parameter reached it
    peak, t_peak = mid.min(), 1e-3 * (mid.argmin() + 1)
    print(f"SSP in libcosim: peak {peak * 1e3:.5f} mm at {t_peak:.3f} s (R2 -0.41855 mm at 0.436 s)")
    assert peak == pytest.approx(R2_PEAK, rel=5e-3) and t_peak == pytest.approx(R2_PEAK_TIME, abs=3e-3)

    with zipfile.ZipFile(package) as z:        # the same FMUs, the same Jacobi scheme, under fmpy
        z.extractall(package.parent / "unpacked")
    replay = fmpy_jacobi_history(package.parent / "unpacked/resources/bridge.fmu",
                                 package.parent / "unpacked/resources/vehicle.fmu", 1e-3, 1000)
    rel_replay = max_relative_difference(mid, replay)
    ours = vbi_run["monitor.mid.uz"][1:]
    rel_ours = max_relative_difference(mid, ours)
    print(f"libcosim vs its scheme under fmpy: {rel_replay:.3g}; vs vbi run (jacobi, order 0): {rel_ours:.3g}")
    assert rel_replay <= 1e-9
    # libcosim reads the bridge's contact outputs right after the step, before the new s arrives
    # (our master settles the feedthrough first): an O(v h) lag, 4.4e-5 of the peak here
    assert rel_ours <= 1e-4


def test_libcosim_equals_vbi_run_to_1e_6(r2, vbi_run):
    pytest.importorskip("libcosimpy", reason="libcosimpy (PyPI) is not installed: pip install libcosimpy")
    mid, _ = libcosim_midspan(r2[1])
    assert max_relative_difference(mid, vbi_run["monitor.mid.uz"][1:]) <= 1e-6


def test_parameter_values_in_the_package_reach_the_fmu(ssp, r2, tmp_path):
    """A cached vehicle FMU built at 25 m/s, run at 20 m/s through the package's ParameterSet."""
    pytest.importorskip("libcosimpy", reason="libcosimpy (PyPI) is not installed: pip install libcosimpy")
    _, _, cache = r2
    scenario = tmp_path / "r2_20.toml"
    scenario.write_text(SCENARIO.format(speed=20.0))
    package = ssp.export_ssp(scenario, tmp_path / "r2_20.ssp", cache)
    with zipfile.ZipFile(package) as z:
        md = ET.fromstring(zipfile.ZipFile(z.open("resources/vehicle.fmu")).read("modelDescription.xml"))
    speed = next(sv for sv in md.iter("ScalarVariable") if sv.get("name") == "speed")
    assert float(speed.find("Real").get("start")) == 25.0       # the FMU's own default
    _, s = libcosim_midspan(package)
    assert s[-1] == pytest.approx(20.0, rel=1e-12)             # 1 s at the package's 20 m/s


def test_export_of_a_bad_scenario_lists_every_problem(ssp, tmp_path, capsys):
    bad = SCENARIO.format(speed=25.0).replace('scheme = "jacobi"', 'scheme = "sideways"').replace(
        "mass = 5750.0", "mass = -1.0")
    (tmp_path / "bad.toml").write_text(bad)
    assert vbi_main(["export-ssp", str(tmp_path / "bad.toml"), "-o", str(tmp_path / "bad.ssp")]) == 2
    err = capsys.readouterr().err
    assert "coupling.scheme" in err and "vehicle.mass" in err
    assert not (tmp_path / "bad.ssp").exists()


def test_the_r2_scenario_file_round_trips(ssp, tmp_path):
    """scenarios/b1_r2_smooth.toml as committed (Gauss-Seidel, order 1, dFz from the master)."""
    import orchestrator as vbi

    scenario = Path(__file__).resolve().parents[2] / "scenarios" / "b1_r2_smooth.toml"
    if not scenario.is_file():
        pytest.skip(f"{scenario} is not in this checkout")
    package = ssp.export_ssp(scenario, tmp_path / "b1.ssp", tmp_path / "cache")
    from fmpy.ssp.ssd import read_ssd
    read_ssd(str(package), validate=True)
    sc = vbi.load_scenario(scenario)
    expected = vbi.Orchestrator(vbi.to_system(sc, tmp_path / "cache"), vbi.run_options(sc)).run()
    got = ssp.run_ssp(package)
    assert np.array_equal(got.time, expected.time)
    assert np.array_equal(got["monitor.mid.uz"], expected["monitor.mid.uz"])
    assert got["monitor.mid.uz"].min() == pytest.approx(R2_PEAK, rel=5e-3)
    if importlib.util.find_spec("libcosimpy") is not None:
        mid, _ = libcosim_midspan(package)      # libcosim runs its own Jacobi on the same package
        assert mid.min() == pytest.approx(R2_PEAK, rel=5e-3)
