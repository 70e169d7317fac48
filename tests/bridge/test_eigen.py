"""Tier 1: spectrum slicing (bridge_fmu/reduction/eigen.py) against dense eigensolutions, on a clustered spectrum."""

import numpy as np
import pytest
import scipy.linalg as la

from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam
from bridge_fmu.reduction import eigen


@pytest.fixture(scope="module")
def viaduct():
    """60 equal spans: the first 60 modes lie within a few percent of one frequency."""
    n = 60
    fe = assemble_beam(Beam([25.0] * n, [BeamSection(4.8654e10, 18358.0)] * n, [SUPPORTS["pinned"]] * (n + 1), 8))
    w_dense = la.eigh(fe.K.toarray(), fe.M.toarray(), eigvals_only=True)
    return fe, w_dense


def test_sturm_counts_equal_the_dense_spectrum(viaduct):
    fe, w = viaduct
    p = eigen._Pencil(fe.K, fe.M)
    for sigma in (0.5 * w[0], 0.5 * (w[0] + w[1]), 0.5 * (w[59] + w[60]), 0.5 * (w[130] + w[131]), 1.01 * w[200]):
        assert p.count(sigma) == np.count_nonzero(w < sigma)


def test_lowest_modes_of_a_clustered_spectrum(viaduct, monkeypatch):
    fe, w = viaduct
    monkeypatch.setattr(eigen, "SLICE_MODES", 25)            # several slices inside the cluster
    monkeypatch.setattr(eigen, "ONE_SHIFT_MAX_WORK", 0)      # (a model this small would take one shift)
    w2, V, info = eigen.lowest_eigenpairs(fe.K, fe.M, 100, None)
    assert info["slices"] >= 3 and info["sturm_check"] >= 100
    assert np.max(np.abs(w2 - w[:100]) / w[:100]) < 1e-9
    r = fe.K @ V - (fe.M @ V) * w2
    assert np.max(np.linalg.norm(r, axis=0) / np.linalg.norm(fe.K @ V, axis=0)) < 1e-8
    G = V.T @ (fe.M @ V)
    G /= np.sqrt(np.outer(np.diag(G), np.diag(G)))
    assert np.max(np.abs(G - np.eye(100))) < 1e-8              # M-orthogonal across slices too


def test_all_modes_below_a_limit(viaduct):
    fe, w = viaduct
    limit = 0.5 * (w[74] + w[75])
    w2, _, _ = eigen.lowest_eigenpairs(fe.K, fe.M, None, limit)
    assert w2.size == 75 and np.allclose(w2, w[:75], rtol=1e-9)
    w2, _, _ = eigen.lowest_eigenpairs(fe.K, fe.M, 30, limit)       # both: the fewer
    assert w2.size == 30


def test_the_same_modes_on_every_run(viaduct):
    fe, _ = viaduct
    a = eigen.lowest_eigenpairs(fe.K, fe.M, 40, None)
    b = eigen.lowest_eigenpairs(fe.K, fe.M, 40, None)
    assert a[0].tobytes() == b[0].tobytes() and a[1].tobytes() == b[1].tobytes()


def test_one_shift_below_the_spectrum_gives_the_same_modes(viaduct, monkeypatch):
    fe, w = viaduct
    w2, V, info = eigen.lowest_eigenpairs(fe.K, fe.M, 100, None)
    assert info["slices"] == 1 and info["sturm_check"] == 100
    assert np.max(np.abs(w2 - w[:100]) / w[:100]) < 1e-9
    monkeypatch.setattr(eigen, "ONE_SHIFT_MAX_WORK", 0)
    w2s, _, info = eigen.lowest_eigenpairs(fe.K, fe.M, 100, None)
    assert info["slices"] > 1 and np.max(np.abs(w2 - w2s) / w2s) < 1e-10
