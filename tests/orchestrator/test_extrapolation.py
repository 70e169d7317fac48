"""The extrapolation and interpolation stencils reproduce polynomials of their order."""

import numpy as np
import pytest

from orchestrator.cosim.coupling.extrapolation import EXTRAPOLATION, INTERPOLATION, stencil

TABLES = [("extrapolation", EXTRAPOLATION), ("interpolation", INTERPOLATION)]


def _cases():
    for label, table in TABLES:
        for order, st in table.items():
            yield pytest.param(st, id=f"{label}-{order}")


@pytest.mark.parametrize("st", list(_cases()))
def test_stencils_are_exact_for_polynomials_of_their_order(st):
    nodes = np.asarray(st.nodes)
    for degree in range(st.order + 1):
        values = nodes ** degree
        mean = 1.0 / (degree + 1)  # ∫₀¹ θ^d dθ
        assert np.dot(st.mean, values) == pytest.approx(mean, abs=1e-14)
        assert np.dot(st.end, values) == pytest.approx(1.0, abs=1e-14)  # P(1) = 1
        assert np.dot(st.start, values) == pytest.approx(0.0 ** degree, abs=1e-14)
        # the straight line from P(0) with the impulse-preserving slope has P's mean
        line_mean = np.dot(st.start, values) + 0.5 * np.dot(st.slope, values)
        assert line_mean == pytest.approx(mean, abs=1e-14)


@pytest.mark.parametrize("st", list(_cases()))
def test_stencils_are_not_exact_one_degree_higher(st):
    # a stencil of order p misses theta^(p+1): the order is what the table says, no more
    nodes = np.asarray(st.nodes)
    degree = st.order + 1
    assert abs(np.dot(st.mean, nodes ** degree) - 1.0 / (degree + 1)) > 1e-3


def test_order_1_slope_is_the_secant():
    for table in (EXTRAPOLATION, INTERPOLATION):
        st = table[1]
        assert np.allclose(st.slope, np.asarray(st.end) - np.asarray(st.start))


def test_short_history_falls_back_to_lower_order():
    assert stencil(2, 1, interpolate=False).order == 0
    assert stencil(2, 2, interpolate=False).order == 1
    assert stencil(2, 3, interpolate=False).order == 2
    assert stencil(2, 2, interpolate=True).order == 1
    assert stencil(0, 3, interpolate=True).order == 0
