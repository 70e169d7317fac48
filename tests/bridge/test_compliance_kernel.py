"""bridge_kernels.compliance (the contact compliance of implicit contacts): C = Phi diag(c1q) Phi^T
and the velocity compliance Cv = Phi diag(c1v) Phi^T + diag(v') Phi' diag(c1q) Phi^T in the C twin's summation order
(bridge_fmu/native/bridge_compliance.c, vbi_dot), checked against a scalar transcription of
that order (bit for bit) and against the matrix product (rounding); the end values."""

import numpy as np
import pytest

from bridge_fmu.kernels.modal import (
    contact_compliance,
    end_values,
    predicted_positions,
    start_compliance,
    velocity_compliance,
)


def scalar_dot(w, p):
    """vbi_dot, one double at a time: two partial sums (even, odd j), added at the end."""
    s0 = s1 = 0.0
    j = 0
    while j + 1 < len(w):
        s0 += w[j] * float(p[j])
        s1 += w[j + 1] * float(p[j + 1])
        j += 2
    if j < len(w):
        s0 += w[j] * float(p[j])
    return s0 + s1


def scalar_velocity_twin(phi, dphi, v1, c1q, c1v, on, phi_l=None, on_l=None):
    """The C loops of Cv (Cv0 with the start rows phi_l, on_l): per k the weighted row
    w_j = phi_kj c1v_j + v1_k (dphi_kj c1q_j), per l a dot."""
    phi_l, on_l = (phi, on) if phi_l is None else (phi_l, on_l)
    n_c, n_m = phi.shape
    Cv = np.zeros((n_c, n_c))
    for k in range(n_c):
        w = [float(phi[k, j]) * float(c1v[j]) + float(v1[k]) * (float(dphi[k, j]) * float(c1q[j])) for j in range(n_m)]
        for l in range(n_c):  # noqa: E741
            Cv[k, l] = scalar_dot(w, phi_l[l]) if on[k] and on_l[l] else 0.0
    return Cv


def scalar_twin(phi, c1q, on):
    """The C loops, one double at a time."""
    n_c, n_m = phi.shape
    C = np.zeros((n_c, n_c))
    for k in range(n_c):
        w = [float(phi[k, j]) * float(c1q[j]) for j in range(n_m)]
        for l in range(k, n_c):  # noqa: E741
            s0 = s1 = 0.0
            j = 0
            while j + 1 < n_m:
                s0 += w[j] * float(phi[l, j])
                s1 += w[j + 1] * float(phi[l, j + 1])
                j += 2
            if j < n_m:
                s0 += w[j] * float(phi[l, j])
            C[k, l] = C[l, k] = s0 + s1 if on[k] and on[l] else 0.0
    return C


@pytest.mark.parametrize("n_c, n_m", [(1, 1), (3, 1), (2, 2), (5, 7), (4, 30)])
def test_the_order_of_the_c_twin_and_the_matrix_product(n_c, n_m):
    rng = np.random.default_rng(n_c * 100 + n_m)
    phi = rng.standard_normal((n_c, n_m))
    c1q = rng.random(n_m) * 1e-7
    on = np.arange(n_c) != 1          # contact 2 off the deck (where there is one)
    phi[~on] = 0.0
    C = contact_compliance(phi, c1q, on)
    assert C.tobytes() == scalar_twin(phi, c1q, on).tobytes()
    assert np.array_equal(C, C.T)
    ref = (phi * c1q) @ phi.T
    assert np.abs(C - ref).max() <= 1e-13 * np.abs(ref).max()
    if n_c > 1:
        assert np.all(C[1] == 0.0) and np.all(C[:, 1] == 0.0)
    assert np.linalg.eigvalsh(C).min() >= -1e-13 * np.abs(C).max()   # c1q >= 0: PSD


def test_predicted_positions_are_the_steps():
    s, v = np.array([1.0, 2.0, -0.3]), np.array([20.0, 30.0, 10.0])
    a = np.array([0.0, -2.5, 0.0])
    h = 1e-3
    s1 = predicted_positions(s, v, a, h)
    assert s1[0] == s[0] + v[0] * h and s1[2] == s[2] + v[2] * h
    assert s1[1] == s[1] + v[1] * h + 0.5 * a[1] * h * h


