"""Path operators of Hermite-type paths: probing three node classes gives exactly the weights
of probing every DOF with a unit vector (the general method, kept for spline paths)."""

import tomllib
from pathlib import Path

import numpy as np
import pytest

from bridge_fmu.build import fe_model
from bridge_fmu.model import operators
from bridge_fmu.model.operators import _pack, _unit_vector_weights, path_operator
from bridge_fmu.model.paths import CombinedPath
from bridge_fmu.spec.bridge import parse_bridge
from vbi_common.errors import ProblemCollector

ROOT = Path(__file__).resolve().parents[2]
BEAM = {"type": "beam", "spans": [20.0, 25.0], "EI": [1e10, 2e10], "mass_per_length": 8000.0,
        "elements_per_span": 7, "GJ": 1e9, "polar_mass_moment": 1e3, "path": [{"offset": 1.2}, {"offset": -0.5}],
        "axial": True, "EA": 1e11, "fixed_bearing": 1, "horizontal_forces": True, "contact_height": 0.8}


def fe_of(table):
    problems = ProblemCollector(None)
    spec = parse_bridge(table, problems, "bridge", ROOT)
    problems.raise_if_any()
    return fe_model(spec)


def by_unit_vectors(path, n_dofs, height=None):
    """The reference: every touched DOF probed alone, on the path over the whole model."""
    parts = path.terms if isinstance(path, CombinedPath) else ((1.0, path),)
    touched = np.unique(np.concatenate([getattr(p, f) for _, p in parts for f in operators._fields(p, height)]))
    touched = touched[touched >= 0]

    def shapes(E):
        V = np.zeros((n_dofs, E.shape[1]))
        V[touched] = E
        return path.shapes(V) if height is None else path.longitudinal_shapes(V, height)

    n_rows = 4 * (path.x.size - 1)
    r, d, w = _unit_vector_weights(touched.size, n_rows, shapes)
    return _pack(path.x, r, touched[d], w, n_rows)


def dense(op, n):
    D = np.zeros(op.idx.shape[:2] + (n,))
    for e in range(op.idx.shape[0]):
        for k in range(4):
            np.add.at(D[e, k], op.idx[e, k], op.val[e, k])
    return D


@pytest.mark.parametrize("model", ["beam", "grillage"])
def test_probing_equals_unit_vectors(model):
    if model == "beam":
        fe = fe_of(BEAM)
        cases = [(p, None) for p in fe.paths] + [(p, 0.8) for p in fe.paths] + [(fe.twist_path, None)]
    else:
        table = tomllib.loads((ROOT / "scenarios" / "k_grillage_truck_eccentric.toml").read_text())["bridge"]
        table.pop("monitor")
        fe = fe_of(table)
        cases = [(p, None) for p in fe.paths] + [(fe.twist_path, None)]
        assert any(isinstance(p, CombinedPath) for p, _ in cases)
    for path, height in cases:
        fast = path_operator(path, height)
        ref = by_unit_vectors(path, fe.n_dofs, height)
        np.testing.assert_array_equal(dense(fast, fe.n_dofs), dense(ref, fe.n_dofs))
