"""Tier 1: the substructured eigensolver (bridge_fmu/reduction/eigen_substructure.py) against dense eigensolutions,
on the clustered spectrum of a 80-span viaduct (the size threshold and the blocks made small for the test)."""

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp

from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam
from bridge_fmu.reduction import eigen_substructure as es
from bridge_fmu.reduction import modal


@pytest.fixture(scope="module")
def viaduct():
    """80 equal spans, 6 elements each (961 DOFs): the first 80 modes within a few percent."""
    n = 80
    fe = assemble_beam(Beam([25.0] * n, [BeamSection(4.8654e10, 18358.0)] * n, [SUPPORTS["pinned"]] * (n + 1), 6))
    w_dense = la.eigh(fe.K.toarray(), fe.M.toarray(), eigvals_only=True, subset_by_index=[0, 199])
    return fe, w_dense


@pytest.fixture
def small(monkeypatch):
    monkeypatch.setattr(es, "MIN_DOFS", 500)
    monkeypatch.setattr(es, "BLOCK_DOFS", 40)


def test_lowest_modes_inside_a_cluster(viaduct, small):
    fe, w = viaduct
    w2, V, info = es.substructured_eigenpairs(fe.K, fe.M, 60)              # inside the first cluster
    assert info["method"] == "substructured" and info["sturm_check"] == 60 and info["residual"] <= es.RESIDUAL_TOL
    np.testing.assert_allclose(w2, w[:60], rtol=1e-9)
    Vn = V / np.sqrt(np.einsum("ij,ij->j", V, fe.M @ V))
    np.testing.assert_allclose(Vn.T @ (fe.M @ Vn), np.eye(60), atol=1e-8)
    R = fe.K @ Vn - (fe.M @ Vn) * w2
    assert np.max(np.linalg.norm(R, axis=0) / np.linalg.norm(fe.K @ Vn, axis=0)) <= es.RESIDUAL_TOL


def test_all_modes_below_a_limit(viaduct, small):
    fe, w = viaduct
    limit = 0.5 * (w[79] + w[80])                                # the whole first cluster
    w2, _, info = es.substructured_eigenpairs(fe.K, fe.M, 10_000, limit)
    assert w2.size == 80 and info["sturm_check"] == 80
    np.testing.assert_allclose(w2, w[:80], rtol=1e-9)


def test_not_applicable_returns_none(viaduct, small, monkeypatch):
    fe, _ = viaduct
    perm = np.random.default_rng(1).permutation(fe.n_dofs)         # no longer banded in its own order
    P = sp.eye(fe.n_dofs, format="csr")[perm]
    assert es.substructured_eigenpairs(P @ fe.K @ P.T, P @ fe.M @ P.T, 50) is None
    monkeypatch.setattr(es, "MIN_DOFS", 10**6)
    assert es.substructured_eigenpairs(fe.K, fe.M, 50) is None       # small models: slicing
    monkeypatch.setattr(es, "MIN_DOFS", 500)
    monkeypatch.setattr(es, "MAX_ITERATIONS", 1)
    monkeypatch.setattr(es, "RESIDUAL_TOL", 1e-14)                   # not converged: the caller slices
    assert es.substructured_eigenpairs(fe.K, fe.M, 50) is None


def test_solve_eigenmodes_uses_it_and_falls_back_to_slicing(viaduct, small, monkeypatch):
    fe, w = viaduct
    calls = []
    real = es.substructured_eigenpairs
    monkeypatch.setattr(modal, "substructured_eigenpairs", lambda *a: calls.append(real(*a)) or calls[-1])
    w2, V = modal.solve_eigenmodes(fe.K, fe.M, 60, None, "sparse")
    assert calls[-1] is not None and calls[-1][2]["method"] == "substructured"
    np.testing.assert_allclose(w2, w[:60], rtol=1e-9)
    monkeypatch.setattr(es, "RESIDUAL_TOL", 1e-14)
    w2s, _ = modal.solve_eigenmodes(fe.K, fe.M, 60, None, "sparse")
    assert calls[-1] is None
    np.testing.assert_allclose(w2s, w[:60], rtol=1e-9)
