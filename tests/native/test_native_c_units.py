"""The C unit tests of tests/native/c (bridge core against closed forms and RK4; the FMI
wrapper's state machine, refusals and FMU states with a toy model), compiled with
-Wall -Wextra -Werror -pedantic; and the FMU libraries themselves compiled that way.

Each translation unit is compiled once per session (tests/native/c_objects.py: keyed by the
compiler, the flags and the preprocessed unit) and linked per test: the wrapper's units serve
every wrapper test and the bridge library, the bridge core its unit test and the library, the
wrapper's MinGW-w64 objects both FMU DLLs. The host objects are position-independent (-fPIC)
so that the test programs and the shared library use the same ones.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest

from tests.native.c_objects import FLAGS, PIC_FLAGS, compile_objects, link, session_folder
from vbi_common.native.build_native import WRAPPER_DIR, ensure_library, read_manifest

ROOT = Path(__file__).resolve().parents[2]
C_DIR = Path(__file__).resolve().parent / "c"


@pytest.fixture(scope="module")
def cc():
    found = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if found is None:
        pytest.skip("no C compiler (cc or gcc) on PATH; apt-get install gcc")
    return found


@pytest.fixture(scope="module")
def objects(tmp_path_factory):
    return session_folder(tmp_path_factory)


def build_and_run(cc, objects, tmp_path, name, sources, includes, valgrind=False):
    exe = link(cc, compile_objects(cc, PIC_FLAGS, includes, sources, objects), tmp_path / name)
    run = [str(exe)]
    if valgrind and shutil.which("valgrind"):
        run = ["valgrind", "-q", "--error-exitcode=9", "--leak-check=full", "--errors-for-leak-kinds=definite"] + run
    proc = subprocess.run(run, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert proc.stdout.strip().endswith("ok (0 failures)")


def test_bridge_core(cc, objects, tmp_path):
    build_and_run(cc, objects, tmp_path, "test_bridge_core",
                  [C_DIR / "test_bridge_core.c", ROOT / "bridge_fmu/native/bridge_core.c"],
                  [WRAPPER_DIR, ROOT / "bridge_fmu/native"])


def test_wrapper_with_toy_model(cc, objects, tmp_path):
    sources = [C_DIR / "test_wrapper.c", C_DIR / "toy_model.c", *sorted(WRAPPER_DIR.glob("*.c"))]
    build_and_run(cc, objects, tmp_path, "test_wrapper", sources, [WRAPPER_DIR], valgrind=True)


def test_wrapper_refuses_each_entry_point_in_a_wrong_state(cc, objects, tmp_path):
    """Table-driven: every fmi2* function a reachable state forbids, called in such a state."""
    sources = [C_DIR / "test_wrapper_states.c", C_DIR / "toy_model.c", *sorted(WRAPPER_DIR.glob("*.c"))]
    build_and_run(cc, objects, tmp_path, "test_wrapper_states", sources, [WRAPPER_DIR], valgrind=True)


def test_fmi3_wrapper_with_toy_model(cc, objects, tmp_path):
    """The FMI 3.0 wrapper over the same model API: states, refusals, types, discard, FMU state, reset."""
    from vbi_common.native.build_native import FMI3_DIR, FMI3_SHARED_SOURCES, FMI3_SOURCES

    sources = [C_DIR / "test_wrapper3.c", C_DIR / "toy_model.c", *(FMI3_DIR / s for s in FMI3_SOURCES),
               *(WRAPPER_DIR / s for s in FMI3_SHARED_SOURCES)]
    build_and_run(cc, objects, tmp_path, "test_wrapper3", sources, [WRAPPER_DIR, FMI3_DIR, C_DIR], valgrind=True)


def test_fmi3_wrapper_refuses_each_entry_point_in_a_wrong_state(cc, objects, tmp_path):
    """Table-driven, as for FMI 2.0: every fmi3* function a reachable state forbids, called in such a state."""
    from vbi_common.native.build_native import FMI3_DIR, FMI3_SHARED_SOURCES, FMI3_SOURCES

    sources = [C_DIR / "test_wrapper3_states.c", C_DIR / "toy_model.c", *(FMI3_DIR / s for s in FMI3_SOURCES),
               *(WRAPPER_DIR / s for s in FMI3_SHARED_SOURCES)]
    build_and_run(cc, objects, tmp_path, "test_wrapper3_states", sources, [WRAPPER_DIR, FMI3_DIR, C_DIR], valgrind=True)


def test_resource_locations_of_windows_and_posix_hosts(cc, objects, tmp_path):
    """file:///Z:/tmp/x/resources (what a Windows host passes), file:/C:/..., escapes, UNC hosts."""
    sources = [C_DIR / "test_resource_uri.c", C_DIR / "toy_model.c", *sorted(WRAPPER_DIR.glob("*.c"))]
    build_and_run(cc, objects, tmp_path, "test_resource_uri", sources, [WRAPPER_DIR, C_DIR])


