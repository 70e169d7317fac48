"""A whole scenario's native FMUs (bridge and vehicle) coupled by a C host under valgrind.

`tests/native/cosim_host.c` couples the two FMUs of scenario e (three ICE 3 coaches
with Hertz wheel-rail contact and rail irregularity over a three-span bridge: 12
contacts) with a plain Jacobi zero-order-hold loop, with no environment variables and
no Python in the process. The same loop through fmpy gives the same bits; under
valgrind memcheck the run has 0 errors and no definitely lost blocks. The same host
cross-compiled for Windows (MinGW-w64) runs the FMUs' binaries/win64 DLLs under Wine, with
the resource URIs a Windows host passes (file:///Z:/...), and gives Linux's results.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from fmpy import read_model_description
from fmpy.fmi2 import FMU2Slave

import orchestrator as vbi

ROOT = Path(__file__).resolve().parents[2]
HOST = Path(__file__).resolve().parent / "cosim_host.c"
SCENARIO = ROOT / "scenarios" / "e_ice3_train_three_span.toml"
H = 5e-4
N = 400

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def case(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on PATH; apt-get install gcc")
    tmp = tmp_path_factory.mktemp("cosim_host")
    exe = tmp / "cosim_host"
    subprocess.run([cc, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(ROOT / "vbi_common/native/fmi2"),
                    "-o", str(exe), str(HOST), "-ldl"], check=True, capture_output=True, text=True, timeout=120)
    scenario = vbi.load_scenario(SCENARIO)
    with pytest.MonkeyPatch.context() as mp:          # the Windows DLLs only where the Wine test can run them
        if _wine() and shutil.which("x86_64-w64-mingw32-gcc"):
            mp.setenv("VBI_CROSS_COMPILE", "1")
        system = vbi.to_system(scenario, tmp / "fmus")
    inst = {i.name: i for i in system.instances}
    fmus = {}
    for name in ("vehicle", "bridge"):
        md = read_model_description(str(inst[name].path))
        d = tmp / name
        with zipfile.ZipFile(inst[name].path) as z:
            z.extractall(d)
        assert (d / "binaries" / "linux64" / f"{md.coSimulation.modelIdentifier}.so").is_file()
        params = dict(inst[name].parameters)
        if name == "vehicle":
            params["start"] = 30.0        # the leading wheelset 30 m on the bridge: the whole run loads it
        fmus[name] = (d, md, {v.name: v for v in md.modelVariables}, params)
    n = scenario.vehicle.n_contacts
    links = [(("vehicle", f"contact[{k}].{q}"), ("bridge", f"contact[{k}].{q}"))
             for k in range(1, n + 1) for q in ("s", "v", "Fz")]
    links += [(("bridge", f"contact[{k}].{q}"), ("vehicle", f"contact[{k}].{q}"))
              for k in range(1, n + 1) for q in ("uz", "duz", "dduz")]
    record = [("bridge", "monitor.mid.uz"), ("vehicle", "contact[1].Fz"), ("bridge", "contact[1].uz")]
    record = [r for r in record if r[1] in fmus[r[0]][2]]
    assert len(record) == 3
    return exe, fmus, links, record


def _args(fmus, links, record):
    side = {"vehicle": "a", "bridge": "b"}
    vr = lambda f, name: fmus[f][2][name].valueReference   # noqa: E731
    conn = ",".join(f"{side[a]}:{vr(a, x)}>{side[b]}:{vr(b, y)}" for (a, x), (b, y) in links)
    rec = ",".join(f"{side[f]}:{vr(f, x)}" for f, x in record)
    params = ",".join(f"a:{vr('vehicle', k)}={float(v)!r}" for k, v in fmus["vehicle"][3].items()
                      if fmus["vehicle"][2][k].type == "Real")
    out = []
    for f in ("vehicle", "bridge"):
        d, md, _, _ = fmus[f]
        out += [str(d), md.coSimulation.modelIdentifier, md.guid]
    return out + [repr(H), str(N), conn, rec] + ([params] if params else [])


def _fmpy_loop(fmus, links, record) -> np.ndarray:
    slaves = {}
    for f in ("vehicle", "bridge"):
        d, md, vars_, params = fmus[f]
        s = FMU2Slave(guid=md.guid, unzipDirectory=str(d), modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName=f)
        s.instantiate()
        s.setupExperiment(startTime=0.0)
        reals = [(vars_[k].valueReference, float(v)) for k, v in params.items() if vars_[k].type == "Real"]
        if reals:
            s.setReal([r for r, _ in reals], [v for _, v in reals])
        s.enterInitializationMode()
        s.exitInitializationMode()
        slaves[f] = (s, vars_)
    rows = []
    for n in range(N + 1):
        t = n * H
        values = [slaves[a][0].getReal([slaves[a][1][x].valueReference])[0] for (a, x), _ in links]
        for ((_, _), (b, y)), v in zip(links, values):
            slaves[b][0].setReal([slaves[b][1][y].valueReference], [v])
        rows.append([t] + [slaves[f][0].getReal([slaves[f][1][x].valueReference])[0] for f, x in record])
        if n < N:
            for f in ("vehicle", "bridge"):
                slaves[f][0].doStep(currentCommunicationPoint=t, communicationStepSize=H)
    for s, _ in slaves.values():
        s.terminate()
        s.freeInstance()
    return np.array(rows)


def _host_rows(stdout: str) -> np.ndarray:
    return np.array([[float(x) for x in line.split(",")] for line in stdout.strip().splitlines()])


@pytest.fixture(scope="module")
def linux_run(case) -> subprocess.CompletedProcess:
    """The C host's run on Linux, with no environment (compared with fmpy's and with Wine's)."""
    exe, fmus, links, record = case
    return subprocess.run([str(exe), *_args(fmus, links, record)], capture_output=True, text=True, timeout=300, env={})


