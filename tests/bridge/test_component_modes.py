"""The component basis per span (``[bridge] basis = "component"``, bridge_fmu/reduction/component_modes.py).

Independent references: the global eigenvalues of the same FE model (a complete
component basis must reproduce them), the exact static deflection ``g^T K^-1 g``, and
the full-order route (the full sparse FE equations, Newmark) for the moving force.
"""

from pathlib import Path

import numpy as np
import pytest
import scipy.linalg as la
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import orchestrator as vbi
from bridge_fmu.build import fe_model, modal_model
from bridge_fmu.kernels.modal import shape_values
from bridge_fmu.reduction.component_modes import beam_partition, component_basis
from bridge_fmu.reduction.truncation import static_errors
from bridge_fmu.spec.basis import ComponentOptions
from tests.bridge.conftest import make_spec
from vbi_common.errors import ScenarioError

L, EI, MU = 25.0, 4.8654e10, 18358.0


def viaduct(n_spans: int, eps: int, **keys):
    return make_spec(spans=[L] * n_spans, EI=EI, mass_per_length=MU, elements_per_span=eps,
                     supports=["pinned"] * (n_spans + 1), monitor=[{"name": "mid", "s": L / 2}], **keys)


def component(modes_per_span=4, spans=None, **extra):
    table = {"modes_per_span": modes_per_span, **extra}
    if spans is not None:
        table["spans"] = spans
    return {"basis": "component", "component": table, "modes": None}


def test_partition_of_a_window():
    fe = fe_model(viaduct(5, 4))
    comp = beam_partition(fe, (2, 3))
    node = np.array([n for n, _ in fe.dof_labels])
    # supports at nodes 5, 9, 13 (spans 1|2, 2|3, 3|4) are interfaces; their theta only (w is fixed)
    assert sorted(set(node[comp == -1])) == [5, 9, 13]
    assert set(comp[(node > 5) & (node < 9)]) == {0} and set(comp[(node > 9) & (node < 13)]) == {1}
    assert set(comp[node < 5]) == {2} and set(comp[node > 13]) == {3}      # before / after the window


def test_complete_component_basis_reproduces_the_global_spectrum():
    """Every fixed-interface mode kept: the basis spans the whole space, Ritz = exact eigenvalues."""
    fe = fe_model(viaduct(4, 6))
    w2, V = component_basis(fe, ComponentOptions(modes_per_span=1000))
    exact = la.eigh(fe.K.toarray(), fe.M.toarray(), eigvals_only=True)
    assert w2.size == exact.size
    np.testing.assert_allclose(w2, exact, rtol=1e-8)
    np.testing.assert_allclose(V.T @ (fe.M @ V), np.eye(w2.size), atol=1e-10)
    Kr = V.T @ (fe.K @ V)
    assert np.max(np.abs(Kr - np.diag(np.diag(Kr)))) < 1e-8 * np.max(np.diag(Kr))


def static_error(model, s):
    """Relative error of the modal static deflection under a unit load at s (sum phi^2 / w^2 against g^T K^-1 g)."""
    fe = model.fe
    G = fe.paths[0].load_vectors(np.asarray(s), fe.n_dofs)
    exact = np.einsum("ij,ij->j", G, spla.splu(sp.csc_matrix(fe.K)).solve(G))
    phi = shape_values(model.paths[0], np.asarray(s))
    return np.sum(phi**2 / model.omega**2, axis=1) / exact - 1


def test_static_deflection_of_a_local_load():
    """Inside the window, a few modes per span carry the static deflection under a unit load (the exact
    g^T K^-1 g); the same number of global modes of a 40-span viaduct does not; outside the window the
    basis holds nothing."""
    n = 40
    cb = modal_model(viaduct(n, 8, **component(4, [1, 4])))
    assert set(cb.kind) == {"ritz"} and cb.n_modes == 4 * 4 + 4
    glob = modal_model(viaduct(n, 8, modes=cb.n_modes))
    inside = L * np.array([0.3, 0.5, 0.8, 1.5, 2.4, 3.5])
    assert np.max(np.abs(static_error(cb, inside))) < 0.005
    assert np.max(np.abs(static_error(glob, inside))) > 0.3          # global modes of one cluster
    assert np.all(static_error(cb, L * np.array([7.5, 20.5])) < -0.99)   # far outside the window: nothing
    (_, s, err), = static_errors(cb)                  # the truncation report of vbi modes shows it
    assert err[s < 4 * L].max() < 0.005 and err[s > 6 * L].max() < -0.99