@pytest.mark.parametrize("folder", ["bridge_fmu/native"])
def test_fmu_library_builds_warning_free_and_exports_only_fmi2(cc, objects, tmp_path, folder):
    """-Werror -pedantic, without -fvisibility=hidden (as an importer's build from sources/ may
    do): warning-free, and the library still exports nothing but the fmi2 functions; nor does the
    library the install built (with it). One compile: the installed library is checked as it is."""
    model = read_manifest(ROOT / folder)
    installed = ensure_library(model)
    plain = link(cc, compile_objects(cc, PIC_FLAGS, model.include_dirs, model.sources, objects),
                 tmp_path / "plain.so", ["-shared"])
    if shutil.which("nm") is None:
        pytest.skip("nm not on PATH (binutils)")
    for so in (installed, plain):
        out = subprocess.run(["nm", "-D", "--defined-only", str(so)], capture_output=True, text=True, check=True).stdout
        names = {line.split()[-1] for line in out.splitlines() if line.strip()}
        assert names and all(n.startswith("fmi2") for n in names), sorted(n for n in names if not n.startswith("fmi2"))


MINGW = "x86_64-w64-mingw32-gcc"
#: Every library the package builds: the FMU models and the compiled co-simulation loop.
PRODUCT_MANIFESTS = sorted(p.parent for pkg in ("bridge_fmu", "vehicle_fmu", "orchestrator")
                           for p in (ROOT / pkg).rglob("native/native.json") if "_build" not in p.parts)


def test_the_product_manifests_are_found():
    names = {read_manifest(folder).model_identifier for folder in PRODUCT_MANIFESTS}
    assert {"VbiBridge", "VbiVehicle", "vbi_cosim"} <= names


@pytest.mark.parametrize("folder", PRODUCT_MANIFESTS, ids=lambda p: p.relative_to(ROOT).as_posix())
def test_the_libraries_cross_compile_for_windows(objects, tmp_path, folder):
    """C99 with MinGW-w64, -Werror -pedantic: what an importer on Windows compiles from the FMU's
    sources/ (the FMUs) builds warning-free there too, and the DLL exports only the FMI
    functions (FMUs) or the loop's vbi_cosim_* API."""
    mingw = shutil.which(MINGW)
    if mingw is None:
        pytest.skip(f"{MINGW} is not installed (Debian package gcc-mingw-w64-x86-64)")
    model = read_manifest(folder)
    dll = link(mingw, compile_objects(mingw, FLAGS, model.include_dirs, model.sources, objects),
               tmp_path / f"{model.model_identifier}.dll", ["-shared"])
    objdump = shutil.which("x86_64-w64-mingw32-objdump")
    if objdump is None:
        return
    table = subprocess.run([objdump, "-p", str(dll)], capture_output=True, text=True, check=True).stdout
    exported = [line.split()[-1] for line in table.split("[Ordinal/Name Pointer] Table")[-1].splitlines()
                if line.strip().startswith("[")]
    assert exported and all(n.startswith(("fmi2", "vbi_cosim_")) for n in exported), exported


def test_a_manifest_names_files_in_subfolders_and_each_name_once(tmp_path):
    """An FMU's sources/ folder is flat: sources in subfolders get one -I each, and a file name
    that occurs twice (here the wrapper's vbi_model.h) is refused, naming it."""
    import json

    from vbi_common.native.build_native import DATA_DIR, NativeBuildError

    (tmp_path / "core").mkdir()
    (tmp_path / "fmi").mkdir()
    for name in ("core/a.c", "core/a.h", "fmi/m.c", "fmi/vbi_model.h"):
        (tmp_path / name).write_text("/* */\n")
    manifest = {"model_identifier": "M", "sources": ["core/a.c", "fmi/m.c"], "headers": ["core/a.h"]}
    (tmp_path / "native.json").write_text(json.dumps(manifest))
    model = read_manifest(tmp_path)
    assert model.include_dirs == (WRAPPER_DIR, DATA_DIR, tmp_path / "core", tmp_path)
    assert [p.name for p in model.sources][-2:] == ["a.c", "m.c"]
    manifest["headers"].append("fmi/vbi_model.h")
    (tmp_path / "native.json").write_text(json.dumps(manifest))
    with pytest.raises(NativeBuildError, match=r"sources/ folder is flat.*\['vbi_model.h'\]"):
        read_manifest(tmp_path)
