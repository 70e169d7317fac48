"""A genuine fmi2Error mid-run, from an FMU written in C (pythonfmu cannot return one).

The FMU (tests/fmu_sources/c_fail) is a clock whose doStep returns fmi2Error once the
step would reach ``fail_at``; it is compiled with gcc in the test. `vbi run` on a
system file with it must exit 1, name the time, the FMU and the function, and keep
the results up to the failure on disk.
"""

import csv
import shutil
import subprocess
import zipfile
from pathlib import Path

import numpy as np
import pytest

from orchestrator.cli.main import main

ROOT = Path(__file__).resolve().parents[2]
SRC = ROOT / "tests" / "fmu_sources" / "c_fail"
HEADERS = ROOT / "vbi_common" / "native" / "fmi2"      # the FMI 2.0 headers, vendored once


@pytest.fixture(scope="module")
def c_fmu(tmp_path_factory):
    if shutil.which("gcc") is None:
        pytest.skip("gcc is not installed (Debian package gcc): cannot compile the C test FMU")
    d = tmp_path_factory.mktemp("cfail")
    so = d / "CFail.so"
    subprocess.run(["gcc", "-shared", "-fPIC", "-O2", f"-I{HEADERS}", "-o", str(so), str(SRC / "fail.c")], check=True)
    fmu = d / "CFail.fmu"
    with zipfile.ZipFile(fmu, "w") as z:
        z.write(SRC / "modelDescription.xml", "modelDescription.xml")
        z.write(so, "binaries/linux64/CFail.so")
    return fmu


def test_fmi2_error_stops_the_run_and_keeps_results(c_fmu, tmp_path, capsys):
    system = tmp_path / "system.toml"
    system.write_text(f"""
name = "a clock that fails"
[[fmu]]
name = "clock"
path = "{c_fmu}"
parameters = {{ fail_at = 0.5 }}
[coupling]
step = 0.01
scheme = "jacobi"
[run]
stop_time = 1.0
[outputs]
variables = ["clock.t"]
""")
    out = tmp_path / "out"
    assert main(["run", str(system), "--out", str(out), "-q", "--no-plot"]) == 1
    err = capsys.readouterr().err
    assert "t = 0.49 s" in err and "FMU 'clock'" in err and "fmi2DoStep" in err and "fmi2Error" in err
    assert "results up to that point are in" in err
    with open(out / "results.csv") as f:
        rows = list(csv.reader(f))
    t = np.array([float(r[0]) for r in rows[1:]])
    assert t[0] == 0.0 and t[-1] == pytest.approx(0.49) and t.size == 50
    assert (out / "summary.json").is_file()
