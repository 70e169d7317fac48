"""An FMU error or a non-finite interface value stops the run; results so far stay on disk."""

import csv
import json

import numpy as np
import pytest

from orchestrator.cosim.fmi.adapter import FmiCallError
from orchestrator.cosim.runner import Orchestrator, RunOptions
from orchestrator.cosim.system import Connection, FmuInstance, System
from vbi_common.errors import SimulationError


def _system(fail_fmu, gain_fmu, mode):
    return System(
        instances=(FmuInstance("clock", fail_fmu, {"fail_at": 0.5, "mode": float(mode)}),
                   FmuInstance("gain", gain_fmu, {"k": 2.0})),
        connections=(Connection("clock.y", "gain.u"),),
    )


# pythonfmu 0.7.0 cannot return fmi2Error itself: a False from do_step gives fmi2Discard,
# an exception fmi2Fatal. Both are error statuses (worse than fmi2Warning) to the master.
# The exception path is not tested here: pythonfmu 0.7.0's wrapper corrupts the heap of
# the host process when a slave raises (a segfault in a later garbage collection).
@pytest.mark.parametrize("scheme,mode,status", [("jacobi", 0, "fmi2Discard"), ("gauss-seidel", 0, "fmi2Discard"),
                                                ("iterative", 0, "fmi2Discard")])
def test_fmu_error_at_half_a_second_keeps_partial_results(fail_fmu, gain_fmu, tmp_path, scheme, mode, status):
    out = tmp_path / "out"
    opts = RunOptions(step=0.01, stop_time=1.0, scheme=scheme, output_dir=out, plot=False)
    with pytest.raises(FmiCallError) as info:
        Orchestrator(_system(fail_fmu, gain_fmu, mode), opts).run()
    err = info.value
    assert err.time == pytest.approx(0.5)
    assert err.fmu == "clock"
    assert err.function == "fmi2DoStep"
    assert err.status == status
    assert str(err).startswith(f"t = 0.5 s, FMU 'clock', in fmi2DoStep: fmi2DoStep returned {status}")
    assert err.results_path == str(out)
    with open(out / "results.csv") as f:
        rows = list(csv.reader(f))
    assert rows[0][0] == "time"
    times = np.array([float(r[0]) for r in rows[1:]])
    assert times[0] == 0.0 and times[-1] == pytest.approx(0.5)
    assert len(times) == 51
    summary = json.loads((out / "summary.json").read_text())
    assert summary["completed"] is False
    assert status in summary["error"]
    assert summary["steps"] == 50
    assert err.result.time[-1] == pytest.approx(0.5)
    # gain.y = 2 clock.y, recorded after each settle
    assert np.allclose(err.result["gain.y"], 2 * err.result["clock.y"])


def test_nan_on_an_interface_names_time_fmu_and_variable(fail_fmu, gain_fmu, tmp_path):
    opts = RunOptions(step=0.01, stop_time=1.0, output_dir=tmp_path, plot=False)
    with pytest.raises(SimulationError) as info:
        Orchestrator(_system(fail_fmu, gain_fmu, 1), opts).run()
    err = info.value
    assert (err.time, err.fmu, err.variable) == (pytest.approx(0.51), "clock", "y")
    assert "non-finite interface value nan" in str(err)
    assert (tmp_path / "results.csv").is_file()
    assert err.result.time[-1] == pytest.approx(0.5)


def _declare_can_interpolate_inputs(src, dest):
    """Copy an FMU, declaring canInterpolateInputs in its model description."""
    import zipfile

    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dest, "w", zipfile.ZIP_DEFLATED) as zout:
        for info in zin.infolist():
            data = zin.read(info.filename)
            if info.filename == "modelDescription.xml":
                assert b'canInterpolateInputs="false"' in data
                data = data.replace(b'canInterpolateInputs="false"', b'canInterpolateInputs="true"', 1)
            zout.writestr(info, data)
    return dest


def test_slopes_go_through_set_real_input_derivatives_when_an_fmu_can_interpolate(gain_fmu, tmp_path):
    # pythonfmu 0.7.0 answers fmi2SetRealInputDerivatives with an error, which shows that
    # the master took this path for an FMU that declares canInterpolateInputs
    interp = _declare_can_interpolate_inputs(gain_fmu, tmp_path / "Interp.fmu")
    system = System(instances=(FmuInstance("a", gain_fmu), FmuInstance("b", interp)),
                    connections=(Connection("a.y", "b.u", extrapolation=1),))
    with pytest.raises(FmiCallError) as info:
        Orchestrator(system, RunOptions(step=0.01, stop_time=0.1)).run()
    assert (info.value.fmu, info.value.function) == ("b", "fmi2SetRealInputDerivatives")
    # a connection sampled at t_n passes no slope, so the same FMU runs
    system = System(system.instances, (Connection("a.y", "b.u", sample="start"),))
    assert Orchestrator(system, RunOptions(step=0.01, stop_time=0.1)).run().steps == 10
