"""Tier 1: the native vehicle core (C, through a ctypes shim) against the Python kernels.

The generator against splitmix64's published outputs, the profiles of both backends
(every component type, tyre patch, sums, many blocks), the data-file checks, and the
runtime stepped like the Python runtime for every vehicle type (the Python runtime's runs
stored by scripts/record_vehicle_runtime.py with the digest of their inputs, run again
where it differs).
"""

import ctypes
import hashlib
import importlib.util
import inspect
import json
import re
import struct
from pathlib import Path

import numpy as np
import pytest
from vehicle_core_lib import CoreError, NativeVehicle, compiler_available, lib
from vehicle_native_cases import CASES, bridge_inputs

from vehicle_fmu.native_data import HEADER_BYTES, native_data, read_header
from vehicle_fmu.spec.irregularity import profile_max_frequency
from vehicle_fmu.spec.vehicle import load_vehicle
from vehicle_fmu.vehicle_kernels.irregularity import harmonics
from vehicle_fmu.vehicle_kernels.irregularity.build import build_profile

pytestmark = pytest.mark.skipif(not compiler_available(), reason="no C compiler (gcc or cc) on PATH")


def blob_of(spec):
    return native_data(spec.model, spec.irregularity, spec.patch_length, spec.max_substep,
                       profile_max_frequency(spec.irregularity), spec.contact_paths, spec.irregularity_tracks,
                       spec.horizontal_forces)


def test_splitmix64_matches_the_published_sequence():
    # splitmix64 from state 0 (Vigna's splitmix64.c): the first three outputs
    expected = [0xE220A8397B1DCDAF, 0x6E789E6AA1B965F4, 0x06C45D188009454F]
    got = [harmonics.splitmix64_mix(j * harmonics.GOLDEN_GAMMA) for j in (1, 2, 3)]
    assert got == expected
    L = lib()
    L.vv_splitmix64_mix.restype = ctypes.c_uint64
    L.vv_splitmix64_mix.argtypes = [ctypes.c_uint64]
    assert [L.vv_splitmix64_mix((j * harmonics.GOLDEN_GAMMA) & harmonics.MASK) for j in (1, 2, 3)] == expected


def test_uniforms_identical_in_python_and_c():
    L = lib()
    L.vv_stream_state.restype = ctypes.c_uint64
    L.vv_stream_state.argtypes = [ctypes.c_uint64, ctypes.c_uint64]
    L.vv_uniform.restype = ctypes.c_double
    L.vv_uniform.argtypes = [ctypes.c_uint64, ctypes.c_uint64]
    for seed, stream in [(0, 0), (7, 0), (7, 1), (2 ** 31 - 1, 3)]:
        s0 = harmonics.stream_state(seed, stream)
        assert L.vv_stream_state(seed, stream) == s0
        u = harmonics.uniforms(seed, stream, 50)
        assert np.array_equal(u, [L.vv_uniform(s0, j) for j in range(1, 51)])
        assert np.all((u >= 0) & (u < 1))
    # streams and seeds differ
    assert not np.allclose(harmonics.uniforms(7, 0, 20), harmonics.uniforms(7, 1, 20))
    assert not np.allclose(harmonics.uniforms(7, 0, 20), harmonics.uniforms(8, 0, 20))


def test_uniforms_are_uniform():
    u = harmonics.uniforms(12345, 0, 200_000)
    counts, _ = np.histogram(u, bins=20, range=(0.0, 1.0))
    expected = len(u) / 20
    chi2 = float(np.sum((counts - expected) ** 2 / expected))
    assert chi2 < 43.8  # 99.9 % quantile of chi-square with 19 degrees of freedom
    assert abs(np.corrcoef(u[:-1], u[1:])[0, 1]) < 0.01


PROFILES = {
    "iso_B": [{"type": "iso8608", "class": "B", "min_frequency": 0.0078, "max_frequency": 4.0, "harmonics": 1000}],
    "fra_german": [{"type": "fra", "class": 4, "min_frequency": 0.01, "max_frequency": 1.0, "harmonics": 300},
                   {"type": "german", "class": None, "min_frequency": 0.01, "max_frequency": 1.0, "harmonics": 200}],
    "shapes": [{"type": "step", "position": 2.0, "height": 0.02},
               {"type": "ramp", "start": 8.333, "end": 12.5, "height": 0.01},
               {"type": "cosine_bump", "start": 3.0, "length": 1.5, "height": 0.02},
               {"type": "sine", "amplitude": 0.004, "wavelength": 2.0, "phase": 0.3, "start": 1.0, "end": 9.0},
               {"type": "sine", "amplitude": 0.001, "wavelength": 7.0},
               {"type": "table", "s": [0.0, 1.0, 2.5, 4.0, 6.0], "z": [0.0, 0.003, -0.002, 0.004, 0.001]}],
}


