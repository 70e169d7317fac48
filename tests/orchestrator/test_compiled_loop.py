"""The compiled co-simulation loop's own guarantees.

Its histories under every scheme and extrapolation order are held to golden records
(test_golden.py). Here: the loop's three call-saving shortcuts (a recorded output taken
from the settled interface value; a Gauss-Seidel source read right after its step
reused by the settle sweep; recorded Reals read in the settle sweep's last read of their
FMU) change no bit when switched off; a C FMU that is neither
pythonfmu nor ours (input derivatives, Integer and Boolean outputs, FMU state) checks the
loop on any FMI 2.0 FMU against the exact solution x = t^2 / 2; failures are the typed
errors; a bad plan and a loop that cannot be built are refused with their reasons.
"""

import dataclasses
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

import orchestrator.cosim.loop.master as master_module
from orchestrator.cosim.fmi.adapter import FmiCallError
from orchestrator.cosim.fmi.instances import InstancePool
from orchestrator.cosim.loop import native
from orchestrator.cosim.loop.master import IterationOptions
from orchestrator.cosim.runner import Orchestrator, RunOptions
from orchestrator.cosim.system import Connection, FmuInstance, Gradient, Recorded, System
from vbi_common.errors import SimulationError

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "tests" / "fmu_sources" / "c_integrator"
HEADERS = ROOT / "vbi_common" / "native" / "fmi2"      # the FMI 2.0 headers, vendored once
SCHEMES = ("jacobi", "gauss-seidel", "iterative")

@pytest.fixture(scope="module")
def two_mass(mass_fmu, spring_mass_fmu):
    return System(
        instances=(FmuInstance("m1", mass_fmu, {"m": 1.0, "k": 100.0, "x0": 0.01}),
                   FmuInstance("m2", spring_mass_fmu, {"m": 2.0, "k": 50.0, "kc": 200.0})),
        connections=(Connection("m1.x", "m2.x"), Connection("m2.F", "m1.F")),
        gradients=(Gradient("m1.F", "m1.dF"), Gradient("m2.x", "m2.dx")),
        record=(Recorded("m1.x", "x1"), Recorded("m2.x2", "x2"), Recorded("m2.F", "F"), Recorded("m1.v", "v1")),
    )