MOVING_FORCE = 'type = "moving_force"\nloads = [-1.0e5]\noffsets = [0.0]'
SPRUNG_MASS = 'type = "sprung_mass"\nmass = 5750.0\nstiffness = 1.595e6\ndamping = 0.0'      # R2's vehicle


def run_case(tmp: Path, n_spans: int, eps: int, bridge: str, backend: str = "native", vehicle: str = MOVING_FORCE,
             v: float = 30.0):
    text = f"""
[bridge]
type = "beam"
spans = {[L] * n_spans}
EI = {EI}
mass_per_length = {MU}
elements_per_span = {eps}
supports = {["pinned"] * (n_spans + 1)}
{bridge}
[[bridge.monitor]]
name = "mid1"
s = {L / 2}
[[bridge.monitor]]
name = "mid2"
s = {1.5 * L}
[vehicle]
{vehicle}
speed = {v}
start = 0.0
[coupling]
step = 1e-3
[run]
stop_time = {2 * L / v}
backend = "{backend}"
"""
    sc = vbi.parse_scenario_text(text)
    res = vbi.Orchestrator(vbi.to_system(sc, tmp / "fmus"), vbi.run_options(sc)).run()
    return {k: np.asarray(res[k]) for k in ("monitor.mid1.uz", "monitor.mid2.uz", "contact[1].uz")}


def cb_table(modes_per_span: int, window: int) -> str:
    return f'basis = "component"\n[bridge.component]\nmodes_per_span = {modes_per_span}\nspans = [1, {window}]'


@pytest.fixture(scope="module")
def viaduct_fmus(tmp_path_factory) -> Path:
    """One FMU folder for the viaduct runs: the bridge FMUs (full route, component basis, 30 global modes)
    are built once for the moving force and the sprung mass (one contact each), the vehicles' apart."""
    return tmp_path_factory.mktemp("viaduct")


def test_moving_force_over_a_long_viaduct_against_the_full_route(viaduct_fmus):
    """40 spans x 8 elements (642 DOFs), a force crossing spans 1 and 2: a window of 6 spans with 4 modes
    per span (30 Ritz modes) gives the full route's peak deflections within 0.5 % (under the load, midspan
    of span 1, the hogging peak of span 2); 30 global modes (all in the lowest cluster) are > 5 % off; the
    error falls with the modes per span."""
    n, eps = 40, 8
    full = run_case(viaduct_fmus, n, eps, 'route = "full"')

    def errors(res):
        return (res["contact[1].uz"].min() / full["contact[1].uz"].min() - 1,
                res["monitor.mid1.uz"].min() / full["monitor.mid1.uz"].min() - 1,
                res["monitor.mid2.uz"].max() / full["monitor.mid2.uz"].max() - 1)

    cb = {m: errors(run_case(viaduct_fmus, n, eps, cb_table(m, 6))) for m in (1, 2, 4)}
    glob = errors(run_case(viaduct_fmus, n, eps, "modes = 30"))
    assert max(abs(e) for e in cb[4]) < 0.005, cb[4]
    assert max(abs(e) for e in glob) > 0.05, glob
    worst = [max(abs(e) for e in cb[m][:2]) for m in (1, 2, 4)]
    assert worst[0] > worst[1] > worst[2], worst


def test_sprung_mass_over_a_long_viaduct_against_the_full_route(viaduct_fmus):
    """R2's sprung mass at 25 m/s over spans 1-2 of the 40-span viaduct: the coupled response under the
    wheel from the component basis (window of 6 spans, 4 per span) within 0.5 % of the full route at its
    peak; 30 global modes > 2 % off."""
    n, eps = 40, 8
    runs = {name: run_case(viaduct_fmus, n, eps, bridge, vehicle=SPRUNG_MASS, v=25.0)
            for name, bridge in (("full", 'route = "full"'), ("cb", cb_table(4, 6)), ("global", "modes = 30"))}

    def err(name, key):
        return runs[name][key].min() / runs["full"][key].min() - 1

    assert abs(err("cb", "contact[1].uz")) < 0.005 and abs(err("cb", "monitor.mid1.uz")) < 0.005
    assert abs(err("global", "contact[1].uz")) > 0.02


