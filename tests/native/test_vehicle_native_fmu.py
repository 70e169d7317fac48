"""Tier 3: the native vehicle FMU against the pythonfmu one, both run under fmpy.

Every vehicle type, built with both backends and driven with the same scripted bridge
deflections (and the lift-off case of tests/vehicle without them), agrees to 1e-10
relative L2 on every output; FMU states are saved and restored bit for bit; the
binary needs no Python; broken model data is refused with a message.
"""

import shutil
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract
from fmpy.validation import validate_fmu
from vehicle_native_cases import CASES, bridge_inputs

from vbi_common.native.build_native import find_compiler
from vehicle_fmu.build import build_vehicle_fmu, vehicle_build_key
from vehicle_fmu.spec.vehicle import load_vehicle

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "vehicle"))
from vehicle_fmu_runner import FmuInstance, run_fmu  # noqa: E402  (the tests/vehicle helper)

pytestmark = [pytest.mark.integration,
              pytest.mark.skipif(find_compiler() is None, reason="no C compiler: the native FMU cannot be built")]

H, T_END = 2e-3, 0.5
#: Shorter runs for the Hertz wheel-rail contacts (22 substeps a step in the pythonfmu FMU): 0.1 s, 50 steps.
T_END_OF = {"rail_car_hertz": 0.1, "train": 0.1, "rail_car_sides": 0.1}


#: The cases whose FMUs are compared output by output by default: the FMU glue of the lift-off flag, the
#: longitudinal outputs of braking, the left and right wheels and a train's contacts. Every case's dynamics
#: are held to the Python runtime by test_vehicle_native_core.py; the other cases run here with --run-slow.
FMU_CASES = ("quarter_car_lift", "moving_force_braking", "truck_sides", "train")


class Built(dict):
    """``case -> (spec, native FMU, pythonfmu FMU)``, each pair built when a test first asks for it."""

    def __init__(self, folder: Path):
        super().__init__()
        self.folder = folder

    def __missing__(self, name: str):
        spec = load_vehicle(CASES[name])
        self[name] = (spec, build_vehicle_fmu(spec, self.folder / f"{name}_native.fmu"),
                      build_vehicle_fmu(spec, self.folder / f"{name}_python.fmu", backend="python"))
        return self[name]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    return Built(tmp_path_factory.mktemp("vehicle_native"))


def output_names(path):
    inst = FmuInstance(path)
    names = [v.name for v in inst.md.modelVariables if v.causality == "output"]
    inst.free()
    return names


def scripted(spec, scale=1.0):
    inputs = bridge_inputs(spec.n_contacts)

    def at(t):
        u = inputs(t)
        return {f"contact[{k + 1}].{w}": scale * float(u[w][k]) for k in range(spec.n_contacts) for w in u}
    return at


def assert_agree(a, b, names):
    for n in names:
        x, y = a[n], b[n]
        floor = 1e-12 * np.sqrt(len(y)) * max(np.abs(y).max(), 1e-300)
        assert np.linalg.norm(x - y) <= 1e-10 * np.linalg.norm(y) + floor, n


@pytest.mark.parametrize("case", [pytest.param(c, marks=[] if c in FMU_CASES else [pytest.mark.slow])
                                  for c in CASES])
def test_both_backends_agree_on_every_output(built, case):
    spec, native, python = built[case]
    names = output_names(native)
    assert names == output_names(python)
    if case == "quarter_car_lift":   # the lift-off case of tests/vehicle: rigid road, 1 ms; 0.5 s: the
        # wheel leaves the road at 0.246 s and is back on it at 0.302 s (free vibration after that)
        a = run_fmu(native, 1e-3, 0.5, names)
        b = run_fmu(python, 1e-3, 0.5, names)
        lifted = a["contact[1].lifted"] > 0.5
        assert lifted.sum() > 20 and np.array_equal(lifted, b["contact[1].lifted"] > 0.5)
    else:
        end = T_END_OF.get(case, T_END)
        a = run_fmu(native, H, end, names, inputs=scripted(spec))
        b = run_fmu(python, H, end, names, inputs=scripted(spec))
    assert_agree(a, b, names)


