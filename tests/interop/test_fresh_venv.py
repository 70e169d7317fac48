"""Tier 3: both FMUs run in a fresh virtual environment that holds fmpy and numpy, not vbi-cosim.

The venv is made once per session (``python -m venv``, no system site packages),
fmpy and numpy are pip-installed into it from PyPI, and ``venv_run.py`` (fmpy,
numpy and the standard library only) runs there in isolated mode (``-I``) from an
empty folder: the bridge under a moving force, the vehicle at rest, and both
coupled (the smooth sprung-mass case R2 of ../shared/REFERENCES.md). scipy is not
installed: the FMUs must not need it at run time.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import urllib.request
from pathlib import Path

import numpy as np
import pytest

from .interop_fmus import (
    STATIC_MIDSPAN_PER_N,
    MovingLoad,
    beam_table,
    bridge_spec,
    fmpy_history,
    max_relative_difference,
)

pytestmark = pytest.mark.integration

PACKAGES = ["fmpy", "numpy"]
R2_PEAK = -0.41855e-3        # m, R2 smooth road, c_v = 0, at t = 0.436 s
G = 9.81


def pypi_reachable() -> str | None:
    """None if https://pypi.org answers, else why not."""
    try:
        with urllib.request.urlopen("https://pypi.org/simple/fmpy/", timeout=15) as r:
            return None if r.status == 200 else f"PyPI answered HTTP {r.status}"
    except OSError as exc:
        return f"PyPI is not reachable ({exc})"


@pytest.fixture(scope="session")
def fresh_venv(tmp_path_factory):
    why = pypi_reachable()
    if why:
        pytest.skip(f"{why}; cannot build a fresh venv with {' and '.join(PACKAGES)}")
    root = tmp_path_factory.mktemp("fresh_venv")
    venv = root / "venv"
    subprocess.run([sys.executable, "-m", "venv", str(venv)], check=True, capture_output=True, timeout=120)
    python = venv / "bin" / "python"
    env = {k: v for k, v in os.environ.items() if not k.startswith(("PYTHON", "PIP_FIND_LINKS", "VIRTUAL_ENV"))}
    proc = subprocess.run([str(python), "-m", "pip", "install", "--disable-pip-version-check", "--no-input",
                           "--index-url", "https://pypi.org/simple", *PACKAGES],
                          capture_output=True, text=True, env=env, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-3000:]
    return python, env


@pytest.fixture(scope="module")
def r2_fmus(tmp_path_factory, vehicle_fmus):
    from bridge_fmu.build import build_bridge_fmu

    bridge = build_bridge_fmu(bridge_spec(beam_table(modes=20, elements_per_span=40)),
                              tmp_path_factory.mktemp("r2_bridge"), (1,))
    return bridge, vehicle_fmus["sprung_mass"]


def test_fmus_run_in_a_fresh_venv(fresh_venv, r2_fmus, tmp_path):
    python, env = fresh_venv
    bridge, vehicle = r2_fmus
    freeze = subprocess.run([str(python), "-m", "pip", "list", "--format=freeze"], capture_output=True, text=True,
                            env=env, check=True).stdout
    installed = {line.split("==")[0].lower() for line in freeze.split()}
    assert {"fmpy", "numpy"} <= installed and "scipy" not in installed and "vbi-cosim" not in installed
    print("fresh venv:", " ".join(line for line in freeze.split() if line.lower().startswith(("fmpy", "numpy"))))
    work = tmp_path / "empty"
    work.mkdir()
    out = tmp_path / "result.json"
    proc = subprocess.run([str(python), "-I", str(Path(__file__).with_name("venv_run.py")), str(bridge),
                           str(vehicle), str(out)], cwd=work, capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr[-3000:]
    result = json.loads(out.read_text())
    assert result["isolated"], "vbi-cosim was importable inside the fresh venv"
    assert Path(result["python"]).parent.parent == python.parent.parent

    # the bridge alone: same history as fmpy in this environment, a DAF about 1.1 (R1, alpha = 0.12)
    here = fmpy_history(bridge, 1e-3, 1200, MovingLoad(0.0, 25.0, -1.0e5).inputs, ["monitor.mid.uz"])[:, 1]
    there = np.array(result["moving_force"])
    print(f"bridge in the venv vs here: max relative difference {max_relative_difference(there, here):.3g}")
    assert max_relative_difference(there, here) <= 1e-9
    assert 1.05 < there.min() / (-1.0e5 * STATIC_MIDSPAN_PER_N) < 1.15

    # the vehicle alone on rigid flat ground: its weight, constant
    assert np.allclose(result["vehicle_at_rest"], -5750.0 * G, rtol=1e-12)

    # coupled: the R2 smooth-road peak
    coupled = np.array(result["coupled"])
    peak, t_peak = coupled.min(), coupled.argmin() * 1e-3
    print(f"coupled in the venv: peak midspan {peak * 1e3:.5f} mm at {t_peak:.3f} s (R2: -0.41855 mm at 0.436 s)")
    assert peak == pytest.approx(R2_PEAK, rel=5e-3)
    assert t_peak == pytest.approx(0.436, abs=5e-3)
