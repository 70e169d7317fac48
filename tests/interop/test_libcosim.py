"""Tier 3: the bridge FMU in importers we did not write, in-process: libcosim and ecos.

Both load the FMU through their own FMI layer (libcosim: FMI Library; ecos: its own
fmi4c-based loader) in this Python process. The load case is a constant force moving
over the R2 beam at constant speed, inputs set before every step exactly as the
fmpy reference loop sets them (:func:`fmpy_history`); the midspan monitor does not
depend on the inputs after a step, so the histories must agree to round-off.
"""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

from .interop_fmus import (
    SPAN,
    STATIC_MIDSPAN_PER_N,
    MovingLoad,
    fmpy_history,
    fmpy_jacobi_history,
    max_relative_difference,
)

pytestmark = pytest.mark.integration

H = 1e-3
LOAD = MovingLoad(s0=0.0, speed=25.0, Fz=-1.0e5)
N_STEPS = int(round(SPAN / LOAD.speed / H)) + 200     # over the beam and 0.2 s of free vibration
TOLERANCE = 1e-9
SCRIPTS = Path(__file__).resolve().parents[2] / "scripts"


@pytest.fixture(scope="module")
def reference(bridge_fmu):
    return fmpy_history(bridge_fmu, H, N_STEPS, LOAD.inputs, ["monitor.mid.uz"])[:, 1]


def libcosim_history(fmu, h, n_steps, load):
    """Midspan deflection at t_0 .. t_N, with the inputs of t_n overridden before step n."""
    from libcosimpy.CosimEnums import CosimExecutionState
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimManipulator import CosimManipulator
    from libcosimpy.CosimObserver import CosimObserver
    from libcosimpy.CosimSlave import CosimLocalSlave

    log_output_level(CosimLogLevel.WARNING)
    execution = CosimExecution.from_step_size(step_size=int(round(h * 1e9)))    # libcosim time: ns
    bridge = execution.add_local_slave(local_slave=CosimLocalSlave(fmu_path=str(fmu), instance_name="bridge"))
    vr = {v.name.decode(): v.reference for v in execution.slave_variables(bridge)}
    override = CosimManipulator.create_override()
    execution.add_manipulator(manipulator=override)
    observer = CosimObserver.create_last_value()
    execution.add_observer(observer=observer)
    names = list(load.inputs(0.0))
    refs = [vr[n] for n in names]
    mid = vr["monitor.mid.uz"]
    history = np.zeros(n_steps + 1)     # q = 0 at t_0
    for n in range(n_steps):
        values = load.inputs(n * h)
        assert override.slave_real_values(bridge, refs, [values[k] for k in names])
        assert execution.step()
        history[n + 1] = observer.last_real_values(bridge, [mid])[0]
    status = execution.status()
    assert status.current_time == n_steps * int(round(h * 1e9))
    assert status.state != CosimExecutionState.ERROR.value
    return history


def ecos_history(fmu, h, n_steps, load):
    from ecospy import EcosLib, EcosSimulation, EcosSimulationStructure

    EcosLib.set_log_level("warn")
    structure = EcosSimulationStructure()
    structure.add_model("bridge", str(fmu))
    sim = EcosSimulation(structure=structure, step_size=h)
    history = np.zeros(n_steps + 1)
    try:
        sim.init()
        for n in range(n_steps):
            for name, value in load.inputs(n * h).items():
                sim.set_real(f"bridge::{name}", value)
            sim.step()
            history[n + 1] = sim.get_real("bridge::monitor.mid.uz")
        assert sim.get_time() == pytest.approx(n_steps * h, abs=1e-9)
        sim.terminate()
    finally:
        sim.free()
    return history


def check_against_reference(history, reference):
    assert history.shape == reference.shape
    # the load case is what we think it is: 100 kN at alpha = v / (2 f1 L) = 0.12, DAF about 1.1 (R1)
    assert 1.05 < reference.min() / (LOAD.Fz * STATIC_MIDSPAN_PER_N) < 1.15
    rel = max_relative_difference(history, reference)
    print(f"max relative difference to fmpy over {reference.size} samples: {rel:.3g}")
    assert rel <= TOLERANCE


def test_libcosim_runs_the_bridge_fmu_like_fmpy(bridge_fmu, reference):
    pytest.importorskip("libcosimpy", reason="libcosimpy (PyPI) is not installed: pip install libcosimpy")
    check_against_reference(libcosim_history(bridge_fmu, H, N_STEPS, LOAD), reference)


