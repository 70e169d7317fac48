"""Fuzz the native bridge FMU's library (tests/native/bridge_native_fuzz.py in a
subprocess): random FMI call sequences and values never crash it, every fmi2Error
comes with a message, no GetReal returns a non-finite number with an OK status; valid
random inputs (contacts on and far off every path) always give OK and finite outputs."""

from __future__ import annotations

import subprocess
import sys
import zipfile
from pathlib import Path

import pytest
from bridge_native_lib import build_pair_from_npz, regimes_npz

DRIVER = Path(__file__).resolve().parent / "bridge_native_fuzz.py"
pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def fmu_dir(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("fuzz")
    npz, ports = regimes_npz(3)
    nat, _ = build_pair_from_npz(npz, ports, tmp)
    with zipfile.ZipFile(nat) as z:
        z.extractall(tmp / "unzipped")
    return tmp / "unzipped"


@pytest.mark.parametrize("mode, seed, calls", [("chaos", 11, 15000), ("chaos", 12, 15000), ("valid", 13, 3000)])
def test_fuzz(fmu_dir, mode, seed, calls):
    proc = subprocess.run([sys.executable, str(DRIVER), str(fmu_dir), str(seed), str(calls), mode],
                          capture_output=True, text=True, timeout=300)
    print(proc.stdout)
    assert proc.returncode == 0, (
        f"exit {proc.returncode} (a negative code is a crash by signal):\n{proc.stderr[-3000:]}")
    assert "calls" in proc.stdout
