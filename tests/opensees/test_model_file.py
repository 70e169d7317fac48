"""OpenSees model files: ``vbi modes`` against the analytic beam, and every documented error.

``vbi`` runs in this process (``main(argv)``, as tests/orchestrator/test_cli.py does): a
subprocess per call paid the interpreter and import start-up each time.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from bridge_fmu.build import modal_model
from bridge_fmu.spec.bridge import load_bridge_spec
from orchestrator.cli.main import main
from tests.eigen_accuracy import assert_same_frequencies
from vbi_common.errors import ScenarioError

ROOT = Path(__file__).resolve().parents[2]
MODELS = Path(__file__).resolve().parent / "models"
SS_BEAM = MODELS / "ss_beam_25m.py"
SS_BEAM_3D = MODELS / "ss_beam_3d.py"
L, EI, MU = 25.0, 3.5e10 * 1.3901, 18358.0


def analytic_hz(n: int) -> np.ndarray:
    j = np.arange(1, n + 1)
    return j**2 * math.pi / (2 * L**2) * math.sqrt(EI / MU)


@pytest.fixture
def vbi(capsys, monkeypatch):
    """``vbi ARGS`` run in folder ``cwd``: its exit code, stdout and stderr."""
    def run(*args, cwd):
        monkeypatch.chdir(cwd)
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return SimpleNamespace(returncode=code, stdout=out, stderr=err)
    return run


def scenario(tmp_path: Path, model: Path, extra: str = "", name: str = "s.toml") -> Path:
    f = tmp_path / name
    f.write_text(f'[bridge]\ntype = "opensees"\nmodel = "{model}"\n{extra}', encoding="utf-8")
    return f


@pytest.mark.parametrize("model", [SS_BEAM, SS_BEAM_3D], ids=["2d", "3d"])
def test_vbi_modes_gives_the_analytic_frequencies(tmp_path, model, vbi):
    r = vbi("modes", scenario(tmp_path, model, "modes = 6\n"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    got = np.array([float(x) for x in re.findall(r"^\s+\d+\s+eigen\s+(\S+)", r.stdout, flags=re.M)])
    assert got.size == 6
    assert np.allclose(got, analytic_hz(6), rtol=1e-4, atol=0), (got, analytic_hz(6))
    assert f"OpenSees model {model.name}, 80 equations, 40 elements" in r.stdout


def test_mass_and_stiffness_are_opensees_own_assembly(tmp_path):
    """The consistent mass of the 40 elasticBeamColumn elements and the beam stiffness, in SI."""
    fe = modal_model(load_bridge_spec(scenario(tmp_path, SS_BEAM, "modes = 4\n"))).fe
    le = L / 40
    w_total = fe.vertical @ (fe.M @ fe.vertical)            # mass seen by a rigid vertical motion of the free DOFs
    # nodes 2..40 carry w; the consistent mass of a rigid translation of those nodes: mu le (39 - 2 * 27/420 ...)
    rigid = np.zeros(41)
    rigid[1:40] = 1.0
    from bridge_fmu.model.fe import beam_element_matrices
    _, m_e = beam_element_matrices(EI, MU, le)
    expected = sum(np.array([rigid[e], 0, rigid[e + 1], 0]) @ m_e @ np.array([rigid[e], 0, rigid[e + 1], 0])
                   for e in range(40))
    assert w_total == pytest.approx(expected, rel=1e-12)
    k_e, _ = beam_element_matrices(EI, MU, le)
    assert fe.K.diagonal().max() == pytest.approx(2 * k_e[0, 0], rel=1e-12)   # an interior w DOF


def test_units_of_the_model_file_are_converted(tmp_path):
    """The same beam in kN, m, tonne gives the same frequencies and SI matrices."""
    text = SS_BEAM.read_text(encoding="utf-8").replace("E = 3.5e10", "E = 3.5e7").replace(
        "MU = 18358.0", "MU = 18.358").replace('units = "SI"', 'units = "m-t-s"')
    model = tmp_path / "beam_kN.py"
    model.write_text(text, encoding="utf-8")
    si = modal_model(load_bridge_spec(scenario(tmp_path, SS_BEAM, "modes = 3\n", "a.toml")))
    kn = modal_model(load_bridge_spec(scenario(tmp_path, model, "modes = 3\n", "b.toml")))
    # two eigen-solves of matrices equal only to round-off after the unit conversion: equal to
    # the eigensolver's round-off, eps w2_max / w2_i relative (tests/eigen_accuracy.py; 2.3e-10
    # here), not to the rtol = 1e-12 this compared at before (np.allclose's atol = 1e-8 Hz hid it)
    assert_same_frequencies(kn.frequency_hz, si.frequency_hz, si.fe.K, si.fe.M)
    assert abs(kn.fe.K - si.fe.K).max() <= 1e-9 * abs(si.fe.K).max()


def bad_model(tmp_path: Path, body: str) -> Path:
    f = tmp_path / "bad_model.py"
    f.write_text("import openseespy.opensees as ops\nops.wipe()\nops.model('basic', '-ndm', 2, '-ndf', 3)\n"
                 "for i in range(5):\n    ops.node(i + 1, 2.0 * i, 0.0)\n"
                 "ops.fix(1, 1, 1, 0)\nops.fix(5, 0, 1, 0)\nops.geomTransf('Linear', 1)\n" + body, encoding="utf-8")
    return f


BEAMS = ("for i in range(4):\n"
         "    ops.element('elasticBeamColumn', i + 1, i + 1, i + 2, 1.0, 3e10, 1.0, 1, '-mass', 100.0)\n")


@pytest.mark.parametrize("body, message", [
    (BEAMS, "defines no `paths`: give the deck nodes of each path in order"),
    (BEAMS + "paths = [[1, 2, 3, 99]]\n", "paths[1]: node tags [99] are not in the model"),
    (BEAMS + "paths = [[1, 2, 2, 3]]\n", "paths[1]: a node tag appears twice"),
    (BEAMS + "paths = [[1, 3, 4, 5]]\n", "paths[1]: no element connects nodes 1 and 3"),
    ("ops.uniaxialMaterial('Elastic', 1, 1e6)\n" + BEAMS.replace("range(4)", "range(3)")
     + "ops.element('Truss', 4, 4, 5, 1.0, 1)\npaths = [[1, 2, 3, 4, 5]]\n",
     "element(s) [4] between nodes 4 and 5 are ['Truss']"),
    (BEAMS + "paths = [1, 2, 3, 4, 5]\nvertical_dof = 3\n",
     "vertical_dof = 3: expected a translational DOF from 1 to 2"),
    (BEAMS + "paths = [[1, 2, 3, 4, 5]]\nunits = 'furlongs'\n", "unknown unit system 'furlongs'"),
    ("ops.node(6, 10.0, 1.0)\nops.element('elasticBeamColumn', 9, 5, 6, 1.0, 3e10, 1.0, 1)\n" + BEAMS
     + "paths = [[1, 2, 3, 4, 5, 6]]\n", "the segment from node 5 to 6 is not horizontal"),
    (BEAMS + "x = 1 / 0\npaths = [[1, 2]]\n", "running the model file failed: line 11: ZeroDivisionError"),
])
def test_a_bad_model_file_is_named_with_the_item(tmp_path, body, message):
    spec = load_bridge_spec(scenario(tmp_path, bad_model(tmp_path, body), "modes = 2\n"))
    with pytest.raises(ScenarioError) as err:
        modal_model(spec)
    text = str(err.value)
    assert "bridge.model" in text and "bad_model.py" in text, text
    assert message in text, text


def test_bad_keys_are_listed_together(tmp_path, vbi):
    f = tmp_path / "bad.toml"
    f.write_text('[bridge]\ntype = "opensees"\nmodel = "missing.py"\nroute = "opensees"\n'
                 '[bridge.opensees]\nalpha = 0.9\nsolver = "x"\nalgorithm = "Magic"\ntime_step = -1\n'
                 '[[bridge.path]]\nnodes = [1, 2]\n', encoding="utf-8")
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 2
    for text in ("bridge.model: file not found", "bridge.opensees.alpha: applies to integrator = \"hht\" only",
                 "bridge.opensees.solver: unknown key",
                 "bridge.opensees.algorithm: unknown algorithm 'Magic'; expected one of ['Newton'",
                 "bridge.opensees.time_step: must be > 0 s, got -1.0",
                 "bridge.path: an OpenSees model names its paths in its file"):
        assert text in r.stderr, r.stderr
    f.write_text('[bridge]\ntype = "beam"\nspans = [10.0]\nEI = 1e9\nmass_per_length = 1e3\nroute = "opensees"\n',
                 encoding="utf-8")
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 2 and "bridge.route: route = \"opensees\" needs type = \"opensees\"" in r.stderr, r.stderr
    f.write_text(f'[bridge]\ntype = "opensees"\nmodel = "{SS_BEAM}"\n[bridge.opensees]\n', encoding="utf-8")
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 2 and "bridge.opensees: the [bridge.opensees] table applies to route" in r.stderr
