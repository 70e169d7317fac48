"""fmi2DoStep starts at the instance's time (vbi_common/native/fmi2/fmi2Functions.c).

The wrapper refuses a currentCommunicationPoint that is not the instance's time (the
setup experiment's startTime, then the end of each successful step, or the time of the
FMU state set) beyond round-off, with fmi2Error and a message naming both times, and
changes nothing when it does. Checked with the toy model in C (also under valgrind
memcheck when it is installed) and, through fmpy, on a native bridge FMU and a native
vehicle FMU: a step from a wrong time is refused, the right one accepted, and after a
get/set FMU state rollback (and a deserialised state) the saved time is the one accepted
and the re-run is bit for bit the first one.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np
import pytest
from bridge_native_lib import regimes_npz, scripted_inputs
from vehicle_native_cases import CASES, bridge_inputs

from vbi_common.native.build_native import WRAPPER_DIR, find_compiler

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the native FMUs cannot be built")]

C_DIR = Path(__file__).resolve().parent / "c"
ERROR = 3  # fmi2Error


def test_wrapper_time_check_with_the_toy_model(tmp_path, tmp_path_factory):
    """The wrapper's and the toy model's objects are those of test_native_c_units (one compile a session)."""
    from tests.native.c_objects import PIC_FLAGS, compile_objects, link, session_folder

    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    sources = [C_DIR / "test_wrapper_time.c", C_DIR / "toy_model.c", *sorted(WRAPPER_DIR.glob("*.c"))]
    exe = link(cc, compile_objects(cc, PIC_FLAGS, [WRAPPER_DIR], sources, session_folder(tmp_path_factory)),
               tmp_path / "test_wrapper_time")
    run = [str(exe)]
    if shutil.which("valgrind"):
        run = ["valgrind", "-q", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite"] + run
    proc = subprocess.run(run, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip().endswith("ok (0 failures)")


class Instance:
    """An fmpy FMU2Slave, initialised at t0. Its messages reach fmpy's default logger, which
    prints them ("[ERROR] fmi2DoStep: ..."): read through pytest's capfd. (A logger of its own
    would need fmpy.logging.addLoggerProxy, whose one Python logger per process would then take
    the messages of every later FMU in the process, which other tests read from stdout.)"""

    def __init__(self, fmu: Path, t0: float, capfd, name: str = "inst"):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.capfd = capfd
        md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.outputs = [v.name for v in md.modelVariables if v.causality == "output" and v.type == "Real"]
        self.dir = extract(str(fmu), unzipdir=tempfile.mkdtemp(prefix="step_time_"))
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir, modelIdentifier=md.coSimulation.modelIdentifier,
                             instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=t0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, values: dict) -> None:
        self.fmu.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    def get(self) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in self.outputs]))

    def time(self) -> float:
        return self.fmu.getRealStatus(2)   # fmi2LastSuccessfulTime

    def refused(self, t: float, h: float, expected: float) -> None:
        """A step from t is refused with fmi2Error naming t and the instance's time, which
        is `expected` up to round-off (the FMU's t + h against the master's t0 + n h)."""
        from fmpy.fmi1 import FMICallException

        now = self.time()
        assert abs(now - expected) <= 1e-14 * max(1.0, abs(expected)), (now, expected)
        before = self.get()
        self.capfd.readouterr()
        with pytest.raises(FMICallException) as err:
            self.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        assert err.value.status == ERROR
        text = self.capfd.readouterr().out
        assert f"[ERROR] fmi2DoStep: currentCommunicationPoint = {t:.17g}, but the FMU is at t = {now:.17g} " \
            in text, text
        assert self.get().tobytes() == before.tobytes() and self.time() == now   # refused: nothing changed

    def close(self) -> None:
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def drive(inst: Instance, inputs, n0: int, n1: int, t0: float, h: float) -> np.ndarray:
    """Steps n0 .. n1-1 from t0 + n h (a master that forms its times, never accumulates)."""
    rows = []
    for n in range(n0, n1):
        t = t0 + n * h
        inst.set(inputs(n, t))
        inst.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        rows.append(inst.get())
    return np.array(rows)


def check_time_and_rollback(fmu: Path, inputs, t0: float, h: float, capfd) -> None:
    a = Instance(fmu, t0, capfd, "a")
    b = Instance(fmu, t0, capfd, "b")
    try:
        a.set(inputs(0, t0))
        # the first step: from startTime only
        a.refused(t0 + h, h, t0)
        a.refused(t0 - h, h, t0)
        a.refused(t0 + 1e-9, h, t0)
        drive(a, inputs, 0, 10, t0, h)
        t10 = t0 + 10 * h
        # the FMU's time is its own t + h (0.010000000000000002 for the bridge), the master's
        # t0 + 10 h (0.01): round-off, which the steps from t10 below are accepted with.
        # A repeated, skipped or shifted step is refused; the instance goes on unchanged
        a.refused(t0 + 9 * h, h, t10)
        a.refused(t0 + 11 * h, h, t10)
        a.refused(t10 * (1 + 1e-10) + 1e-12, h, t10)
        # rollback: the saved state's time is where the re-run starts
        state = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(state)
        first = drive(a, inputs, 10, 30, t0, h)
        a.fmu.setFMUstate(state)
        a.refused(t0 + 30 * h, h, t10)
        again = drive(a, inputs, 10, 30, t0, h)
        assert again.tobytes() == first.tobytes()
        # a step size other than the first run's after the rollback, then back again
        a.fmu.setFMUstate(state)
        a.set(inputs(10, t10))
        a.fmu.doStep(currentCommunicationPoint=t10, communicationStepSize=h / 2)
        a.refused(t10, h / 2, t10 + h / 2)
        a.fmu.setFMUstate(state)
        assert drive(a, inputs, 10, 30, t0, h).tobytes() == first.tobytes()
        a.fmu.freeFMUstate(state)
        # another instance, still at its start, takes the deserialised state's time
        other = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(other)
        b.refused(t0, h, t10)
        assert drive(b, inputs, 10, 30, t0, h).tobytes() == first.tobytes()
        b.fmu.freeFMUstate(other)
    finally:
        a.close()
        b.close()


def test_native_bridge_fmu_steps_from_its_time_only(tmp_path, capfd):
    from bridge_fmu.routes.modal.native_fmu import build_native_bridge_fmu
    from vbi_common.packaging.pythonfmu_build import DefaultExperiment

    npz, ports = regimes_npz(3)
    fmu = build_native_bridge_fmu(tmp_path / "native", ports, npz, "time check", DefaultExperiment())
    check_time_and_rollback(fmu, lambda n, t: scripted_inputs(n, 3, t), 0.0, 1e-3, capfd)


def test_native_vehicle_fmu_steps_from_its_time_only(tmp_path, capfd):
    from vehicle_fmu.build import build_vehicle_fmu
    from vehicle_fmu.spec.vehicle import load_vehicle

    spec = load_vehicle(CASES["quarter_car_iso"])
    fmu = build_vehicle_fmu(spec, tmp_path / "vehicle_native.fmu")
    u = bridge_inputs(spec.n_contacts)
    t0 = 0.25

    def inputs(n, t):
        x = u(t - t0)
        return {f"contact[{j + 1}].{w}": float(x[w][j]) for j in range(spec.n_contacts) for w in x}
    check_time_and_rollback(fmu, inputs, t0, 2e-3, capfd)