def test_the_c_host_gives_fmpy_s_bits(case, linux_run):
    exe, fmus, links, record = case
    done = linux_run
    assert done.returncode == 0, done.stderr
    got = _host_rows(done.stdout)
    ref = _fmpy_loop(fmus, links, record)
    assert got.shape == ref.shape == (N + 1, 1 + len(record))
    assert np.all(np.isfinite(got)) and np.abs(got[:, 1]).max() > 0      # the train loads the bridge
    assert got.tobytes() == ref.tobytes()


def test_the_whole_scenario_under_valgrind(case):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (Debian package valgrind)")
    exe, fmus, links, record = case
    cmd = [valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite", "-q",
           str(exe), *_args(fmus, links, record)]
    done = subprocess.run(cmd, capture_output=True, text=True, timeout=900, env={})
    assert done.returncode == 0, done.stderr[-3000:]
    assert "definitely lost" not in done.stderr and "ERROR SUMMARY" not in done.stderr or \
        "ERROR SUMMARY: 0 errors" in done.stderr
    assert _host_rows(done.stdout).shape == (N + 1, 1 + len(record))


def _wine() -> str | None:
    """Wine's loader of 64-bit programs (Debian package wine64 puts it in /usr/lib/wine)."""
    for name in ("wine64", "wine"):
        if shutil.which(name):
            return shutil.which(name)
    return "/usr/lib/wine/wine64" if os.access("/usr/lib/wine/wine64", os.X_OK) else None


def _windows_args(args: list[str]) -> list[str]:
    """The host's arguments with the FMU folders as Wine sees them (drive Z: is the root /)."""
    return ["Z:" + a if i in (0, 3) else a for i, a in enumerate(args)]


