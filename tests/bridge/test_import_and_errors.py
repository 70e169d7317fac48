"""Tier 1: importing M and K from files, and every bad bridge input as a clear error."""

from pathlib import Path

import numpy as np
import pytest
import scipy.io
import scipy.sparse as sp

from bridge_fmu.build import fe_model, modal_model
from bridge_fmu.kernels.modal import shape_values
from bridge_fmu.spec.bridge import parse_bridge
from vbi_common.errors import ProblemCollector, ScenarioError

from .conftest import EI, MU, L, make_spec


def write_model(folder: Path, n_el=20, M=None, K=None):
    """Write the R2 beam as FE software would: free-DOF matrices, DOF and node tables."""
    fe = fe_model(make_spec(elements_per_span=n_el))
    M = fe.M if M is None else M
    K = fe.K if K is None else K
    scipy.io.mmwrite(str(folder / "M.mtx"), sp.coo_matrix(M), symmetry="general")
    scipy.io.mmwrite(str(folder / "K.mtx"), sp.coo_matrix(K), symmetry="general")
    with open(folder / "dofs.csv", "w") as f:
        f.write("node,dof\n")
        for node, name in fe.dof_labels:
            f.write(f"{node},{'UZ' if name == 'w' else 'RY'}\n")
    with open(folder / "nodes.csv", "w") as f:
        f.write("node,x,y,z\n")
        for i in range(n_el + 1):
            f.write(f"{i + 1},{L * i / n_el},0.0,0.0\n")
    return fe


def matrices_table(**over):
    t = {"type": "matrices", "mass_matrix": "M.mtx", "stiffness_matrix": "K.mtx", "dofs": "dofs.csv",
         "nodes": "nodes.csv", "modes": 4, "path": [{"nodes": list(range(1, 22))}],
         "monitor": [{"name": "mid", "s": L / 2}]}
    t.update(over)
    return t


def parse(table, folder):
    problems = ProblemCollector(folder / "scenario.toml")
    spec = parse_bridge(table, problems, "bridge", folder)
    problems.raise_if_any()
    return spec


def test_imported_beam_matches_built_in_beam(tmp_path):
    fe = write_model(tmp_path)
    imported = modal_model(parse(matrices_table(), tmp_path))
    builtin = modal_model(make_spec(elements_per_span=20, modes=4))
    assert np.allclose(imported.frequency_hz, builtin.frequency_hz, rtol=1e-10)
    ref = np.array([(n * np.pi / L) ** 2 * np.sqrt(EI / MU) / (2 * np.pi) for n in range(1, 5)])
    assert np.allclose(imported.frequency_hz, ref, rtol=1e-3)
    # the C2 spline through nodal deflections follows the mode shape sqrt(2/(mu L)) sin(n pi x/L)
    x = np.linspace(0.3, L - 0.3, 41)
    phi = shape_values(imported.paths[0], x)
    for j in range(4):
        exact = np.sqrt(2 / (MU * L)) * np.sin((j + 1) * np.pi * x / L)
        assert np.max(np.abs(np.abs(phi[:, j]) - np.abs(exact))) < 5e-3 * np.abs(exact).max()
    assert imported.fe.n_dofs == fe.n_dofs


def test_imported_static_modes(tmp_path):
    write_model(tmp_path)
    m = modal_model(parse(matrices_table(static_modes=[6.25, 12.5]), tmp_path))
    assert m.kind[-2:] == ("static", "static")


def _message(exc_info):
    return str(exc_info.value)


def test_non_symmetric_K(tmp_path):
    fe = write_model(tmp_path)
    K = fe.K.tolil()
    K[0, 1] = K[0, 1] * 1.5
    write_model(tmp_path, K=K.tocsr())
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(), tmp_path))
    assert "bridge.stiffness_matrix" in _message(e) and "K.mtx" in _message(e) and "not symmetric" in _message(e)


def test_nan_in_M(tmp_path):
    fe = write_model(tmp_path)
    M = fe.M.tolil()
    M[3, 3] = np.nan
    write_model(tmp_path, M=M.tocsr())
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(), tmp_path))
    assert "bridge.mass_matrix" in _message(e) and "M.mtx" in _message(e) and "NaN or Inf" in _message(e)


