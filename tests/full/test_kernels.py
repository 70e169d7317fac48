"""Tier 1: the full-order kernels against closed forms (Newmark SDOF, spectral radius, path rows)."""

import numpy as np
import pytest
import scipy.sparse as sp

from bridge_fmu.kernels.full import (
    METHODS,
    StepMatrices,
    generalized_alpha,
    initial_acceleration,
    load_vector,
    locate,
    newmark_step,
    point_values,
    powers,
)
from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam
from bridge_fmu.model.operators import path_operator
from bridge_fmu.model.paths import SplinePath


def _sdof(k=4.0 * np.pi**2, m=1.0, c=0.0):
    return sp.csr_matrix([[m]]), (sp.csr_matrix([[c]]) if c else None), sp.csr_matrix([[k]])


def test_average_acceleration_free_vibration_is_exact_rotation():
    """The trapezoidal rule turns an undamped oscillator by 2 atan(w h / 2) per step, exactly."""
    M, C, K = _sdof()
    w, h = 2 * np.pi, 0.05
    mats = StepMatrices.factorise(M, C, K, h, METHODS["average_acceleration"])
    u, v = np.array([1.0]), np.array([0.0])
    a = initial_acceleration(M, C, K, u, v, np.zeros(1))
    wn = 2 * np.arctan(w * h / 2) / h
    for n in range(1, 201):
        u, v, a = newmark_step(u, v, a, np.zeros(1), np.zeros(1), mats)
        # discrete solution: u_n = cos(wn t_n) for this start, with energy conserved
        assert u[0] == pytest.approx(np.cos(wn * n * h), abs=1e-12)
    assert 0.5 * (v[0] ** 2 + w**2 * u[0] ** 2) == pytest.approx(0.5 * w**2, rel=1e-12)


@pytest.mark.parametrize("rho", [0.0, 0.5, 0.9])
def test_generalized_alpha_spectral_radius(rho):
    """Amplification matrix at w h -> infinity has spectral radius rho_inf; second order at small w h."""
    M, C, K = _sdof(k=1e12)
    h = 1.0                                    # w h = 1e6
    mats = StepMatrices.factorise(M, C, K, h, generalized_alpha(rho))
    A = np.zeros((3, 3))
    for j in range(3):
        x = np.eye(3)[j]
        A[:, j] = np.concatenate(newmark_step(x[:1], x[1:2], x[2:], np.zeros(1), np.zeros(1), mats))
    assert np.max(np.abs(np.linalg.eigvals(A))) == pytest.approx(rho, abs=2e-3)
    errs = []
    for h in (0.025, 0.0125):
        M, C, K = _sdof()
        mats = StepMatrices.factorise(M, C, K, h, generalized_alpha(rho))
        u, v, a = np.ones(1), np.zeros(1), -4 * np.pi**2 * np.ones(1)
        for _ in range(round(1.25 / h)):
            u, v, a = newmark_step(u, v, a, np.zeros(1), np.zeros(1), mats)
        errs.append(abs(u[0]))                  # exact: cos(2.5 pi) = 0, where the phase error shows
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_ramp_load_damped_converges_second_order_to_exact():
    """m u'' + c u' + k u = r t from rest, against the closed form."""
    k, m, c, r = 100.0, 2.0, 1.5, 7.0
    M, C, K = _sdof(k, m, c)
    wn, z = np.sqrt(k / m), c / (2 * np.sqrt(k * m))
    wd = wn * np.sqrt(1 - z**2)
    T = 1.3

    def exact(t):       # particular r/k (t - c/k) plus the homogeneous part that starts it at rest
        A = r * c / k**2
        B = (-r / k + z * wn * A) / wd
        return r / k * (t - c / k) + np.exp(-z * wn * t) * (A * np.cos(wd * t) + B * np.sin(wd * t))

    errs = []
    for h in (1e-2, 5e-3):
        mats = StepMatrices.factorise(M, C, K, h, METHODS["average_acceleration"])
        u, v, a = np.zeros(1), np.zeros(1), np.zeros(1)
        n = round(T / h)
        for i in range(n):
            u, v, a = newmark_step(u, v, a, np.array([r * i * h]), np.array([r * (i + 1) * h]), mats)
        errs.append(abs(u[0] - exact(n * h)))
    assert errs[1] < 1e-4 * abs(exact(T))
    assert 3.5 < errs[0] / errs[1] < 4.5


def test_initial_acceleration_skips_massless_dofs():
    fe = assemble_beam(Beam([10.0], [BeamSection(1e9, 1000.0)], [SUPPORTS["pinned"], SUPPORTS["roller"]], 10,
                            lumped_mass=True))
    f = fe.paths[0].load_vectors(np.array([5.0]), fe.n_dofs)[:, 0]
    a = initial_acceleration(fe.M, None, fe.K, np.zeros(fe.n_dofs), np.zeros(fe.n_dofs), f)
    rot = np.array([d == "theta" for _, d in fe.dof_labels])
    assert np.all(a[rot] == 0.0)
    assert a[~rot].sum() * (1000.0 * 10 / 10) == pytest.approx(1.0, rel=1e-12)   # node at 5 m: all on one mass


@pytest.mark.parametrize("kind", ["hermite", "spline"])
def test_path_rows_match_the_path_and_are_work_conjugate(kind):
    fe = assemble_beam(Beam([25.0], [BeamSection(4.8654e10, 18358.0)], [SUPPORTS["pinned"], SUPPORTS["roller"]], 50))
    path = fe.paths[0] if kind == "hermite" else SplinePath(np.linspace(0, 25.0, 51), fe.paths[0].w_dof)
    op = path_operator(path)
    s = np.array([0.0, 3.3, 12.5, 24.99, 25.0, -1.0, 26.0])
    F = np.array([1.0, 2.0, -3.0, 4.0, 5.0, 1e9, 1e9])
    seg, x, on = locate(op.breaks, s)
    P = powers(x, on)
    f = load_vector(op, seg, P, F, fe.n_dofs)
    ref = path.load_vectors(s[on], fe.n_dofs) @ F[on]          # off-bridge points load nothing
    assert np.allclose(f, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    U = np.random.default_rng(1).standard_normal((fe.n_dofs, 3))
    val, d1, d2 = point_values(op, seg, P, U)
    from bridge_fmu.kernels.modal import evaluate_shapes
    r0, r1, r2 = evaluate_shapes(path.shapes(U), s)
    for got, want in ((val, r0), (d1, r1), (d2, r2)):
        assert np.allclose(got, want, rtol=0, atol=1e-10 * np.abs(want).max())
    assert f @ U[:, 0] == pytest.approx(F @ val[:, 0], rel=1e-12)      # loads are the transpose of deflections
