"""The native bridge FMU in our C host (tests/native/native_host.c), with no environment
variables: the same history as fmpy's loop, bit for bit; several instances in threads,
state restore and fmi2Reset bit-identical; and the whole run under valgrind memcheck."""

from __future__ import annotations

import os
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest
from bridge_native_lib import build_pair

ROOT = Path(__file__).resolve().parents[2]
HOST = Path(__file__).resolve().parent / "native_host.c"
H = 1e-3
N = 800
#: name -> (a, b): input a + b t of the host's loop. Contacts 3 and 4 start off the deck.
INPUTS = {}
for _k in range(1, 5):
    INPUTS.update({f"contact[{_k}].s": (-3.0 * _k, 20.0), f"contact[{_k}].v": (20.0, 0.0),
                   f"contact[{_k}].Fz": (-5.0e4 * _k, -1.0e3), f"contact[{_k}].dFz": (-1.0e3, 0.0)})

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on PATH; apt-get install gcc")
    from tests.native.c_objects import host_program

    exe = host_program(cc, HOST, tmp_path_factory)      # compiled once per session
    return exe


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("host_fmu")
    nat, _ = build_pair("two_paths_damped", tmp)
    with zipfile.ZipFile(nat) as z:
        z.extractall(tmp / "unzipped")
    return tmp / "unzipped", nat


def outputs_of(fmu):
    from fmpy import read_model_description
    return [v.name for v in read_model_description(str(fmu)).modelVariables if v.causality == "output"]


def host_args(host, folder, outputs, n=N, flags=()):
    args = [str(host), *flags, str(folder), repr(H), str(n)]
    args += [f"{name}={a!r}" + (f"{b:+.17g}*t" if b else "") for name, (a, b) in INPUTS.items()]
    return args + list(outputs)


def fmpy_history(fmu, outputs, n=N):
    from bridge_native_lib import Slave
    s = Slave(fmu, "reference")
    rows = []
    try:
        for i in range(n + 1):
            t = i * H
            s.set({name: a + b * t for name, (a, b) in INPUTS.items()})
            rows.append([t, *s.get(outputs)])
            if i < n:
                s.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
    finally:
        s.close()
    return np.array(rows)


def read_csv(text, outputs):
    lines = text.strip().splitlines()
    assert lines[0].split(",") == ["time", *outputs]
    return np.array([[float(x) for x in line.split(",")] for line in lines[1:]])


def test_c_host_without_environment_equals_fmpy_bit_for_bit(host, fmu_dir):
    folder, fmu = fmu_dir
    outputs = outputs_of(fmu)
    proc = subprocess.run(host_args(host, folder, outputs, flags=("--threads", "3", "--state", "--reset")),
                          capture_output=True, text=True, env={}, timeout=300)
    assert proc.returncode == 0, proc.stderr
    got = read_csv(proc.stdout, outputs)
    ref = fmpy_history(fmu, outputs)
    assert got.tobytes() == ref.tobytes()
    uz4 = got[:, 1 + outputs.index("contact[4].uz")]
    assert uz4[0] == 0.0 and uz4.min() < 0.0        # off the deck (rigid ground), then on it


def test_valgrind_memcheck_of_the_host_run(host, fmu_dir):
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (Debian package valgrind)")
    folder, fmu = fmu_dir
    outputs = outputs_of(fmu)
    cmd = [valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
           *host_args(host, folder, outputs, n=200, flags=("--threads", "2", "--state", "--reset"))]
    proc = subprocess.run(cmd, capture_output=True, text=True, env={}, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    assert "definitely lost: 0 bytes" in proc.stderr or "All heap blocks were freed" in proc.stderr