def test_the_windows_dlls_under_wine_give_linux_s_results(case, linux_run, tmp_path):
    """One Wine process: cosim_host.exe over binaries/win64 of both FMUs, 400 exchange steps."""
    mingw = shutil.which("x86_64-w64-mingw32-gcc")
    if mingw is None:
        pytest.skip("x86_64-w64-mingw32-gcc is not installed (Debian package gcc-mingw-w64-x86-64): the FMUs carry "
                    "no Windows binaries")
    wine = _wine()
    if wine is None:
        pytest.skip("wine is not installed (Debian package wine64; scripts/system_packages.sh installs it)")
    exe, fmus, links, record = case
    for name in ("vehicle", "bridge"):
        d, md = fmus[name][0], fmus[name][1]
        dll = d / "binaries" / "win64" / f"{md.coSimulation.modelIdentifier}.dll"
        assert dll.is_file(), f"vbi build made no Windows binary {dll}"
        table = subprocess.run(["x86_64-w64-mingw32-objdump", "-p", str(dll)], capture_output=True, text=True,
                               check=True).stdout
        needs = {line.split(":", 1)[1].strip().lower() for line in table.splitlines() if "DLL Name:" in line}
        assert needs <= {"kernel32.dll", "msvcrt.dll"}, f"{dll.name} needs more than Windows system DLLs: {needs}"
    win_exe = tmp_path / "cosim_host.exe"
    subprocess.run([mingw, "-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-I", str(ROOT / "vbi_common/native/fmi2"),
                    "-o", str(win_exe), str(HOST)], check=True, capture_output=True, text=True, timeout=120)
    args = _args(fmus, links, record)
    linux = linux_run
    assert linux.returncode == 0, linux.stderr
    env = {"PATH": os.environ.get("PATH", ""), "HOME": os.environ.get("HOME", "/tmp"), "WINEDEBUG": "-all",
           "WINEDLLOVERRIDES": "mscoree,mshtml=", **({"WINEPREFIX": os.environ["WINEPREFIX"]}
                                                      if "WINEPREFIX" in os.environ else {})}
    done = subprocess.run([wine, str(win_exe), *_windows_args(args)], capture_output=True, text=True, timeout=600,
                          env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    got, ref = _host_rows(done.stdout), _host_rows(linux.stdout)
    assert got.shape == ref.shape == (N + 1, 1 + len(record))
    assert np.abs(ref[:, 1]).max() > 0                                   # the train loads the bridge
    scale = np.maximum(np.abs(ref).max(axis=0), 1e-300)
    rel = (np.abs(got - ref) / scale).max()
    print(f"Windows DLLs under Wine vs Linux: max relative difference {rel:.3g} over {ref.size} values")
    assert rel <= 1e-12


@pytest.mark.slow
def test_the_fmi3_windows_dll_under_wine_gives_linux_s_results(tmp_path):
    """Scenario e's bridge as FMI 3.0 (binaries/x86_64-windows, built where MinGW-w64 is installed)
    through tests/native/fmi3_host.c, on Linux and under Wine: the same values. Slow: the DLL takes
    seconds to compile."""
    import dataclasses

    from fmpy import read_model_description

    mingw, wine = shutil.which("x86_64-w64-mingw32-gcc"), _wine()
    if mingw is None or wine is None:
        pytest.skip("needs x86_64-w64-mingw32-gcc and wine (Debian packages gcc-mingw-w64-x86-64, wine64)")
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    scenario = vbi.load_scenario(SCENARIO)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("VBI_CROSS_COMPILE", "1")
        system = vbi.to_system(dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, fmi=3)),
                               tmp_path / "fmus")
    fmu = next(i.path for i in system.instances if i.name == "bridge")
    md = read_model_description(str(fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    folder = tmp_path / "bridge"
    with zipfile.ZipFile(fmu) as z:
        z.extractall(folder)
    host = ROOT / "tests/native/fmi3_host.c"
    includes = ["-I", str(ROOT / "vbi_common/native/fmi2"), "-I", str(ROOT / "vbi_common/native/fmi3")]
    subprocess.run([cc, "-std=c99", "-O2", *includes, "-o", str(tmp_path / "fmi3_host"), str(host), "-ldl"],
                   check=True, capture_output=True, text=True, timeout=120)
    subprocess.run([mingw, "-std=c99", "-O2", *includes, "-o", str(tmp_path / "fmi3_host.exe"), str(host)],
                   check=True, capture_output=True, text=True, timeout=120)
    args = [md.coSimulation.modelIdentifier, md.instantiationToken, repr(H), str(N),
            f"{vr['contact[1].s']}=0+70", f"{vr['contact[1].v']}=70", f"{vr['contact[1].Fz']}=-1e5",
            str(vr["monitor.mid.uz"]), str(vr["contact[1].uz"])]
    linux = subprocess.run([str(tmp_path / "fmi3_host"), str(folder), *args], capture_output=True, text=True,
                           timeout=300)
    assert linux.returncode == 0, linux.stderr
    env = {"PATH": os.environ.get("PATH", ""), "HOME": os.environ.get("HOME", "/tmp"), "WINEDEBUG": "-all",
           "WINEDLLOVERRIDES": "mscoree,mshtml="}
    done = subprocess.run([wine, str(tmp_path / "fmi3_host.exe"), f"Z:{folder}", *args], capture_output=True,
                          text=True, timeout=600, env=env)
    assert done.returncode == 0, done.stderr[-3000:]
    got, ref = _host_rows(done.stdout), _host_rows(linux.stdout)
    assert got.shape == ref.shape == (N + 1, 3) and np.abs(ref[:, 1]).max() > 0
    assert (np.abs(got - ref) / np.abs(ref).max(axis=0)).max() <= 1e-12
