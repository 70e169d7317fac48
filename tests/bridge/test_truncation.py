"""The truncation report of ``vbi modes``: static-deflection error, directional masses, span summary."""

import numpy as np
import pytest

from bridge_fmu.build import modal_model
from bridge_fmu.model.fe import summarise_spans
from bridge_fmu.reduction.truncation import directional_effective_mass, static_errors
from bridge_fmu.report import modes_table

from .conftest import make_spec


def test_one_mode_static_error_at_midspan_is_analytic():
    """One sine mode carries 96 / pi^4 of the midspan static deflection P L^3 / 48 EI."""
    (path, s, err), = static_errors(modal_model(make_spec(modes=1)))
    mid = int(np.argmin(np.abs(s - 12.5)))
    assert s[mid] == pytest.approx(12.5)
    assert err[mid] == pytest.approx(96 / np.pi**4 - 1, abs=1e-6)
    (_, _, err40), = static_errors(modal_model(make_spec(modes=40)))
    assert np.all(err40 <= 0) and np.all(np.abs(err40) < np.abs(err))   # more modes, smaller error, from below


def test_directions_and_table():
    m = modal_model(make_spec(modes=5))
    (name, eff, total), = directional_effective_mass(m)
    assert name == "Z" and np.allclose(eff, m.effective_mass)
    text = modes_table(make_spec(modes=5, spans=[25.0] * 300, elements_per_span=2, monitor=[]))
    assert "Euler-Bernoulli beam, 300 spans of 25 m, 600 elements" in text
    assert "effective mass along Z" in text and "path 1: static deflection under a unit load" in text


def test_summarise_spans():
    assert summarise_spans([25.0, 25.0, 30.0, 25.0]) == "2 spans of 25 m, 1 span of 30 m, 1 span of 25 m"