@pytest.mark.parametrize("patch", [0.0, 0.3])
@pytest.mark.parametrize("name", list(PROFILES))
def test_profiles_of_both_backends_agree(name, patch):
    comps = PROFILES[name] + ([{"type": "iso8608", "class": "C", "min_frequency": 0.05, "max_frequency": 2.0,
                                "harmonics": 100}] if name == "shapes" else [])
    spec = load_vehicle(dict(type="quarter_car", speed=10.0, body_mass=400.0, wheel_mass=40.0,
                             suspension_stiffness=2e4, tyre_stiffness=2e5, patch_length=patch))
    blob = native_data(spec.model, comps, patch, 1e-3, profile_max_frequency(comps))
    nv = NativeVehicle(blob)
    for seed in (3, 90210):
        nv.configure(seed, 10.0, 0.0)
        prof = build_profile(comps, seed, patch)
        # negative s, blocks -2 .. 1 with their three boundaries (16 m apart at 4 cycles/m: BLOCK knots of
        # 1/128 m), the shapes' whole extent, and two blocks far out (62, 63), 0.025 m apart
        s = np.concatenate([np.linspace(-20.0, 20.0, 1601), np.linspace(1000.0, 1020.0, 801), [2.0, 3.0, 4.5]])
        r, d, c = nv.profile(s)
        rp, dp = prof.evaluate(s)
        cp = prof.curvature(s)
        scale = np.abs(rp).max()
        assert np.abs(r - rp).max() <= 1e-12 * scale
        # the Hermite slope and curvature amplify the knots' last bits by 1/ds, 1/ds^2
        assert np.abs(d - dp).max() <= 1e-10 * np.abs(dp).max()
        assert np.abs(c - cp).max() <= 1e-8 * max(np.abs(cp).max(), 1e-30)


def test_random_profile_table_matches_the_exact_sum():
    """The tabulated representation (anchors + rotation, Hermite) against direct summation."""
    prof = build_profile(PROFILES["iso_B"], 5)
    s = np.linspace(100.0, 180.0, 6001)
    r_exact, d_exact = prof.exact(s)
    blob = native_data(load_vehicle(dict(type="sprung_mass", speed=1.0, mass=1e3, stiffness=1e5)).model,
                       PROFILES["iso_B"], 0.0, 1e-3, 4.0)
    nv = NativeVehicle(blob)
    nv.configure(5, 1.0, 0.0)
    r, d, _ = nv.profile(s)
    assert np.abs(r - r_exact).max() < 1e-5 * np.abs(r_exact).max()
    assert np.abs(d - d_exact).max() < 1e-4 * np.abs(d_exact).max()


#: Steps of 2 ms the runtimes take: 250 (0.5 s: past the braking cases' stop at 0.375 s and every case's
#: irregularity) unless given here: the half car reaches its bump at 0.5 .. 0.7 s; the Hertz wheel-rail
#: contacts take 22 substeps a step in the Python runtime (2200 in 0.2 s).
STEPS = {"half_car": 400, "rail_car_hertz": 100, "train": 100, "rail_car_sides": 100}
H = 2e-3
#: The outputs compared, in this order in a row.
KEYS = ("s", "F", "load", "r", "dof", "dof_rate", "dof_acc", "suspension")
ROOT = Path(__file__).resolve().parents[2]
RUNTIME = Path(__file__).with_name("data") / "vehicle_runtime_python.npz"
_RECORDER = ROOT / "scripts" / "record_vehicle_runtime.py"


def steps_of(case: str) -> int:
    return STEPS.get(case, 250)


def runtime_inputs_digest(case: str) -> str:
    """SHA-256 of what the Python runtime's run of ``case`` is computed from: the vehicle table, its
    assembled model and build data, the motion, the Python kernels (vehicle_fmu/vehicle_kernels), the
    recorder that steps them, the scripted inputs, the steps and the numpy version."""
    spec = load_vehicle(CASES[case])
    run = (spec.speed, spec.start, spec.acceleration, spec.seed, profile_max_frequency(spec.irregularity),
           steps_of(case), H, KEYS)
    parts = [case.encode(), json.dumps(CASES[case], sort_keys=True).encode(), spec.model.to_json().encode(),
             json.dumps(spec.build_data(), sort_keys=True).encode(), repr(run).encode(),
             inspect.getsource(bridge_inputs).encode(), np.__version__.encode(), _RECORDER.read_bytes()]
    kernels = ROOT / "vehicle_fmu" / "vehicle_kernels"
    for f in sorted(kernels.rglob("*.py")):
        parts += [f.relative_to(ROOT).as_posix().encode(), f.read_bytes()]
    return hashlib.sha256(b"\0".join(parts)).hexdigest()