def test_parameters_of_a_cached_fmu(built):
    """One FMU serves a sweep: speed, start, acceleration and seed set at initialisation."""
    spec, native, python = built["quarter_car_iso"]
    names = output_names(native)
    params = {"speed": 14.0, "start": -2.0, "acceleration": -1.5, "irregularity.seed": 99}
    end = 0.2                                   # 100 steps: the parameters act from the first
    a = run_fmu(native, H, end, names, parameters=params, inputs=scripted(spec))
    b = run_fmu(python, H, end, names, parameters=params, inputs=scripted(spec))
    assert_agree(a, b, names)
    other = run_fmu(native, H, end, ["contact[1].r"], inputs=scripted(spec))
    assert not np.allclose(other["contact[1].r"], a["contact[1].r"])
    t = a["time"]
    assert a["contact[1].s"] == pytest.approx(-2.0 + 14.0 * t - 0.75 * t * t, abs=1e-12)


def test_native_fmu_is_valid_and_needs_no_python(built):
    _, native, _ = built["rail_car_hertz"]
    assert validate_fmu(str(native)) == []
    with zipfile.ZipFile(native) as z:
        names = z.namelist()
        assert "resources/vehicle.bin" in names and "resources/vehicle_ports.bin" in names
        assert any(n.startswith("sources/") and n.endswith("vehicle_model.c") for n in names)
        binary = [n for n in names if n.startswith("binaries/")]
    assert len(binary) == 1
    readelf = shutil.which("readelf")
    if readelf:
        d = extract(str(native))
        dyn = subprocess.run([readelf, "-d", f"{d}/{binary[0]}"], capture_output=True, text=True, check=True).stdout
        needed = [line for line in dyn.splitlines() if "NEEDED" in line]
        assert needed and not any("python" in line for line in needed), needed


def test_cache_key_depends_on_the_backend(built):
    spec = built["quarter_car_iso"][0]
    assert vehicle_build_key(spec) == vehicle_build_key(spec, "native") != vehicle_build_key(spec, "python")
    with pytest.raises(ValueError, match="backend 'fortran': expected one of"):
        vehicle_build_key(spec, "fortran")


def test_cache_key_covers_every_code_file_in_the_native_fmu(built):
    from vbi_common.packaging.cache_key import digest_files
    from vehicle_fmu.build import vehicle_code
    covered = {}
    for f in digest_files(vehicle_code("native")):
        covered.setdefault(f.name, set()).add(f.read_bytes())
    with zipfile.ZipFile(built["train"][1]) as z:
        code = [n for n in z.namelist() if n.endswith((".c", ".h", ".py"))]
        assert len(code) > 10
        for name in code:
            assert z.read(name) in covered.get(Path(name).name, set()), f"{name} is not covered by the cache key"


@pytest.mark.parametrize("case", ["quarter_car_iso", "rail_car_hertz", "tractor_semitrailer"])
def test_state_save_and_restore_is_bit_identical(built, case):
    spec, native, _ = built[case]
    names = output_names(native)
    inputs = scripted(spec)
    inst = FmuInstance(native)
    f = inst.fmu
    f.setupExperiment(startTime=0.25)
    f.enterInitializationMode()
    f.exitInitializationMode()
    inst.initialized = True

    def run(i0, i1):
        rows = []
        for i in range(i0, i1):
            t = 0.25 + i * H
            inst.set(inputs(t - 0.25))
            rows.append(inst.get(names))
            f.doStep(t, H)
        return np.array(rows)

    run(0, 60)
    state = f.getFMUstate()
    blob = f.serializeFMUstate(state)
    at_save = inst.get(names)
    first = run(60, 120)
    f.setFMUstate(state)
    assert np.array_equal(inst.get(names), at_save)
    assert np.array_equal(run(60, 120), first)
    f.setFMUstate(f.deSerializeFMUstate(blob))
    assert np.array_equal(run(60, 120), first)
    f.freeFMUstate(state)
    # into another instance of the same FMU
    other = FmuInstance(native, name="other")
    g = other.fmu
    g.setupExperiment(startTime=0.25)
    g.enterInitializationMode()
    g.exitInitializationMode()
    g.setFMUstate(g.deSerializeFMUstate(blob))
    rows = []
    for i in range(60, 120):
        t = 0.25 + i * H
        other.set(inputs(t - 0.25))
        rows.append(other.get(names))
        g.doStep(t, H)
    assert np.array_equal(np.array(rows), first)
    other.free()
    inst.free()


