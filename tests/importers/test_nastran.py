"""NASTRAN OP4 + BDF import: a simply supported frame beam against its analytic frequencies."""


import numpy as np
import pytest

from bridge_fmu.model.importers.nastran import load_nastran
from bridge_fmu.reduction.modal import solve_eigenmodes
from bridge_fmu.spec.imported import ImportSpec
from bridge_fmu.spec.units import UNIT_SYSTEMS
from tests.importers.nastran_beam import L, analytic_frequencies, card, write_model
from vbi_common.errors import ScenarioError


def _spec(d, **kw):
    kw.setdefault("path_nodes", (tuple(d["ids"]),))
    return ImportSpec("nastran", op4=d["op4"], bdf=d["bdf"], vertical_dof="T3", **kw)


def _frequencies(fe, n=8):
    w2, _ = solve_eigenmodes(fe.K, fe.M, n, None)
    return np.sqrt(w2) / (2 * np.pi)


@pytest.mark.parametrize("kaa", [False, True], ids=["KGG", "KAA"])
@pytest.mark.parametrize("units", ["SI", "mm-t-s"])
def test_beam_frequencies_analytic(tmp_path, kaa, units):
    u = UNIT_SYSTEMS[units]
    d = write_model(tmp_path, 100, u.length, u.mass, kaa=kaa)
    fe = load_nastran(_spec(d, units=u))
    f = _frequencies(fe)
    assert np.allclose(f, analytic_frequencies(8), rtol=1e-4, atol=0)
    assert fe.paths[0].length == pytest.approx(L, rel=1e-12)
    # rigid vertical translation: the free T3 DOFs; its modal mass is the beam's minus the supports' share
    assert np.count_nonzero(fe.vertical) == 99
    assert fe.vertical @ (fe.M @ fe.vertical) == pytest.approx(18358.0 * L * 0.99, rel=0.02)


def _edit_bdf(d, old, new):
    text = d["bdf"].read_text()
    assert old in text
    d["bdf"].write_text(text.replace(old, new))


def test_missing_constraint_is_rigid_motion(tmp_path):
    d = write_model(tmp_path, 10)
    _edit_bdf(d, card("SPC1", 7, "1234", d["ids"][0]), "")
    with pytest.raises(ScenarioError,
                       match=r"bridge.op4: .*beam.op4: the constraints leave a translation along X free"):
        load_nastran(_spec(d))


def test_several_spc_sets_need_a_choice(tmp_path):
    d = write_model(tmp_path, 40)
    _edit_bdf(d, "ENDDATA", card("SPC1", 8, "123456", d["ids"][5]) + "ENDDATA")
    with pytest.raises(ScenarioError, match=r"bridge.spc: .*defines SPC sets \[7, 8\]; say which one"):
        load_nastran(_spec(d))
    fe = load_nastran(_spec(d, spc=7))
    assert np.allclose(_frequencies(fe, 3), analytic_frequencies(3), rtol=1e-4)
    with pytest.raises(ScenarioError, match=r"bridge.spc: .*has no SPC set 9"):
        load_nastran(_spec(d, spc=9))


def test_unknown_path_node_and_unsupported_cards(tmp_path):
    d = write_model(tmp_path, 10)
    with pytest.raises(ScenarioError, match=r"bridge.path\[1\].nodes: node ids \[99\] are not in .*beam.bdf"):
        load_nastran(_spec(d, path_nodes=((d["ids"][0], 99),)))
    _edit_bdf(d, "ENDDATA", card("RBE2", 900, d["ids"][1], "123", d["ids"][2]) + "ENDDATA")
    with pytest.raises(ScenarioError, match=r"bridge.bdf: .*holds \['RBE2'\]"):
        load_nastran(_spec(d))


def test_kaa_size_mismatch_names_autospc(tmp_path):
    d = write_model(tmp_path, 10, kaa=True)
    _edit_bdf(d, card("SPC1", 7, "23", d["ids"][-1]), card("SPC1", 7, "236", d["ids"][-1]))
    with pytest.raises(ScenarioError, match=r"bridge.op4: .*KAA has 60 rows but .*leaves 59 free DOFs.*AUTOSPC"):
        load_nastran(_spec(d))


def test_asymmetric_and_negative_mass(tmp_path):
    from pyyeti.nastran import op4
    d = write_model(tmp_path, 4)
    data = op4.read(str(d["op4"]))
    K, M = data["kgg"], data["mgg"]
    K2 = K.copy()
    K2[8, 14] *= 1.01
    op4.write(str(d["op4"]), {"KGG": K2, "MGG": M})
    with pytest.raises(ScenarioError, match=r"bridge.op4: .*beam.op4: the stiffness matrix KGG is not symmetric"):
        load_nastran(_spec(d))
    M2 = M.copy()
    M2[8, 8] = -1.0
    op4.write(str(d["op4"]), {"KGG": K, "MGG": M2})
    with pytest.raises(ScenarioError, match=r"negative mass -1 on the diagonal at node 111 DOF T3"):
        load_nastran(_spec(d))
    op4.write(str(d["op4"]), {"KXX": K, "MGG": M})
    with pytest.raises(ScenarioError, match=r"has matrices \['KXX', 'MGG'\], expected KGG/MGG or KAA/MAA"):
        load_nastran(_spec(d))


def test_rotated_displacement_system_on_path(tmp_path):
    """A path grid whose displacement system (CD) turns T3 away from the basic Z is refused."""
    d = write_model(tmp_path, 4)
    g = d["ids"][2]
    text = d["bdf"].read_text().splitlines(keepends=True)
    i = next(k for k, line in enumerate(text) if line.startswith(f"GRID    {g:<8}"))
    text[i] = card("GRID", g, "", 12.5, 0.0, 0.0, 5)
    # CORD2R 5: local z along basic Y, local x along basic Z
    text.insert(2, card("CORD2R", 5, "", 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0))
    d["bdf"].write_text("".join(text))
    with pytest.raises(ScenarioError, match=rf"bridge.path\[1\].nodes: grid {g}: its T3 is not along the basic Z"):
        load_nastran(_spec(d))