def test_matrix_of_wrong_shape(tmp_path):
    fe = write_model(tmp_path)
    write_model(tmp_path, M=fe.M[:-2, :-2])
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(), tmp_path))
    msg = _message(e)
    assert "M.mtx" in msg and f"{fe.n_dofs - 2} x {fe.n_dofs - 2}" in msg and "must match" in msg


def test_non_square_matrix(tmp_path):
    fe = write_model(tmp_path)
    write_model(tmp_path, K=fe.K[:, :-1])
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(), tmp_path))
    assert "expected a square matrix" in _message(e) and "K.mtx" in _message(e)


def test_path_through_unknown_nodes(tmp_path):
    write_model(tmp_path)
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(path=[{"nodes": [1, 2, 99, 98]}]), tmp_path))
    assert "bridge.path[1].nodes" in _message(e) and "[99, 98]" in _message(e) and "nodes.csv" in _message(e)


def test_singular_K_is_rigid_body_motion(tmp_path):
    fe = write_model(tmp_path)
    # K - (K r)(K r)^T / (r^T K r) has the rigid vertical translation r as a null vector
    n = fe.n_dofs
    ones = np.zeros(n)
    ones[[i for i, (_, d) in enumerate(fe.dof_labels) if d == "w"]] = 1.0
    Ksing = fe.K - sp.csr_matrix(np.outer(fe.K @ ones, fe.K @ ones) / (ones @ (fe.K @ ones)))
    write_model(tmp_path, K=sp.csr_matrix(Ksing))
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(), tmp_path))
    assert "rigid-body motion" in _message(e) or "not positive definite" in _message(e)


def test_beam_without_supports():
    with pytest.raises(ScenarioError) as e:
        modal_model(make_spec(supports=["free", "free"]))
    assert "bridge.supports" in _message(e) and "rigid body" in _message(e)


def test_one_pinned_support_is_not_enough():
    with pytest.raises(ScenarioError, match="rigid body"):
        modal_model(make_spec(supports=["pinned", "free"]))


@pytest.mark.parametrize("bad", [0.0, -1e9])
def test_zero_or_negative_EI(bad):
    with pytest.raises(ScenarioError) as e:
        make_spec(EI=bad)
    assert "bridge.EI: must be > 0" in _message(e) and repr(bad) in _message(e)


def test_per_span_list_of_wrong_length_and_many_problems_at_once():
    with pytest.raises(ScenarioError) as e:
        make_spec(spans=[20.0, 20.0], EI=[1e10], mass_per_length=-3.0, modes=0, colour="red")
    msg = _message(e)
    for part in ("bridge.EI: expected 2 values (one per span), got 1", "bridge.mass_per_length: must be > 0 kg/m",
                 "bridge.modes: must be >= 1, got 0", "bridge.colour: unknown key (value 'red')",
                 "(for a bridge of type 'beam')", "test.toml"):
        assert part in msg


def test_missing_files_are_named(tmp_path):
    with pytest.raises(ScenarioError) as e:
        parse(matrices_table(), tmp_path)
    assert "bridge.mass_matrix: file not found" in _message(e)


def test_missing_dof_column(tmp_path):
    write_model(tmp_path)
    (tmp_path / "dofs.csv").write_text("node,kind\n1,UZ\n")
    with pytest.raises(ScenarioError) as e:
        modal_model(parse(matrices_table(), tmp_path))
    assert "dofs.csv" in _message(e) and "missing column(s) ['dof']" in _message(e)


def test_monitor_off_the_bridge():
    with pytest.raises(ScenarioError, match=r"bridge.monitor\[1\].s"):
        make_spec(monitor=[{"name": "mid", "s": 30.0}])


def test_too_fine_a_mesh_is_refused():
    with pytest.raises(ScenarioError, match=r"bridge.elements_per_span: 50000 is more than 2000"):
        make_spec(elements_per_span=50000)


def test_a_bad_route_is_reported_once(tmp_path):
    (tmp_path / "model.py").write_text("", encoding="utf-8")
    with pytest.raises(ScenarioError) as e:
        parse({"type": "opensees", "model": "model.py", "route": "fast", "opensees": {"integrator": "newmark"}},
              tmp_path)
    assert "bridge.route: unknown route 'fast'; expected one of ['modal', 'full', 'opensees']" in _message(e)
    assert "bridge.opensees" not in _message(e), _message(e)