def test_ecos_runs_the_bridge_fmu_like_fmpy(bridge_fmu, reference):
    try:
        import ecospy  # noqa: F401 - importing loads libecosc.so, which needs libtbb.so.12
    except ImportError:
        pytest.skip("ecospy (PyPI) is not installed: pip install ecospy")
    except OSError as exc:
        pytest.skip(f"ecospy cannot load its native library ({exc}); install the Debian package libtbb12")
    check_against_reference(ecos_history(bridge_fmu, H, N_STEPS, LOAD), reference)


# -- the worked example of docs/fmu_guide.md: vehicle and bridge coupled in libcosim ----

R2_SCENARIO = """
name = "R2 smooth: sprung mass on a simply supported beam"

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
speed = 25.0
start = 0.0
mass = 5750.0
stiffness = 1.595e6
"""
R2_PEAK, R2_PEAK_TIME = -0.41855e-3, 0.436      # m, s (../shared/REFERENCES.md R2, smooth road)


def load_script(name):
    spec = importlib.util.spec_from_file_location(name, SCRIPTS / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def r2_fmus(tmp_path_factory):
    folder = tmp_path_factory.mktemp("r2")
    (folder / "r2.toml").write_text(R2_SCENARIO)
    build = load_script("build_fmus")
    assert build.main([str(folder / "r2.toml"), "-o", str(folder / "fmus")]) == 0
    return folder / "fmus" / "VbiBridge.fmu", folder / "fmus" / "VbiVehicle.fmu"


def test_worked_example_r2_in_libcosim(r2_fmus, tmp_path, capsys):
    pytest.importorskip("libcosimpy", reason="libcosimpy (PyPI) is not installed: pip install libcosimpy")
    example = load_script("libcosim_example")
    bridge, vehicle = r2_fmus
    csv = tmp_path / "r2.csv"
    assert example.main([str(bridge), str(vehicle), "--step", "1e-3", "--stop", "1.0", "--csv", str(csv)]) == 0
    assert "bridge.monitor.mid.uz: min -0.00041" in capsys.readouterr().out
    data = np.genfromtxt(csv, delimiter=",", names=True, deletechars="")
    assert data.dtype.names[0] == "time" and data["time"][-1] == pytest.approx(1.0)
    mid = data["bridge.monitor.mid.uz"]

    peak, t_peak = mid.min(), data["time"][mid.argmin()]
    print(f"libcosim R2: peak {peak * 1e3:.5f} mm at {t_peak:.3f} s (R2 -0.41855 mm at 0.436 s)")
    assert peak == pytest.approx(R2_PEAK, rel=5e-3)
    assert t_peak == pytest.approx(R2_PEAK_TIME, abs=3e-3)
    assert np.allclose(data["vehicle.contact[1].Fz"][:5], -5750.0 * 9.81, rtol=1e-3)    # starts in equilibrium

    replay = fmpy_jacobi_history(bridge, vehicle, 1e-3, 1000)
    rel = max_relative_difference(mid, replay)
    print(f"libcosim vs the same Jacobi scheme under fmpy: max relative difference {rel:.3g}")
    assert rel <= TOLERANCE


def test_build_fmus_reports_every_problem(tmp_path, capsys):
    bad = R2_SCENARIO.replace("mass = 5750.0", "mass = -5750.0").replace("modes = 20", "modes = 0")
    (tmp_path / "bad.toml").write_text(bad)
    assert load_script("build_fmus").main([str(tmp_path / "bad.toml"), "-o", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "bridge.modes" in err and "vehicle.mass" in err
    assert not list(tmp_path.glob("*.fmu"))


def test_guide_shows_the_tested_scenario():
    """docs/fmu_guide.md's r2.toml is the scenario the worked example above runs."""
    import re

    guide = (Path(__file__).resolve().parents[2] / "docs" / "fmu_guide.md").read_text(encoding="utf-8")
    block = re.search(r"with `r2.toml`:\n\n```toml\n(.*?)```", guide, re.S)
    assert block and block.group(1).strip() == R2_SCENARIO.strip()
    assert "python scripts/libcosim_example.py fmus/VbiBridge.fmu fmus/VbiVehicle.fmu --step 1e-3 --stop 1.0" in guide
