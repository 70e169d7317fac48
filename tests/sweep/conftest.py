"""Small, fast scenarios for the sweep tests (each run a fraction of a second)."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

#: A sprung mass over a 10 m beam: 0.4 to 0.5 s of simulated time at h = 2 ms.
SPRUNG = """\
name = "sweep test: sprung mass over a 10 m beam"

[bridge]
type = "beam"
spans = [10.0]
EI = 2.0e9
mass_per_length = 5000.0
elements_per_span = 10
modes = 3
damping_ratio = 0.01

[[bridge.monitor]]
name = "mid"
s = 5.0

[vehicle]
type = "sprung_mass"
speed = 20.0
mass = 5000.0
stiffness = 1.0e6

[coupling]
step = 2e-3
scheme = "gauss-seidel"

[run]
output_interval = 2e-3
"""

#: A quarter car on an ISO 8608 class C road over the same beam.
ROUGH = """\
name = "sweep test: quarter car on a random road"

[bridge]
type = "beam"
spans = [10.0]
EI = 2.0e9
mass_per_length = 5000.0
elements_per_span = 10
modes = 3
damping_ratio = 0.01

[[bridge.monitor]]
name = "mid"
s = 5.0

[vehicle]
type = "quarter_car"
speed = 20.0
body_mass = 3000.0
wheel_mass = 400.0
suspension_stiffness = 3.0e5
suspension_damping = 1.0e4
tyre_stiffness = 1.6e6
irregularity = { type = "iso8608", class = "C", seed = 1, min_frequency = 0.05, max_frequency = 2.0, harmonics = 100 }

[coupling]
step = 2e-3
scheme = "gauss-seidel"

[run]
output_interval = 2e-3
"""


@pytest.fixture(scope="session")
def sweep_files(tmp_path_factory) -> dict[str, Path]:
    d = tmp_path_factory.mktemp("sweep_scenarios")
    out = {}
    for name, text in (("sprung", SPRUNG), ("rough", ROUGH)):
        p = d / f"{name}.toml"
        p.write_text(text)
        out[name] = p
    return out


@pytest.fixture(scope="session")
def fmu_cache(tmp_path_factory) -> Path:
    return tmp_path_factory.mktemp("sweep_fmus")


@pytest.fixture(autouse=True)
def _cache_env(fmu_cache, monkeypatch):
    monkeypatch.setenv("VBI_FMU_CACHE", str(fmu_cache))
    yield


ROOT = Path(__file__).resolve().parents[2]
ENV = {**os.environ, "PYTHONPATH": str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", "")}