def test_broken_model_data_is_refused_with_a_message(built, tmp_path, capsys):
    _, native, _ = built["quarter_car_iso"]
    d = tmp_path / "broken"
    with zipfile.ZipFile(native) as z:
        z.extractall(d)
    data = d / "resources" / "vehicle.bin"
    blob = bytearray(data.read_bytes())
    blob[8] = 9                          # layout version 9
    data.write_bytes(bytes(blob))
    broken = tmp_path / "broken.fmu"
    with zipfile.ZipFile(broken, "w") as z:
        for p in sorted(d.rglob("*")):
            if p.is_file():
                z.write(p, p.relative_to(d))
    with pytest.raises(Exception, match="Failed to instantiate model"):   # fmpy raises a bare Exception
        FmuInstance(broken)
    out = capsys.readouterr().out
    assert "vehicle.bin: vehicle data: layout version 9" in out and "rebuild the FMU" in out


def test_wrong_guid_is_refused(built, capsys):
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave
    _, native, _ = built["half_car"]
    md = read_model_description(str(native))
    fmu = FMU2Slave(guid="{00000000-0000-4000-8000-000000000000}", unzipDirectory=extract(str(native)),
                    modelIdentifier=md.coSimulation.modelIdentifier, instanceName="wrong")
    with pytest.raises(Exception, match="Failed to instantiate model"):   # fmpy raises a bare Exception
        fmu.instantiate()
    assert "modelDescription.xml and the resources come from different builds" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.skipif(shutil.which("cmake") is None, reason="fmpy's source-FMU build needs cmake")
def test_fmu_compiled_from_its_sources_gives_identical_results(built, tmp_path):
    """An importer on another platform: delete binaries/, build from sources/ with fmpy's helper.

    --run-slow (15 s): the default run compiles the bridge FMU's sources/ the same way
    (tests/native/test_bridge_native_fmu.py, the same packaging code), and the vehicle's
    sources/ are native.json's list, which the install compiles into the binary."""
    from fmpy.build import build_platform_binary
    spec, native, _ = built["rail_car_rigid"]
    d = tmp_path / "unzipped"
    with zipfile.ZipFile(native) as z:
        z.extractall(d)
    shutil.rmtree(d / "binaries")
    build_platform_binary(d.resolve())
    rebuilt = tmp_path / "rebuilt.fmu"
    with zipfile.ZipFile(rebuilt, "w") as z:
        for p in sorted(d.rglob("*")):
            if p.is_file():
                z.write(p, p.relative_to(d))
    names = output_names(native)
    a = run_fmu(rebuilt, H, T_END, names, inputs=scripted(spec))
    b = run_fmu(native, H, T_END, names, inputs=scripted(spec))
    for n in names:
        assert np.array_equal(a[n], b[n]), n


@pytest.mark.parametrize("case", ["half_car", "rail_car_rigid", "hslm"])
def test_same_variables_and_model_structure_as_the_pythonfmu_fmu(built, case):
    from fmpy import read_model_description
    _, native, python = built[case]
    a, b = read_model_description(str(native)), read_model_description(str(python))

    def start(v):
        return None if v.start is None else float(v.start)   # "70" and "70.0" are one start value

    def row(v):
        return v.name, v.valueReference, v.type, v.causality, v.variability, v.unit, start(v), v.description

    def deps(unknowns):
        return [(u.variable.name, sorted(d.name for d in u.dependencies)) for u in unknowns]

    assert [row(v) for v in a.modelVariables] == [row(v) for v in b.modelVariables]
    assert deps(a.outputs) == deps(b.outputs)
    assert deps(a.initialUnknowns) == deps(b.initialUnknowns)
    assert a.coSimulation.canGetAndSetFMUstate and a.coSimulation.canSerializeFMUstate
    assert not a.coSimulation.canInterpolateInputs and not a.coSimulation.needsExecutionTool
