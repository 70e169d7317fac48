"""Beams with St. Venant torsion, axial DOFs and support reactions, against
closed forms: torsional frequencies of a simply supported beam with fork supports,
the twist and deflection under an eccentric static load, and the reactions of a
two-span beam."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from bridge_fmu.build import fe_model, modal_model
from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam
from bridge_fmu.reduction.modal import ReductionOptions, reduce_model
from bridge_fmu.reduction.reactions import evaluate_reactions, reaction_model
from bridge_fmu.routes.modal.build import model_data
from vbi_common.errors import ScenarioError

from .conftest import EI, MU, L, make_spec

GJ = 2.0e10          # N m^2
IM = 5.0e4           # kg m^2/m
SS = [SUPPORTS["pinned"], SUPPORTS["roller"]]


def torsion_frequencies(n_el: int, count: int) -> np.ndarray:
    """The lowest ``count`` frequencies (Hz) of the modes whose kinetic energy is in the twist DOFs."""
    fe = assemble_beam(Beam([L], [BeamSection(EI, MU, GJ, IM)], SS, n_el))
    m = reduce_model(fe, ReductionOptions(modes=4 * count + 8, solver="sparse"))
    twist = np.array([lab[1] == "twist" for lab in fe.dof_labels])
    V = m.vectors
    share = np.einsum("ij,ij->j", V[twist], fe.M[twist][:, twist] @ V[twist])   # of the unit modal mass
    assert np.all((share > 1 - 1e-9) | (share < 1e-9)), "bending and torsion must not couple"
    return m.frequency_hz[share > 0.5][:count]


def test_torsional_frequencies_of_a_fork_supported_beam():
    exact = np.arange(1, 5) / (2 * L) * np.sqrt(GJ / IM)
    f100 = torsion_frequencies(100, 4)
    assert abs(f100[0] / exact[0] - 1) < 1e-4
    f400 = torsion_frequencies(400, 4)
    err400 = np.abs(f400 / exact - 1)
    assert np.all(err400 < 1e-4), err400
    # converged: the error falls as the square of the element length (linear elements, consistent mass)
    f200 = torsion_frequencies(200, 4)
    rate = np.log2(np.abs(f200 / exact - 1) / err400)
    assert np.all(np.abs(rate - 2.0) < 0.05), rate


def test_bending_frequencies_are_unchanged_by_torsion():
    planar = reduce_model(assemble_beam(Beam([L], [BeamSection(EI, MU)], SS, 40)), ReductionOptions(modes=3))
    spatial = reduce_model(assemble_beam(Beam([L], [BeamSection(EI, MU, GJ, IM)], SS, 40)),
                           ReductionOptions(modes=12))
    for f in planar.frequency_hz:
        assert np.min(np.abs(spatial.frequency_hz - f)) < 1e-9 * f


@pytest.mark.parametrize("a_frac, y", [(0.3, 1.5), (0.5, -0.8), (0.85, 2.0)])
def test_eccentric_static_load_twist_and_deflection(a_frac, y):
    n_el = 100
    fe = assemble_beam(Beam([L], [BeamSection(EI, MU, GJ, IM)], SS, n_el, path_offsets=(y,)))
    a = round(a_frac * n_el) * L / n_el                  # on a node
    b = L - a
    P = -1.0e5                                          # N, downward
    u = spla.spsolve(fe.K.tocsc(), fe.paths[0].load_vectors(np.array([a]), fe.n_dofs)[:, 0] * P)
    twist_exact = P * y * a * b / (GJ * L)              # torque T = P y at a, fork supports at both ends
    w_exact = P * a**2 * b**2 / (3 * EI * L)
    twist = (fe.twist_path.shapes(u[:, None]).coef[:, 0, 0].tolist() + [0.0])[round(a_frac * n_el)]
    assert abs(twist / twist_exact - 1) < 1e-4
    uz = fe.paths[0].shapes(u[:, None])
    from bridge_fmu.kernels.modal import shape_values
    assert abs(shape_values(uz, np.array([a]))[0, 0] / (w_exact + twist_exact * y) - 1) < 1e-4
    # a path on the axis sees the bending alone
    axis = assemble_beam(Beam([L], [BeamSection(EI, MU, GJ, IM)], SS, n_el, path_offsets=(0.0,))).paths[0]
    assert abs(shape_values(axis.shapes(u[:, None]), np.array([a]))[0, 0] / w_exact - 1) < 1e-4


def test_monitor_twist_rows_in_the_model_data():
    spec = make_spec(GJ=GJ, polar_mass_moment=IM, path=[{"offset": 1.5}], elements_per_span=40, modes=12)
    model = modal_model(spec)
    import io
    d = np.load(io.BytesIO(model_data(spec, model, (1,))))
    assert d["monitor_twist"].shape == (1, model.n_modes)
    # a planar beam's data has none of the spatial arrays
    planar = make_spec()
    d0 = np.load(io.BytesIO(model_data(planar, modal_model(planar), (1,))))
    assert set(d0.files) == {"omega", "damping_ratio", "n_paths", "contact_path", "path0_breaks", "path0_coef",
                             "monitor_names", "monitor_phi", "monitor_moment", "has_moment"}


def test_two_span_reactions_static_closed_form():
    """Point load P at the middle of span 1 of two equal spans: R_A = 13/32 P, R_B = 22/32 P,
    R_C = -3/32 P (upward on the bridge for a downward P)."""
    spec = make_spec(spans=[L, L], EI=EI, mass_per_length=MU, elements_per_span=20, modes=6, reactions=True,
                     monitor=[])
    model = modal_model(spec)
    r = reaction_model(model.fe, model.vectors, model.omega, model.damping_ratio)
    assert r.names == ("support[1].Rz", "support[2].Rz", "support[3].Rz")
    P = 1.0e5
    zero = np.zeros(model.n_modes)
    R = evaluate_reactions(r, zero, zero, zero, [(0, np.array([L / 2]), np.array([-P]), np.array([0.0]))])
    np.testing.assert_allclose(R, P * np.array([13, 22, -3]) / 32, rtol=1e-12, atol=1e-9 * P)


def test_reaction_inertia_rows_sum_to_the_rigid_body_inertia():
    """The Mueller-Breslau fields of all vertical supports of a continuous beam sum to a rigid
    translation, so the q'' rows sum to the inertia of the modes in a rigid vertical translation,
    V^T M 1 over every DOF (held ones included: consistent mass couples them to their neighbours)."""
    spec = make_spec(spans=[20.0, 25.0], EI=[EI, 1.3 * EI], mass_per_length=MU, modes=8, reactions=True,
                     damping_ratio=0.03, GJ=GJ, polar_mass_moment=IM, path=[{"offset": 1.0}])
    model = modal_model(spec)
    r = reaction_model(model.fe, model.vectors, model.omega, model.damping_ratio)
    full = model.fe.restraints
    rigid = np.array([1.0 if lab == "w" else 0.0 for lab in ("w", "theta", "twist") * (full.K.shape[0] // 3)])
    gamma = model.vectors.T @ (full.M @ rigid)[full.free]
    vertical = [j for j, n in enumerate(r.names) if n.endswith(".Rz")]
    np.testing.assert_allclose(r.rows[2][vertical].sum(axis=0), gamma, rtol=1e-9, atol=1e-9 * np.abs(gamma).max())
    # and a unit downward load anywhere is carried by the supports in total
    for s in (3.0, 20.0, 41.0):
        zero = np.zeros(model.n_modes)
        R = evaluate_reactions(r, zero, zero, zero, [(0, np.array([s]), np.array([-1.0]), np.array([0.0]))])
        assert abs(R[vertical].sum() - 1.0) < 1e-10
        # and the forks take the torque of the load at offset 1 m: -(1 m)(-1 N)
        assert abs(R[[j for j, n in enumerate(r.names) if n.endswith(".Mx")]].sum() - 1.0) < 1e-10


def test_longitudinal_force_reaches_the_fixed_bearing_with_its_lever_arm():
    """Fx at height e on a simply supported beam: Rx = -Fx at the fixed bearing,
    Rz = -/+ e Fx / L at the two supports (moment equilibrium about y)."""
    e = 1.2
    spec = make_spec(axial=True, EA=2.5e11, fixed_bearing=2, reactions=True, horizontal_forces=True,
                     contact_height=e, modes=10)
    model = modal_model(spec)
    r = reaction_model(model.fe, model.vectors, model.omega, model.damping_ratio, e)
    assert r.names == ("support[1].Rz", "support[2].Rz", "support[2].Rx")
    zero = np.zeros(model.n_modes)
    Fx = 3.0e4
    R = evaluate_reactions(r, zero, zero, zero, [(0, np.array([7.0]), np.array([0.0]), np.array([Fx]))])
    np.testing.assert_allclose(R, [-e * Fx / L, e * Fx / L, -Fx], rtol=1e-9)


@pytest.mark.parametrize("table, key, text", [
    ({"GJ": GJ}, "bridge.polar_mass_moment", "needs both GJ"),
    ({"EA": 1e11}, "bridge.EA", "axial = true only"),
    ({"axial": True}, "bridge.EA", "needs the axial rigidity"),
    ({"contact_height": 1.0}, "bridge.contact_height", "horizontal_forces = true only"),
    ({"axial": True, "EA": 1e11, "fixed_bearing": 3}, "bridge.fixed_bearing", "from 1 to 2"),
    ({"GJ": [GJ, GJ], "polar_mass_moment": IM}, "bridge.GJ", "(one per span), got 2"),
    ({"path": [{"offset": 1.0, "name": "left"}, {"offset": -1.0, "name": "left"}]}, "bridge.path[2].name",
     "used twice"),
])
def test_spatial_keys_are_validated(table, key, text):
    with pytest.raises(ScenarioError) as err:
        make_spec(**table)
    assert key in str(err.value) and text in str(err.value)


def test_full_route_takes_the_torsion_beam():
    from bridge_fmu.kernels.full import locate, point_values, powers
    from bridge_fmu.model.operators import path_operator

    spec = make_spec(GJ=GJ, polar_mass_moment=IM, path=[{"offset": 1.5}], route="full")
    fe = fe_model(spec)
    op = path_operator(fe.paths[0])
    u = np.random.default_rng(1).normal(size=fe.n_dofs)
    s = np.array([3.3, 12.5, 21.0])
    seg, x, on = locate(op.breaks, s)
    from bridge_fmu.kernels.modal import shape_values
    np.testing.assert_allclose(point_values(op, seg, powers(x, on), u[:, None])[0][:, 0],
                               shape_values(fe.paths[0].shapes(u[:, None]), s)[:, 0], rtol=1e-12)


@pytest.mark.parametrize("table", [
    {"reactions": True},
    {"reactions": True, "spans": [20.0, 25.0, 20.0], "EI": EI, "supports": ["pinned", {"vertical": 1e9}, "free",
                                                                         "fixed"]},
    {"reactions": True, "axial": True, "EA": 1e11, "fixed_bearing": 2, "GJ": GJ, "polar_mass_moment": IM},
    {"GJ": GJ, "polar_mass_moment": IM},
])
def test_reaction_names_of_the_spec_are_those_of_the_model(table):
    from bridge_fmu.ports import reaction_names

    spec = make_spec(**table)
    assert spec.reaction_names == (reaction_names(fe_model(spec)) if spec.reactions else ())


def test_dynamic_reaction_of_a_moving_force_against_the_analytic_modes(tmp_path):
    """A force crossing a simply supported beam: the FMU's support[1].Rz against virtual work
    with the analytic modes and their closed-form response, R_1 = sum_j q''_j mu L / (j pi)
    - Fz (1 - x_F / L) (Mueller-Breslau field 1 - x / L, modes up to the same frequency)."""
    from bridge_fmu.build import build_bridge_fmu
    from tests.bridge.fmu_driver import Driver

    f_max, P, v, h = 120.0, -1.0e5, 40.92, 1e-3
    spec = make_spec(elements_per_span=100, modes=None, max_frequency=f_max, reactions=True)
    drv = Driver(build_bridge_fmu(spec, tmp_path, (1,)))
    n = int(L / v / h)
    got = []
    try:
        for i in range(n):
            t = i * h
            drv.set_named({"contact[1].s": v * t, "contact[1].v": v, "contact[1].Fz": P})
            got.append(drv.get("support[1].Rz", "support[2].Rz"))
            drv.step(t, h)
    finally:
        drv.close()
    got = np.array(got)
    t = np.arange(n) * h
    j = np.arange(1, 8)
    w = (j * np.pi / L) ** 2 * np.sqrt(EI / MU)
    j, w = j[w <= 2 * np.pi * f_max], w[w <= 2 * np.pi * f_max]
    Om = j * np.pi * v / L
    A = (2 * P / (MU * L))
    q = A / (w**2 - Om**2)[:, None] * (np.sin(np.outer(Om, t)) - (Om / w)[:, None] * np.sin(np.outer(w, t)))
    qdd = A * np.sin(np.outer(Om, t)) - (w**2)[:, None] * q
    R1 = (MU * L / (j * np.pi)) @ qdd - P * (1 - v * t / L)
    err = np.linalg.norm(got[:, 0] - R1) / np.linalg.norm(R1)
    dynamic = np.linalg.norm(got[:, 0] + P * (1 - v * t / L)) / np.linalg.norm(R1)
    print(f'R1 relative L2 {err:.3g}, dynamic share', dynamic)
    assert err < 1e-4, err
    # the dynamic part is there: the reaction departs from the static lever rule
    static = -P * (1 - v * t / L)
    assert np.linalg.norm(got[:, 0] - static) / np.linalg.norm(static) > 10 * err


def test_full_route_fmu_with_torsion_has_the_twist_monitor(tmp_path):
    """(Its values: tests/full/test_full_spatial.py.)"""
    from bridge_fmu.build import port_options
    from bridge_fmu.ports import bridge_ports

    spec = make_spec(GJ=GJ, polar_mass_moment=IM, path=[{"offset": 1.5}], route="full")
    names = [p.name for p in bridge_ports((1,), ["mid"], True, **port_options(spec))]
    assert "monitor.mid.twist" in names and "monitor.mid.uz" in names