def test_both_backends_run_the_component_basis_alike(tmp_path):
    nat = run_case(tmp_path, 8, 6, cb_table(2, 3))
    py = run_case(tmp_path, 8, 6, cb_table(2, 3), backend="python")
    for k in nat:
        np.testing.assert_allclose(py[k], nat[k], rtol=0, atol=1e-12 * np.max(np.abs(nat[k])))


def test_default_basis_is_unchanged():
    a, b = modal_model(make_spec()), modal_model(make_spec(basis="global"))
    assert make_spec().component is None and a.kind == ("eigen",) * 10
    np.testing.assert_array_equal(a.omega, b.omega)
    np.testing.assert_array_equal(a.vectors, b.vectors)


@pytest.mark.parametrize("keys, where, says", [
    ({"basis": "modal"}, "bridge.basis", "unknown basis 'modal'; expected one of ['global', 'component']"),
    ({"basis": "component", "modes": 10}, "bridge.modes", "not used with basis = \"component\""),
    ({"basis": "component", "modes": None, "max_frequency": 50.0}, "bridge.max_frequency", "remove it"),
    ({"component": {"modes_per_span": 2}}, "bridge.component", "needs basis = \"component\""),
    ({**component(-1)}, "bridge.component.modes_per_span", "must be >= 0, got -1"),
    ({**component(2, max_frequency=0)}, "bridge.component.max_frequency", "must be > 0 Hz, got 0.0"),
    ({**component(2, [3, 2])}, "bridge.component.spans", "1 <= first <= last, got [3, 2]"),
    ({**component(2, [1, 9])}, "bridge.component.spans", "from 1 to 3 (the beam's spans), got [1, 9]"),
    ({**component(2, window=3)}, "bridge.component.window", "unknown key"),
    ({**component(2), "route": "full"}, "bridge.basis", "needs route = \"modal\", got route 'full'"),
])
def test_bad_basis_keys_are_named(keys, where, says):
    with pytest.raises(ScenarioError) as err:
        make_spec(spans=[L] * 3, **keys)
    text = str(err.value)
    assert where in text and says in text, text


def test_component_basis_needs_a_beam(tmp_path):
    from bridge_fmu.spec.bridge import parse_bridge
    from vbi_common.errors import ProblemCollector
    pc = ProblemCollector("t.toml")
    parse_bridge({"type": "matrices", "basis": "component", "mass_matrix": "m.mtx"}, pc, "bridge", tmp_path)
    assert any(p.key == "bridge.basis" and "type \"beam\"" in p.message for p in pc.problems), pc.problems


@pytest.mark.parametrize("table", [{"modes_per_span": 0}, {"max_frequency": 0.001}])
def test_an_empty_component_basis_is_refused(table):
    with pytest.raises(ScenarioError) as err:                # one span: no interface DOF, no constraint mode
        modal_model(viaduct(1, 8, basis="component", component=table, modes=None))
    text = str(err.value)
    assert "bridge.component" in text and "empty" in text and "modes_per_span" in text, text
    assert modal_model(viaduct(2, 8, basis="component", component={"modes_per_span": 0}, modes=None)).n_modes == 1


def test_a_basis_too_large_for_the_dense_reduced_problem_asks_for_a_window(monkeypatch):
    import bridge_fmu.reduction.component_modes as cm
    monkeypatch.setattr(cm, "MAX_BASIS", 20)
    with pytest.raises(ScenarioError) as err:
        modal_model(viaduct(10, 4, **component(4)))           # 40 + 9 vectors
    text = str(err.value)
    assert "bridge.component" in text and "49 vectors" in text and "window" in text, text
    assert modal_model(viaduct(10, 4, **component(4, [1, 3]))).n_modes == 15