@pytest.mark.parametrize("n_c, n_m", [(1, 1), (3, 1), (2, 2), (5, 7), (4, 30)])
def test_velocity_compliance_in_the_order_of_the_c_twin_and_the_matrix_product(n_c, n_m):
    rng = np.random.default_rng(n_c * 100 + n_m + 7)
    phi, dphi = rng.standard_normal((2, n_c, n_m))
    c1q, c1v = rng.random(n_m) * 1e-7, rng.standard_normal(n_m) * 1e-4
    v1 = rng.uniform(10.0, 40.0, n_c)
    on = np.arange(n_c) != 1
    phi[~on] = dphi[~on] = 0.0
    Cv = velocity_compliance(phi, dphi, v1, c1q, c1v, on)
    assert Cv.tobytes() == scalar_velocity_twin(phi, dphi, v1, c1q, c1v, on).tobytes()
    ref = (phi * c1v) @ phi.T + v1[:, None] * ((dphi * c1q) @ phi.T)
    assert np.abs(Cv - ref).max() <= 1e-13 * np.abs(ref).max()
    if n_c > 1:
        assert np.all(Cv[1] == 0.0) and np.all(Cv[:, 1] == 0.0)
    if n_c > 2:
        assert not np.array_equal(Cv, Cv.T)   # the rate term v1_k Phi'_k makes it unsymmetric


def test_end_values_are_the_shapes_times_the_end_state():
    rng = np.random.default_rng(3)
    phi, dphi = rng.standard_normal((2, 3, 5))
    phi[2] = dphi[2] = 0.0                       # off the deck
    q1, qd1, v1 = rng.standard_normal(5), rng.standard_normal(5), np.array([20.0, 25.0, 30.0])
    uz, duz = end_values(phi, dphi, v1, q1, qd1)
    for k in range(3):
        assert uz[k] == pytest.approx(sum(phi[k] * q1), rel=1e-14, abs=0.0)
        assert duz[k] == pytest.approx(sum(phi[k] * qd1) + v1[k] * sum(dphi[k] * q1), rel=1e-14, abs=0.0)
    assert uz[2] == 0.0 and duz[2] == 0.0


@pytest.mark.parametrize("n_c, n_m", [(1, 1), (3, 1), (2, 2), (5, 7), (4, 30)])
def test_start_compliances_in_the_order_of_the_c_twin_and_the_matrix_product(n_c, n_m):
    """C0 = Phi(s') diag(c0q) Phi(s)^T, Cv0 = Phi(s') diag(c0v) Phi(s)^T + diag(v') Phi'(s') diag(c0q) Phi(s)^T:
    rows from the end positions, columns from the start positions (each with its own on-deck mask)."""
    rng = np.random.default_rng(n_c * 100 + n_m + 11)
    phi, dphi, phi0 = rng.standard_normal((3, n_c, n_m))
    c0q, c0v = rng.random(n_m) * 1e-7, rng.standard_normal(n_m) * 1e-4
    v1 = rng.uniform(10.0, 40.0, n_c)
    on, on0 = np.arange(n_c) != 1, np.arange(n_c) != n_c - 1   # 2 off at the end, the last off at the start
    phi[~on] = dphi[~on] = 0.0
    phi0[~on0] = 0.0
    C0 = start_compliance(phi, c0q, on, phi0, on0)
    ref = (phi * c0q) @ phi0.T
    twin = scalar_velocity_twin(phi, np.zeros_like(phi), v1, np.zeros(n_m), c0q, on, phi0, on0)
    assert C0.tobytes() == twin.tobytes()
    assert np.abs(C0 - ref).max() <= 1e-13 * np.abs(ref).max()
    Cv0 = velocity_compliance(phi, dphi, v1, c0q, c0v, on, phi0, on0)
    assert Cv0.tobytes() == scalar_velocity_twin(phi, dphi, v1, c0q, c0v, on, phi0, on0).tobytes()
    ref = (phi * c0v) @ phi0.T + v1[:, None] * ((dphi * c0q) @ phi0.T)
    assert np.abs(Cv0 - ref).max() <= 1e-13 * np.abs(ref).max()
    assert np.all(C0[~on] == 0.0) and np.all(C0[:, ~on0] == 0.0) and np.all(Cv0[:, ~on0] == 0.0)