@pytest.fixture(scope="module")
def c_integrator(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed (Debian package gcc): cannot compile the C test FMU")
    d = tmp_path_factory.mktemp("cint")
    so = d / "CIntegrator.so"
    subprocess.run(["gcc", "-std=c99", "-Wall", "-Wextra", "-Werror", "-shared", "-fPIC", "-O2", f"-I{HEADERS}",
                    "-o", str(so), str(SRC / "integrator.c")], check=True)
    fmu = d / "CIntegrator.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(SRC / "modelDescription.xml", "modelDescription.xml")
        z.write(so, "binaries/linux64/CIntegrator.so")
    return fmu


def run(system, **options):
    opts = RunOptions(**{"step": 1e-3, "stop_time": 0.2, **options})
    try:
        return Orchestrator(system, opts).run()
    except SimulationError as exc:
        return exc


def assert_same(a, b):
    if isinstance(a, Exception) or isinstance(b, Exception):
        assert type(a) is type(b) and str(a) == str(b)
        a, b = a.result, b.result
    assert a.columns == b.columns and a.steps == b.steps
    assert a.time.tobytes() == b.time.tobytes()
    for c in a.columns:
        assert a[c].tobytes() == b[c].tobytes(), c
    for x, y in ((a.iterations, b.iterations), (a.residuals, b.residuals)):
        assert (x is None and y is None) or x.tobytes() == y.tobytes()


@pytest.mark.parametrize("scheme, every", [("jacobi", 1), ("gauss-seidel", 1), ("gauss-seidel", 3)])
def test_shortcuts_change_no_bit(two_mass, monkeypatch, scheme, every):
    """Recorded outputs from the settled values, Gauss-Seidel reads reused, recorded Reals read with the
    settle sweep's last read of their FMU: switched off, the same bits (with every = 3: every 3rd step
    recorded, and a shorter last interval recorded)."""
    stop = {"stop_time": 0.2005, "output_interval": 3e-3} if every == 3 else {}
    fast = run(two_mass, scheme=scheme, **stop)
    _no_shortcuts(monkeypatch)
    assert_same(fast, run(two_mass, scheme=scheme, **stop))


MOVING_FORCE = """name = "moving force, loop shortcuts"
[bridge]
type = "beam"
spans = [25.0]
EI = 2.0e10
mass_per_length = 1.0e4
elements_per_span = 10
modes = 5
[[bridge.monitor]]
name = "mid"
s = 12.5
[vehicle]
type = "moving_force"
speed = 14.03
start = 0.0
loads = [-1.0e5]
offsets = [0.0]
[coupling]
step = 1e-3
scheme = "gauss-seidel"
[run]
stop_time = 0.2005
output_interval = 2e-3
"""


def test_shortcuts_change_no_bit_on_the_native_fmus(monkeypatch, tmp_path):
    """The same on the native beam under a moving force (the monitor row read with uz; every 2nd step
    recorded, a shorter last interval)."""
    from tests.orchestrator import golden

    case = golden._domain(MOVING_FORCE)
    fast = case(None, tmp_path)
    _no_shortcuts(monkeypatch)
    assert_same(fast, case(None, tmp_path))


def _no_shortcuts(monkeypatch):
    """build_plan without the shortcuts, each checked to be in use first."""
    plan = master_module.build_plan

    def no_shortcuts(*args, **kwargs):
        p = plan(*args, **kwargs)
        assert (p.column_from_conn >= 0).any()    # the shortcuts are in use for this system
        assert any(r is not None for lv in p.levels for r in lv.records)
        levels = tuple(dataclasses.replace(lv, reuse=(False,) * len(lv.reuse), records=()) for lv in p.levels)
        slow = dataclasses.replace(p, column_from_conn=np.full_like(p.column_from_conn, -1), levels=levels)
        # every column is read again: one record group per FMU
        groups = _all_columns(args[0])
        return dataclasses.replace(slow, record_groups=groups, record_types=np.zeros(len(groups), np.int32))

    monkeypatch.setattr(master_module, "build_plan", no_shortcuts)
    monkeypatch.setattr(master_module, "_PLANS", {})


def _all_columns(assembly):
    from orchestrator.cosim.coupling.plan import group_by_fmu

    rec = assembly.record
    return tuple(group_by_fmu(range(len(rec)), lambda c: rec[c][1].instance, lambda c: rec[c][1].vr))


@pytest.mark.parametrize("scheme", SCHEMES)
def test_any_fmu_input_derivatives_integer_and_boolean_outputs(gain_fmu, c_integrator, scheme):
    # the clock t, extrapolated linearly with its slope through fmi2SetRealInputDerivatives
    # (the FMU declares canInterpolateInputs), integrated exactly: x = x0 + t^2 / 2
    system = System(instances=(FmuInstance("clock", gain_fmu), FmuInstance("int", c_integrator, {"x0": -0.01})),
                    connections=(Connection("clock.t", "int.u", extrapolation=1),),
                    record=(Recorded("int.x", "x"), Recorded("int.steps", "steps"),
                            Recorded("int.positive", "positive"), Recorded("clock.t", "t")))
    result = run(system, scheme=scheme, stop_time=0.3, step=0.01)
    t = result.time
    assert np.allclose(result["t"], t, rtol=0, atol=1e-15)
    exact = -0.01 + 0.5 * t ** 2
    if scheme == "jacobi":  # the first step extrapolates one history value (a hold of t = 0): x(h) = x0
        exact -= np.where(t > 0, 0.5 * 0.01 ** 2, 0.0)
    assert np.max(np.abs(result["x"] - exact)) < 1e-15
    assert np.array_equal(result["steps"], np.round(t / 0.01))
    assert np.array_equal(result["positive"], (result["x"] > 0).astype(float))
    assert result["positive"][0] == 0.0 and result["positive"][-1] == 1.0


@pytest.mark.parametrize("scheme", SCHEMES)
def test_failures_are_typed_errors_with_the_results_so_far(fail_fmu, gain_fmu, scheme):
    system = System(instances=(FmuInstance("clock", fail_fmu, {"fail_at": 0.05, "mode": 0.0}),
                               FmuInstance("gain", gain_fmu, {"k": 2.0})),
                    connections=(Connection("clock.y", "gain.u"),))
    compiled = run(system, scheme=scheme, step=0.01)
    assert isinstance(compiled, FmiCallError)
    assert (compiled.fmu, compiled.function, compiled.status) == ("clock", "fmi2DoStep", "fmi2Discard")
    assert compiled.time == pytest.approx(0.05) and compiled.result.steps == 5
    assert compiled.result.time.size == 6 and not compiled.result.completed
    nan = System(instances=(FmuInstance("clock", fail_fmu, {"fail_at": 0.05, "mode": 1.0}),), record=())
    compiled = run(nan, scheme=scheme, step=0.01)
    assert "non-finite value nan of a recorded variable" in str(compiled)
    assert (compiled.fmu, compiled.variable, compiled.time) == ("clock", "y", pytest.approx(0.06))


def test_the_iteration_limit_is_an_error_naming_it(two_mass):
    opts = dict(scheme="iterative", iteration=IterationOptions(tolerance=1e-14, max_iterations=2))
    compiled = run(two_mass, **opts)
    assert isinstance(compiled, SimulationError)
    assert "did not converge in 2 iterations (residual" in str(compiled) and compiled.time == pytest.approx(1e-3)


def test_a_bad_plan_is_refused_with_its_reason(two_mass, monkeypatch):
    plan = master_module.build_plan

    def broken(*args, **kwargs):
        p = plan(*args, **kwargs)
        g = p.sources[0]
        return dataclasses.replace(p, sources=(dataclasses.replace(g, index=g.index + 99), *p.sources[1:]))

    monkeypatch.setattr(master_module, "build_plan", broken)
    monkeypatch.setattr(master_module, "_PLANS", {})
    with pytest.raises(ValueError, match=r"the compiled loop refused its plan: sources\[0\]: index 99 out of range"):
        run(two_mass)


@pytest.mark.parametrize("scheme", ["gauss-seidel", "iterative"])
def test_instances_are_reset_and_reused_across_runs(two_mass, scheme):
    """Kept instances and their master (buffers and compiled loop restarted) give a fresh run's bits, also
    with other start values; other times get a master of their own."""
    pool = InstancePool(keep=True)
    opts = RunOptions(step=1e-3, stop_time=0.03, scheme=scheme, extrapolation=1)
    m1, m2 = two_mass.instances
    other = dataclasses.replace(two_mass, instances=(dataclasses.replace(m1, parameters={**m1.parameters, "x0": 0.02}),
                                                     m2))
    try:
        moved = Orchestrator(other, opts).run(pool)           # the larger motion first: its running max |y|
        (master,) = pool.loops.values()                      # is no part of the next run
        first = Orchestrator(two_mass, opts).run(pool)
        second = Orchestrator(two_mass, opts).run(pool)
        assert (pool.created, pool.reused, len(pool)) == (2, 4, 2)
        assert list(pool.loops.values()) == [master]        # the one master, restarted twice
        longer = Orchestrator(two_mass, dataclasses.replace(opts, stop_time=0.032)).run(pool)
        assert len(pool.loops) == 2
    finally:
        pool.close()
    assert_same(first, second)
    assert_same(first, Orchestrator(two_mass, opts).run())
    assert_same(moved, Orchestrator(other, opts).run())
    assert not np.array_equal(moved["x1"], first["x1"])
    assert_same(longer, Orchestrator(two_mass, dataclasses.replace(opts, stop_time=0.032)).run())


def test_without_a_compiler_the_run_says_what_is_missing(two_mass, monkeypatch):
    from vbi_common.native import build_native as bn

    def no_compiler(*args, **kwargs):
        raise bn.NativeBuildError("no C compiler found (set $CC or install cc/gcc/clang)")

    monkeypatch.setattr(native, "_STATE", {})          # as in a new process ...
    monkeypatch.setattr(bn, "is_up_to_date", lambda model, lib: False)   # ... without the library
    monkeypatch.setattr(bn, "compile_library", no_compiler)
    with pytest.raises(bn.NativeBuildError, match=r"the compiled co-simulation loop \(.*\) cannot be built: no C "
                                                  r"compiler found .*vbi needs a C compiler"):
        run(two_mass)


def test_the_c_sources_are_warning_free_c99():
    from vbi_common.native import build_native as bn

    compiler = bn.find_compiler()
    if compiler is None:
        pytest.skip("no C compiler")
    model = bn.read_manifest(native.FOLDER)
    includes = [arg for d in model.include_dirs for arg in ("-I", str(d))]   # the FMI 2.0 and 3.0 headers
    proc = subprocess.run([compiler, "-std=c99", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fsyntax-only",
                           *includes, *map(str, model.sources)], capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    assert [p.name for p in model.sources] == ["cosim_plan.c", "cosim_calls.c", "cosim_loop.c", "cosim_iterative.c",
                                                  "cosim_energy.c", "cosim_adaptive.c", "cosim_fmi3.c"]
