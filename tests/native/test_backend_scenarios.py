"""Every scenario of the suite runs alike with the native and the pythonfmu FMUs.

Each scenario of ``scenarios/`` is run twice with the same master, once with
``[run] backend = "python"`` (pythonfmu FMUs over the Python kernels, the readable
reference) and once with ``"native"`` (the C runtime); every recorded series must
agree to 1e-10 relative L2. The scenarios with a golden history
(tests/orchestrator/golden.py: ``SCENARIOS``) are also held to it, each backend to its
own. The slow scenarios run with ``--run-slow``.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

import orchestrator as vbi
from bridge_fmu.routes.modal.native_fmu import resolve_backend
from tests.orchestrator import golden

ROOT = Path(__file__).resolve().parents[2]
SLOW = {"e2_ice3_eight_coaches_slow"}
TOLERANCE = 1e-10


def params():
    for p in sorted((ROOT / "scenarios").glob("*.toml")):
        yield pytest.param(p, id=p.stem, marks=[pytest.mark.slow] if p.stem in SLOW else [])


def run(scenario, backend: str, cache: Path):
    s = golden.backend_variant(scenario, backend)    # on the explicit exchange: see its docstring
    system = vbi.to_system(s, cache)
    return vbi.Orchestrator(system, vbi.run_options(s)).run(), system


@pytest.mark.skipif(resolve_backend("native") != "native", reason="no C compiler: the native backend is not built")
@pytest.mark.parametrize("path", list(params()))
def test_both_backends_give_the_same_histories(path, tmp_path_factory):
    cache = tmp_path_factory.getbasetemp() / "backend_fmus"
    scenario = vbi.load_scenario(path)
    ref, ref_system = run(scenario, "python", cache)
    got, got_system = run(scenario, "native", cache)
    for a, b in zip(ref_system.instances, got_system.instances):       # each FMU built with its backend
        if a.name == "bridge" and scenario.bridge.route != "modal":     # full, opensees: no native runtime
            continue
        assert a.path != b.path, f"{a.name}: the same FMU for both backends"
    assert got.columns == ref.columns and np.array_equal(got.time, ref.time)
    worst = {}
    for name in ref.columns:
        a, b = np.asarray(ref[name]), np.asarray(got[name])
        scale = np.linalg.norm(a)
        err = np.linalg.norm(b - a) / scale if scale > 0 else np.linalg.norm(b)
        worst[name] = err
    name = max(worst, key=worst.get)
    assert worst[name] <= TOLERANCE, f"{path.stem}: {name} differs by {worst[name]:.3g} relative L2"
    if path.stem in golden.SCENARIOS:
        for backend, result in (("python", ref), ("native", got)):
            name = golden.scenario_case(path.stem, backend)
            bad = golden.differences(golden.load(name), golden.history(result, golden.CASES[name].max_rows))
            assert not bad, f"{name}: " + "; ".join(bad[:8])
