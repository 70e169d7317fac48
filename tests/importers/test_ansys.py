"""ANSYS MAPDL .full import: the real file shipped with ansys-mapdl-reader (REFERENCES.md R6)."""

from pathlib import Path

import numpy as np
import pytest

from bridge_fmu.reduction.modal import DENSE_MAX_DOFS, solve_eigenmodes
from bridge_fmu.spec.imported import ImportSpec
from bridge_fmu.spec.units import UNIT_SYSTEMS
from tests.eigen_accuracy import assert_same_frequencies
from vbi_common.errors import ScenarioError

#: REFERENCES.md R6: the package's own known_result, Hz.
R6_HZ = [1283.200, 1283.200, 5781.975, 6919.399, 6919.399, 10172.615]
#: The centre line x = y = 0.5 of HexBeam.cdb, from the clamped end z = 0 to z = 5.
CENTRE_LINE = (19,) + tuple(range(285, 304)) + (40,)


@pytest.fixture(scope="module")
def examples():
    from ansys.mapdl.reader import examples
    return examples


@pytest.fixture(scope="module")
def si(examples):
    """The file read in SI units without nodes, and its six lowest frequencies (one dense solve)."""
    fe = _load(file=Path(examples.fullfile))
    return fe, _frequencies(fe)


def _load(**kw):
    from bridge_fmu.model.importers.ansys import load_ansys
    return load_ansys(ImportSpec("ansys", **kw))


def _frequencies(fe, n=6):
    w2, _ = solve_eigenmodes(fe.K, fe.M, n, None)
    return np.sqrt(w2) / (2 * np.pi)


def test_r6_frequencies_and_path(examples, si):
    fe = _load(file=Path(examples.fullfile), nodes=Path(examples.hexarchivefile), vertical_dof="UX",
               path_nodes=(CENTRE_LINE,))
    assert fe.n_dofs == 963 - 63
    # nodes and a path do not change K and M (compared entry by entry), so the frequencies are the SI read's
    fe_si, f_si = si
    assert (fe.K != fe_si.K).nnz == 0 and (fe.M != fe_si.M).nnz == 0
    assert np.round(f_si, 3).tolist() == R6_HZ
    assert fe.paths[0].length == pytest.approx(5.0)
    assert fe.paths[0].w_dof[0] == -1 and np.all(fe.paths[0].w_dof[1:] >= 0)   # node 19 is clamped
    assert np.count_nonzero(fe.vertical) == 300 and set(d for _, d in fe.dof_labels) == {"UX", "UY", "UZ"}


def test_units_scale_frequencies_consistently(examples, si, tmp_path):
    """The same numbers read as mm-t-s: K/M unchanged for translations, so the same frequencies."""
    fe_si, f_si = si
    fe = _load(file=Path(examples.fullfile), units=UNIT_SYSTEMS["mm-t-s"])
    # Two dense solves (900 DOFs <= DENSE_MAX_DOFS: LAPACK, no convergence tolerance) of K and M
    # scaled by 1e3 each: equal up to round-off of the largest eigenvalue, eps w2_max / w2_i
    # relative (tests/eigen_accuracy.py), which is 1.4e-8 for the lowest mode of this model
    # (w2_max / w2_1 = 6.5e7), not bit for bit: they differed by 3.8e-9 in f (1283.20037254
    # against 1283.20036763 Hz), beyond the rtol = 1e-9 this compared at before.
    assert fe.n_dofs <= DENSE_MAX_DOFS
    assert_same_frequencies(_frequencies(fe), f_si, fe_si.K, fe_si.M)
    assert fe.M.diagonal().max() == pytest.approx(1e3 * fe_si.M.diagonal().max())


def test_csv_nodes_and_unknown_node(examples, tmp_path):
    from ansys.mapdl.reader import Archive
    a = Archive(examples.hexarchivefile, parse_vtk=False, read_eblock=False)
    csv = tmp_path / "nodes.csv"
    csv.write_text("node,x,y,z\n" + "".join(f"{n},{x},{y},{z}\n" for n, (x, y, z) in zip(a.nnum, a.nodes)))
    fe = _load(file=Path(examples.fullfile), nodes=csv, vertical_dof="UY", path_nodes=(CENTRE_LINE,))
    assert fe.paths[0].length == pytest.approx(5.0)
    with pytest.raises(ScenarioError, match=r"bridge.path\[1\].nodes: node ids \[9999\] are not in .*nodes.csv"):
        _load(file=Path(examples.fullfile), nodes=csv, path_nodes=((19, 9999),))
    with pytest.raises(ScenarioError, match=r"bridge.path\[1\].nodes: a path needs node coordinates"):
        _load(file=Path(examples.fullfile), path_nodes=(CENTRE_LINE,))


def test_wrong_files_are_named(examples, tmp_path):
    junk = tmp_path / "junk.full"
    junk.write_bytes(b"not an ansys file" * 10)
    with pytest.raises(ScenarioError, match=r"bridge.file: .*junk.full is not a readable MAPDL binary file"):
        _load(file=junk)
    with pytest.raises(ScenarioError, match=r"bridge.file: .*file.rst is a MAPDL .*, expected a .full file"):
        _load(file=Path(examples.rstfile))