def _recorder():
    spec = importlib.util.spec_from_file_location("record_vehicle_runtime", _RECORDER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def python_runtime(case: str, strict: bool = False):
    """The Python runtime's run of ``case`` (initial state, substeps, output rows): the stored one where its
    inputs' digest matches; else (a changed kernel, another numpy) stepped again, or with ``strict`` a failure."""
    with np.load(RUNTIME) as z:
        if f"{case}.rows" in z.files and str(z[f"{case}.inputs_sha256"]) == runtime_inputs_digest(case):
            return z[f"{case}.x0"], z[f"{case}.substeps"], z[f"{case}.rows"]
    assert not strict, f"{RUNTIME.name} holds no run of {case} from these inputs: python {_RECORDER.relative_to(ROOT)}"
    return _recorder().python_run(case)


def native_run(case: str, uz0_state_check: np.ndarray):
    """The C core of ``case`` stepped as the recorder steps the Python runtime (its initial state held to
    ``uz0_state_check``, the Python one)."""
    spec = load_vehicle(CASES[case])
    nv = NativeVehicle(blob_of(spec))
    nv.configure(spec.seed, spec.speed, spec.start, spec.acceleration)
    inputs = bridge_inputs(spec.n_contacts)
    x, v = nv.initial_state(inputs(0.0)["uz"])
    assert np.allclose(x, uz0_state_check, rtol=1e-13, atol=1e-15)
    substeps, rows = [], []
    for i in range(steps_of(case)):
        t = i * H
        u = inputs(t)
        substeps.append(nv.substeps(t, H))
        out = nv.outputs(x, v, t, 0.0, u["uz"], u["duz"], u["dduz"])
        rows.append(np.concatenate([out[k] for k in KEYS]))
        x, v = nv.step(x, v, t, H, u["uz"], u["duz"], u["dduz"])
    return np.array(substeps), np.array(rows)


@pytest.mark.parametrize("case", list(CASES))
def test_runtime_agrees_with_the_python_runtime(case):
    """The C core against the Python runtime's run (data/vehicle_runtime_python.npz where its inputs are
    unchanged: test_the_stored_runtime_runs_are_the_python_runtime)."""
    x0, substeps_p, b = python_runtime(case)
    substeps_c, a = native_run(case, x0)
    assert np.array_equal(substeps_c, substeps_p)
    assert a.shape == b.shape
    scale = np.linalg.norm(b, axis=0)
    floor = 1e-12 * np.sqrt(len(b)) * np.abs(b).max()  # series that stay at rounding level
    assert np.all(np.linalg.norm(a - b, axis=0) <= 1e-10 * scale + floor)


@pytest.mark.slow
@pytest.mark.parametrize("case", list(CASES))
def test_the_stored_runtime_runs_are_the_python_runtime(case):
    """data/vehicle_runtime_python.npz against the Python runtime stepped now (the default test uses the
    file): the same code and numpy, so equal but for the last bits another CPU's vector math may change."""
    x0, substeps, rows = _recorder().python_run(case)
    sx0, ssub, srows = python_runtime(case, strict=True)
    assert np.array_equal(x0, sx0) and np.array_equal(substeps, ssub)
    assert np.abs(rows - srows).max() <= 1e-13 * max(np.abs(srows).max(), 1e-300)


def _patched(blob: bytes, offset: int, fmt: str, value) -> bytes:
    b = bytearray(blob)
    struct.pack_into(fmt, b, offset, value)
    return bytes(b)


def test_data_file_errors_name_the_field():
    spec = load_vehicle(dict(type="quarter_car", speed=10.0, body_mass=400.0, wheel_mass=40.0,
                             suspension_stiffness=2e4, tyre_stiffness=2e5,
                             irregularity={"type": "cosine_bump", "start": 1.0, "length": 2.0, "height": 0.01}))
    blob = blob_of(spec)
    h = read_header(blob)
    assert (h["n_dofs"], h["n_contacts"], h["n_components"], h["file_size"]) == (2, 1, 1, len(blob))
    NativeVehicle(blob)  # the good file loads
    cases = [
        (b"XXXXXXXX" + blob[8:], "bad magic"),
        (_patched(blob, 8, "<I", 1), "layout version 1"),
        (_patched(blob, 88, "<I", 0), "n_tracks = 0"),
        (_patched(blob, 92, "<I", 8), "flags = 8"),  # bit 2 is creep (FORMAT.md)
        (_patched(blob, len(blob) - 3 * 8 - 4, "<i", 1), "component 1 track = 1"),
        (_patched(blob, 12, "<I", 0x04030201), "endian tag"),
        (blob[:-8], "the header says"),
        (blob[:50], "at least 96"),
        (_patched(blob, 24, "<i", -1), "n_dofs = -1"),
        (_patched(blob, 56, "<d", 0.0), "max_substep = 0"),
        (_patched(blob, HEADER_BYTES, "<d", float("nan")), "x_flat[0] = nan: expected a finite number"),
        (_patched(blob, len(blob) - 16, "<d", -1.0), "bump length = -1 m"),
    ]
    for bad, message in cases:
        with pytest.raises(CoreError, match=re.escape(message)):
            NativeVehicle(bad)
    table = load_vehicle(dict(type="sprung_mass", speed=1.0, mass=1e3, stiffness=1e5,
                              irregularity=[{"type": "step", "position": 1.0, "height": 0.01}]))
    comps = [{"type": "table", "s": [0.0, 1.0, 2.0], "z": [0.0, 0.01, 0.0]}]
    good = native_data(table.model, comps, 0.0, 1e-3, 1.0)
    NativeVehicle(good)
    knots_at = len(good) - 4 * 3 * 8       # s[0..2], then z, slope, integral
    with pytest.raises(CoreError, match="strictly increasing"):
        NativeVehicle(_patched(good, knots_at + 8, "<d", 3.0))
