"""The native bridge FMU as an FMU: state save/restore bit for bit, serialisation into
another instance, fmpy validation, dynamic dependencies, the model file's checks, the
source FMU rebuilt from sources/, refused calls with their messages."""

from __future__ import annotations

import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from bridge_native_lib import STEPS, Slave, build_pair, build_pair_from_npz, n_contacts, regimes_npz, scripted_inputs

from bridge_fmu.routes.modal.native_data import read_bridge_model

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def pair(tmp_path_factory):
    npz, ports = regimes_npz(3)
    return build_pair_from_npz(npz, ports, tmp_path_factory.mktemp("pair"))


def _steps(slave, n0, n1, t):
    rows = []
    for n in range(n0, n1):
        h = STEPS[n % len(STEPS)]
        slave.set(scripted_inputs(n, n_contacts(slave), t))
        slave.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        rows.append(slave.get(slave.outputs))
        t += h
    return np.array(rows), t


def test_state_restore_and_deserialise_are_bit_identical(pair):
    nat, _ = pair
    a = Slave(nat, "a")
    b = Slave(nat, "b")
    try:
        _, t = _steps(a, 0, 37, 0.0)
        state = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(state)
        first, _ = _steps(a, 37, 90, t)
        a.fmu.setFMUstate(state)
        again, _ = _steps(a, 37, 90, t)
        # into another instance, through the serialised bytes
        state_b = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(state_b)
        other, _ = _steps(b, 37, 90, t)
        a.fmu.freeFMUstate(state)
        b.fmu.freeFMUstate(state_b)
    finally:
        a.close()
        b.close()
    assert first.tobytes() == again.tobytes()
    assert first.tobytes() == other.tobytes()
    assert np.abs(first).max() > 0


def test_validate_fmu_finds_nothing_and_no_libpython(pair, tmp_path):
    from fmpy.validation import validate_fmu

    nat, _ = pair
    assert validate_fmu(str(nat)) == []
    if shutil.which("readelf") is None:
        pytest.skip("readelf not on PATH (binutils)")
    with zipfile.ZipFile(nat) as z:
        z.extract("binaries/linux64/VbiBridge.so", tmp_path)
    out = subprocess.run(["readelf", "-d", str(tmp_path / "binaries/linux64/VbiBridge.so")], capture_output=True,
                         text=True, check=True).stdout
    needed = [line.split("[")[1].rstrip("]") for line in out.splitlines() if "(NEEDED)" in line]
    assert needed and not [n for n in needed if "python" in n], needed
    assert set(needed) <= {"libm.so.6", "libc.so.6"}


def test_model_description_matches_the_pythonfmu_fmu(tmp_path):
    """Names, order, value references, units, causality, ModelStructure; canInterpolateInputs."""
    from fmpy import read_model_description

    nat, py = build_pair("two_paths_damped", tmp_path)
    a, b = read_model_description(str(nat)), read_model_description(str(py))
    key = lambda v: (v.name, v.valueReference, v.causality, v.variability, v.unit,  # noqa: E731
                     None if v.start is None else float(v.start))
    assert [key(v) for v in a.modelVariables] == [key(v) for v in b.modelVariables]
    for part in ("outputs", "initialUnknowns"):
        ua, ub = getattr(a, part), getattr(b, part)
        assert [(u.variable.name, [d.name for d in u.dependencies]) for u in ua] == \
               [(u.variable.name, [d.name for d in u.dependencies]) for u in ub]
    assert a.coSimulation.canInterpolateInputs and not a.coSimulation.needsExecutionTool
    assert a.coSimulation.canGetAndSetFMUstate and a.coSimulation.canSerializeFMUstate
    with zipfile.ZipFile(nat) as z:
        names = set(z.namelist())
        model = read_bridge_model(z.read("resources/bridge_model.bin"))
    assert model["guid"] == a.guid
    assert {"sources/buildDescription.xml", "sources/fmi2Functions.c", "sources/bridge_model.c",
            "sources/vbi_model.h", "sources/fmi2Functions.h"} <= names


def test_source_fmu_rebuilt_from_sources_gives_identical_results(pair, tmp_path):
    """Delete binaries/, compile sources/ with fmpy's helper (CMake), run the same loop."""
    pytest.importorskip("fmpy.build")
    if shutil.which("cmake") is None:
        pytest.skip("cmake not on PATH (fmpy's source-FMU build uses it)")
    from fmpy import extract
    from fmpy.build import build_platform_binary

    nat, _ = pair
    unzipped = Path(extract(str(nat), unzipdir=str(tmp_path / "src_fmu")))
    shutil.rmtree(unzipped / "binaries")
    (tmp_path / "cmake_build").mkdir()
    build_platform_binary(unzipped, build_dir=tmp_path / "cmake_build")
    assert (unzipped / "binaries/linux64/VbiBridge.so").is_file()
    rebuilt = tmp_path / "Rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for f in sorted(unzipped.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(unzipped).as_posix())
    runs = []
    for fmu in (nat, rebuilt):
        s = Slave(fmu)
        try:
            runs.append(_steps(s, 0, 120, 0.0)[0])
        finally:
            s.close()
    assert runs[0].tobytes() == runs[1].tobytes()


def test_refused_calls_say_why_and_change_nothing(pair):
    """A NaN input, a zero step, an unknown value reference and a set output are refused
    with fmi2Error; the instance goes on unchanged (outputs bit-identical to a clean run)."""
    from fmpy.fmi1 import FMICallException

    nat, _ = pair
    a, b = Slave(nat, "clean"), Slave(nat, "poked")
    try:
        inputs = scripted_inputs(0, n_contacts(a), 0.3)
        a.set(inputs)
        b.set(inputs)
        for call in (lambda: b.fmu.setReal([b.vr["contact[1].Fz"]], [float("nan")]),
                     lambda: b.fmu.setReal([b.vr["contact[2].v"]], [float("inf")]),
                     lambda: b.fmu.setReal([b.vr["contact[1].uz"]], [1.0]),
                     lambda: b.fmu.setReal([9999], [1.0]),
                     lambda: b.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=0.0),
                     lambda: b.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=-1e-3),
                     lambda: b.fmu.doStep(currentCommunicationPoint=float("nan"), communicationStepSize=1e-3),
                     lambda: b.fmu.enterInitializationMode()):
            with pytest.raises(FMICallException):
                call()
        for s in (a, b):
            s.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=1e-3)
        assert np.array(a.get(a.outputs)).tobytes() == np.array(b.get(b.outputs)).tobytes()
    finally:
        a.close()
        b.close()
