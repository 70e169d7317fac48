"""The grillage deck (``type = "grillage"``) against independent references:
OpenSees (elasticBeamColumn 3D, consistent mass) for frequencies and a static eccentric
load at the same mesh; closed forms (one girder = the beam with torsion, two girders
under a symmetric load = a beam of doubled EI, a two-girder deck with rigid cross beams
= bending-torsion of a rigid section); the lever rule of the wheel tracks; bearing
reactions; spec errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from bridge_fmu.build import fe_model, modal_model
from bridge_fmu.kernels.modal import shape_values
from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam
from bridge_fmu.model.grillage import assemble_grillage
from bridge_fmu.reduction.modal import ReductionOptions, reduce_model
from bridge_fmu.reduction.reactions import evaluate_reactions, reaction_model
from bridge_fmu.spec.bridge import parse_bridge
from bridge_fmu.spec.grillage import GrillageSpec
from tests.eigen_accuracy import assert_same_frequencies
from vbi_common.errors import ProblemCollector, ScenarioError

L = 20.0
SS = [SUPPORTS["pinned"], SUPPORTS["roller"]]
THREE = GrillageSpec(girders=(-2.5, 0.0, 2.5), EI=(9.0e9, 8.0e9, 9.0e9), GJ=(6.0e8, 5.0e8, 6.0e8),
                     mass_per_length=(6500.0, 6000.0, 6500.0), polar_mass_moment=(900.0, 800.0, 900.0),
                     cross_beam_spacing=5.0, cross_EI=2.0e9, cross_GJ=1.5e8, cross_mass_per_length=800.0,
                     cross_polar_mass_moment=60.0)


def table(**over):
    t = {"type": "grillage", "spans": [L], "elements_per_span": 20, "girders": [-2.5, 0.0, 2.5], "girder_EI": 8e9,
         "girder_GJ": 5e8, "girder_mass_per_length": 6000.0, "girder_polar_mass_moment": 800.0,
         "cross_beam_spacing": 5.0, "cross_beam_EI": 2e9, "modes": 12}
    t.update(over)
    return {k: v for k, v in t.items() if v is not None}


def spec_of(**over):
    problems = ProblemCollector("test.toml")
    spec = parse_bridge(table(**over), problems, "bridge", Path("."))
    problems.raise_if_any()
    return spec


def problems_of(**over) -> str:
    with pytest.raises(ScenarioError) as exc:
        spec_of(**over)
    return str(exc.value)


# ---------------------------------------------------------------- OpenSees, the same grillage

def opensees_grillage(g: GrillageSpec, n_el: int, fork: bool = True, spans=(L,)):
    """The grillage as OpenSees elasticBeamColumn elements (E = G = 1: Iy = EI, J = GJ; the
    torsional mass rho J / A of the consistent mass is the polar mass moment: A = mu J / I_m).
    The deck plane's in-plane DOFs (ux, uy, rz) are fixed, as in the grillage model; ``n_el``
    elements per span, pinned bearings under every girder at every span end."""
    import openseespy.opensees as ops

    x = np.concatenate([[0.0]] + [sum(spans[:i]) + np.linspace(0.0, spans[i], n_el + 1)[1:]
                                  for i in range(len(spans))])
    nx = x.size
    ends = set(range(0, nx, n_el))
    ops.wipe()
    ops.model("basic", "-ndm", 3, "-ndf", 6)
    tag = lambda k, i: k * nx + i + 1   # noqa: E731
    for k, y in enumerate(g.girders):
        for i in range(nx):
            ops.node(tag(k, i), float(x[i]), float(y), 0.0)
            end = i in ends
            ops.fix(tag(k, i), 1, 1, 1 if end else 0, 1 if end and fork else 0, 0, 1)
    ops.geomTransf("Linear", 1, 0.0, 0.0, 1.0)
    e = 1

    def element(n1, n2, EI, GJ, mu, Im):
        nonlocal e
        A = mu * GJ / Im if Im > 0 else 1.0
        ops.element("elasticBeamColumn", e, n1, n2, A, 1.0, 1.0, GJ, EI, 1.0, 1, "-mass", mu, "-cMass")
        e += 1

    for k in range(g.n_girders):
        for i in range(nx - 1):
            element(tag(k, i), tag(k, i + 1), g.EI[k], g.GJ[k], g.mass_per_length[k], g.polar_mass_moment[k])
    step = round(g.cross_beam_spacing / (spans[0] / n_el)) if g.n_girders > 1 else 0
    for k in range(g.n_girders - 1):
        for i in range(0, nx, step):
            element(tag(k, i), tag(k + 1, i), g.cross_EI, g.cross_GJ, g.cross_mass_per_length,
                    g.cross_polar_mass_moment)
    return ops, x, tag


@pytest.fixture
def opensees():
    from tests.opensees.conftest import _missing
    if _missing():
        pytest.skip(_missing())
    import openseespy.opensees as ops
    yield
    ops.wipe()


def test_frequencies_match_opensees(opensees):
    n_el = 20
    ops, _, _ = opensees_grillage(THREE, n_el)
    lam = np.array(ops.eigen("-fullGenLapack", 16))
    f_ops = np.sqrt(lam) / (2 * np.pi)
    fe = assemble_grillage([L], SS, n_el, THREE)
    f = reduce_model(fe, ReductionOptions(modes=16, solver="dense")).frequency_hz
    err = np.abs(f / f_ops - 1)
    assert np.all(err < 1e-4), err
    assert err.max() < 1e-8          # the same elements: equal to round-off
    # the sparse solver (spectrum slicing) finds the same, to the eigensolvers' round-off of the
    # largest eigenvalue, eps w2_max / w2_i relative (tests/eigen_accuracy.py; up to 4e-10 for
    # this grillage's first mode, against the rtol = 1e-9 this compared at before)
    fs = reduce_model(fe, ReductionOptions(modes=16, solver="sparse")).frequency_hz
    assert_same_frequencies(fs, f, fe.K, fe.M)


@pytest.mark.parametrize("fork", [True, False])
def test_continuous_two_span_frequencies_match_opensees(opensees, fork):
    """Two equal spans, the middle bearings under every girder, with and without fork supports."""
    import dataclasses

    g = dataclasses.replace(THREE, fork_supports=fork)
    ops, _, _ = opensees_grillage(g, 12, fork=fork, spans=(15.0, 15.0))
    f_ops = np.sqrt(np.array(ops.eigen("-fullGenLapack", 12))) / (2 * np.pi)
    fe = assemble_grillage([15.0, 15.0], [SUPPORTS["pinned"]] * 3, 12, g)
    f = reduce_model(fe, ReductionOptions(modes=12, solver="dense")).frequency_hz
    assert np.max(np.abs(f / f_ops - 1)) < 1e-8


@pytest.mark.parametrize("y", [1.0, 2.5, 3.2, -0.7])
def test_static_eccentric_load_matches_opensees(opensees, y):
    """A 100 kN load at x = 8 m on a wheel track at y: between girders it goes to the two
    neighbours by the lever rule, beyond the edge girder as a force and a torque on it."""
    n_el = 20
    ops, x, tag = opensees_grillage(THREE, n_el)
    i = 8
    P = -1.0e5
    ys = THREE.girders
    ops.timeSeries("Constant", 1)
    ops.pattern("Plain", 1, 1)
    if y >= ys[-1]:
        ops.load(tag(2, i), 0.0, 0.0, P, P * (y - ys[-1]), 0.0, 0.0)
    else:
        a = int(np.searchsorted(ys, y, side="right")) - 1
        eta = (y - ys[a]) / (ys[a + 1] - ys[a])
        ops.load(tag(a, i), 0.0, 0.0, (1 - eta) * P, 0.0, 0.0, 0.0)
        ops.load(tag(a + 1, i), 0.0, 0.0, eta * P, 0.0, 0.0, 0.0)
    ops.constraints("Plain")
    ops.numberer("Plain")
    ops.system("FullGeneral")
    ops.test("NormDispIncr", 1e-14, 5)
    ops.algorithm("Linear")
    ops.integrator("LoadControl", 1.0)
    ops.analysis("Static")
    assert ops.analyze(1) == 0
    fe = assemble_grillage([L], SS, n_el, THREE, path_offsets=(y,))
    u = spla.spsolve(fe.K.tocsc(), fe.paths[0].load_vectors(np.array([x[i]]), fe.n_dofs)[:, 0] * P)
    got = {(node, name): u[j] for j, (node, name) in enumerate(fe.dof_labels)}
    w_ops = np.array([ops.nodeDisp(tag(k, j), 3) for k in range(3) for j in range(n_el + 1)])
    t_ops = np.array([ops.nodeDisp(tag(k, j), 4) for k in range(3) for j in range(n_el + 1)])
    w = np.array([got.get((k * (n_el + 1) + j + 1, "w"), 0.0) for k in range(3) for j in range(n_el + 1)])
    t = np.array([got.get((k * (n_el + 1) + j + 1, "twist"), 0.0) for k in range(3) for j in range(n_el + 1)])
    assert np.max(np.abs(w - w_ops)) < 1e-9 * np.max(np.abs(w_ops))
    assert np.max(np.abs(t - t_ops)) < 1e-9 * np.max(np.abs(t_ops))
    # and the path under the load deflects as the interpolation of those nodal values says
    uz = shape_values(fe.paths[0].shapes(u[:, None]), np.array([x[i]]))[0, 0]
    if y >= ys[-1]:
        expect = w_ops[2 * (n_el + 1) + i] + t_ops[2 * (n_el + 1) + i] * (y - ys[-1])
    else:
        expect = (1 - eta) * w_ops[a * (n_el + 1) + i] + eta * w_ops[(a + 1) * (n_el + 1) + i]
    assert abs(uz / expect - 1) < 1e-9


# ---------------------------------------------------------------- closed forms

def test_one_girder_is_the_beam_with_torsion():
    EI, mu, GJ, Im = 1.2e10, 9000.0, 6.0e9, 1.5e4
    g = GrillageSpec(girders=(0.0,), EI=(EI,), GJ=(GJ,), mass_per_length=(mu,), polar_mass_moment=(Im,),
                     cross_beam_spacing=None)
    grill = assemble_grillage([L], SS, 100, g, path_offsets=(1.5,))
    beam = assemble_beam(Beam([L], [BeamSection(EI, mu, GJ, Im)], SS, 100, path_offsets=(1.5,)))
    assert grill.dof_labels == beam.dof_labels
    assert abs(grill.K - beam.K).max() == 0.0 and abs(grill.M - beam.M).max() == 0.0
    V = np.eye(grill.n_dofs)[:, ::97]
    np.testing.assert_array_equal(grill.paths[0].shapes(V).coef, beam.paths[0].shapes(V).coef)
    np.testing.assert_array_equal(grill.twist_path.shapes(V).coef, beam.twist_path.shapes(V).coef)
    f = reduce_model(grill, ReductionOptions(modes=6, solver="dense")).frequency_hz
    bending = np.arange(1, 4) ** 2 * np.pi / (2 * L**2) * np.sqrt(EI / mu)
    torsion = np.arange(1, 2) / (2 * L) * np.sqrt(GJ / Im)    # linear twist elements: (pi i / n)^2 / 24
    for fe_ in np.concatenate([bending, torsion]):
        assert np.min(np.abs(f / fe_ - 1)) < 1e-4


def test_two_girders_under_a_symmetric_load_are_a_beam_of_doubled_EI():
    EI, mu = 8.0e9, 6000.0
    g = GrillageSpec(girders=(-1.5, 1.5), EI=(EI, EI), GJ=(4e8, 4e8), mass_per_length=(mu, mu),
                     polar_mass_moment=(500.0, 500.0), cross_beam_spacing=5.0, cross_EI=5e12)
    fe = assemble_grillage([L], SS, 40, g, path_offsets=(0.0,))
    P = -2.0e5
    u = spla.spsolve(fe.K.tocsc(), fe.paths[0].load_vectors(np.array([L / 2]), fe.n_dofs)[:, 0] * P)
    mid = shape_values(fe.paths[0].shapes(u[:, None]), np.array([L / 2]))[0, 0]
    assert abs(mid / (P * L**3 / (48 * 2 * EI)) - 1) < 1e-9        # Hermite elements: exact at a node
    assert abs(shape_values(fe.twist_path.shapes(u[:, None]), np.array([L / 2]))[0, 0]) < 1e-12 * abs(mid)
    # the symmetric modes are the beam's (2 EI over 2 mu), analytic within 1e-4 at 40 elements
    m = reduce_model(fe, ReductionOptions(modes=10, solver="dense"))
    bending = np.arange(1, 4) ** 2 * np.pi / (2 * L**2) * np.sqrt(2 * EI / (2 * mu))
    for fb in bending:
        assert np.min(np.abs(m.frequency_hz / fb - 1)) < 1e-4


def test_two_girders_with_rigid_cross_beams_twist_as_a_rigid_section():
    """Cross beams at every node, rigid in bending, no torsion: the section rotates rigidly
    (w = -+ theta d/2, girder twist = theta), so the antisymmetric modes obey
    w^2 = (EI d^2 / 2 k^4 + 2 GJ k^2) / (mu d^2 / 2 + 2 I_m), k = i pi / L."""
    EI, mu, GJ, Im, d = 8.0e9, 6000.0, 4.0e8, 500.0, 3.0
    n_el = 200
    g = GrillageSpec(girders=(-d / 2, d / 2), EI=(EI, EI), GJ=(GJ, GJ), mass_per_length=(mu, mu),
                     polar_mass_moment=(Im, Im), cross_beam_spacing=L / n_el, cross_EI=1e15)
    fe = assemble_grillage([L], SS, n_el, g)
    m = reduce_model(fe, ReductionOptions(modes=6, solver="sparse"))
    k = np.arange(1, 3) * np.pi / L
    f_t = np.sqrt((EI * d**2 / 2 * k**4 + 2 * GJ * k**2) / (mu * d**2 / 2 + 2 * Im)) / (2 * np.pi)
    for ft in f_t:
        assert np.min(np.abs(m.frequency_hz / ft - 1)) < 1e-4, (m.frequency_hz, f_t)


def test_tracks_are_linear_across_and_work_conjugate():
    fe = assemble_grillage([L], SS, 20, THREE, path_offsets=(1.0, 0.0, 2.5, 3.5, -3.0))
    rng = np.random.default_rng(3)
    V = rng.standard_normal((fe.n_dofs, 4))
    girder = [assemble_grillage([L], SS, 20, THREE, path_offsets=(y,)).paths[0] for y in THREE.girders]
    s = np.array([0.3, 7.7, 12.5, 19.9])
    w = [shape_values(p.shapes(V), s) for p in girder]
    np.testing.assert_allclose(shape_values(fe.paths[0].shapes(V), s), 0.6 * w[1] + 0.4 * w[2], rtol=1e-13)
    np.testing.assert_allclose(shape_values(fe.paths[1].shapes(V), s), w[1], rtol=0, atol=0)
    np.testing.assert_allclose(shape_values(fe.twist_path.shapes(V), s), (w[2] - w[0]) / 5.0, rtol=1e-12,
                               atol=1e-14)
    for p in fe.paths:                   # a unit force's load vector is the transpose of the deflection
        F = p.load_vectors(s, fe.n_dofs)
        np.testing.assert_allclose(F.T @ V, shape_values(p.shapes(V), s), rtol=1e-12, atol=1e-12)


def test_bearing_reactions_follow_the_lever_rule():
    """A static load on a track between girders 2 and 3 of a deck with flexible cross beams:
    the six bearings carry it in total, and the load's side carries the most."""
    spec = spec_of(reactions=True, path=[{"offset": 1.0}], monitor=[], modes=10)
    assert spec.reaction_names == tuple(f"support[{i}].Rz" for i in range(1, 7)) + \
        tuple(f"support[{i}].Mx" for i in range(1, 7))
    model = modal_model(spec)
    r = reaction_model(model.fe, model.vectors, model.omega, model.damping_ratio)
    assert r.names == spec.reaction_names
    zero = np.zeros(model.n_modes)
    R = evaluate_reactions(r, zero, zero, zero, [(0, np.array([5.0]), np.array([-1.0e5]), np.array([0.0]))])
    Rz, Mx = R[:6], R[6:]
    assert abs(Rz.sum() - 1.0e5) < 1e-6
    # moments about the entry line and about the deck axis balance too (the load at x = 5 m, y = 1 m)
    x_b = np.repeat([0.0, L], 3)
    y_b = np.tile([-2.5, 0.0, 2.5], 2)
    assert abs(Rz @ x_b - 5.0e5) < 1e-9 * 5.0e5
    assert abs(Rz @ y_b + Mx.sum() - 1.0e5) < 1e-9 * 1.0e5
    assert Rz[2] > Rz[1] > Rz[0] and Rz[5] > Rz[4] > Rz[3]
    # without fork supports the bearings' vertical forces alone hold the deck's twist
    free = spec_of(reactions=True, path=[{"offset": 1.0}], monitor=[], modes=10, fork_supports=False)
    assert free.reaction_names == tuple(f"support[{i}].Rz" for i in range(1, 7))
    m2 = modal_model(free)
    r2 = reaction_model(m2.fe, m2.vectors, m2.omega, m2.damping_ratio)
    R2 = evaluate_reactions(r2, np.zeros(m2.n_modes), np.zeros(m2.n_modes), np.zeros(m2.n_modes),
                            [(0, np.array([5.0]), np.array([-1.0e5]), np.array([0.0]))])
    assert abs(R2 @ y_b - 1.0e5) < 1e-9 * 1.0e5 and abs(R2 @ x_b - 5.0e5) < 1e-9 * 5.0e5


def test_model_data_and_native_file():
    """The grillage needs nothing new of the FMU: its tracks are piecewise cubic shapes."""
    import io

    from bridge_fmu.build import port_options
    from bridge_fmu.ports import bridge_ports
    from bridge_fmu.routes.modal.build import model_data
    from bridge_fmu.routes.modal.native_data import read_bridge_model, write_bridge_model
    spec = spec_of(path=[{"offset": 3.0, "name": "left"}, {"offset": 1.0, "name": "right"}],
                   monitor=[{"name": "mid", "s": 10.0}], reactions=True)
    model = modal_model(spec)
    data = model_data(spec, model, (1, 2))
    ports = bridge_ports((1, 2), ["mid"], False, **port_options(spec))
    names = [p.name for p in ports]
    assert "monitor.mid.twist" in names and "monitor.mid.My" not in names and "support[6].Rz" in names
    assert "support[6].Mx" in names
    arrays = dict(np.load(io.BytesIO(data)))
    blob, _ = write_bridge_model(arrays, ports)
    back = read_bridge_model(blob)
    np.testing.assert_array_equal(back["paths"][0][1], arrays["path0_coef"])
    np.testing.assert_array_equal(back["monitor_twist"], arrays["monitor_twist"])
    assert spec.names_of_paths == ("left", "right")


def test_longitudinal_force_shapes_of_a_track():
    """With horizontal_forces, Fx at contact_height h loads the girders' bending through the
    surface point's longitudinal displacement -h dw/dx, weighted across like the deflection."""
    spec = spec_of(path=[{"offset": 1.0}], horizontal_forces=True, contact_height=0.8)
    model = modal_model(spec)
    uz = model.fe.paths[0].shapes(model.vectors).coef
    fx = model.fe.paths[0].longitudinal_shapes(model.vectors, 0.8).coef
    np.testing.assert_allclose(fx[:, :3], -0.8 * uz[:, 1:] * np.array([1.0, 2.0, 3.0])[None, :, None],
                               rtol=1e-13, atol=1e-13 * np.abs(fx).max())
    assert np.all(fx[:, 3] == 0.0)


# ---------------------------------------------------------------- the [bridge] table

def test_spec_errors_name_key_value_and_expectation():
    msg = problems_of(girders=[0.0, 0.0], cross_beam_spacing=3.0, girder_EI=[1e9, 2e9], girder_GJ=-1.0,
                      wobble=1)
    assert "bridge.girders: expected increasing positions" in msg and "[0.0, 0.0]" in msg
    assert "bridge.wobble: unknown key (value " in msg and "(for a bridge of type 'grillage')" in msg
    assert "bridge.girder_GJ: must be >= 0 N m^2, got -1.0" in msg
    msg = problems_of(girder_EI=[1e9, 2e9], cross_beam_spacing=3.0)
    assert "bridge.girder_EI: expected 3 values (one per girder), got 2" in msg
    assert "bridge.cross_beam_spacing: 3.0 m does not divide span 1 (20 m) into whole bays" in msg
    msg = problems_of(cross_beam_spacing=2.5, elements_per_span=20, girder_mass_per_length=None)
    assert "bridge.girder_mass_per_length: missing" in msg
    assert "2.5 m puts 8 bays on span 1, but elements_per_span = 20 is not a multiple of 8" in msg
    assert spec_of(cross_beam_spacing=2.5, elements_per_span=24).grillage.cross_beam_spacing == 2.5
    assert "bridge.girder_spacing: missing" in problems_of(girders=3)
    assert "applies to two or more girders only" in problems_of(girders=[0.0], cross_beam_spacing=None,
                                                                cross_beam_EI=1e9)
    assert "bridge.spans: missing" in problems_of(spans=None)
    assert "bridge.fork_supports: expected true or false, got 'yes'" in problems_of(fork_supports="yes")
    # girders = N with a spacing: centred on the axis
    assert spec_of(girders=3, girder_spacing=2.0).grillage.girders == (-2.0, 0.0, 2.0)


def test_zero_girder_torsion_is_refused_unless_cross_beams_meet_every_node():
    # twist DOFs between cross beams with no stiffness: K singular (it was a rigid-body error naming [bridge])
    for over in ({"girder_GJ": 0.0}, {"girder_GJ": [5e8, 0.0, 5e8]},
                 {"girders": [0.0], "girder_GJ": 0.0, "cross_beam_spacing": None, "cross_beam_EI": None}):
        msg = problems_of(**over)
        assert "bridge.girder_GJ: 0 N m^2" in msg and "K singular" in msg, msg
    assert "(girder 2)" in problems_of(girder_GJ=[5e8, 0.0, 5e8])
    # a cross beam at every node (20 elements, 1 m): the cross beams' bending holds the twist
    model = modal_model(spec_of(girder_GJ=0.0, cross_beam_spacing=1.0))
    assert model.n_modes == 12 and model.frequency_hz[0] > 0


def test_one_girder_without_fork_supports_is_refused():
    with pytest.raises(ScenarioError, match="free to twist about the deck axis"):
        fe_model(spec_of(girders=[0.0], cross_beam_spacing=None, cross_beam_EI=None, fork_supports=False))
    # two girders hold the deck's twist by their bearings
    assert fe_model(spec_of(fork_supports=False)).n_dofs > 0


def test_native_and_python_bridge_fmus_agree_on_a_grillage(tmp_path):
    """Both backends of the bridge FMU run the grillage from the same shape data (no new C):
    a force on the cantilever track and one between girders crossing, outputs equal to round-off."""
    from bridge_fmu.build import build_bridge_fmu
    from tests.bridge.fmu_driver import Driver

    spec = spec_of(path=[{"offset": 3.2}, {"offset": 1.0}], monitor=[{"name": "mid", "s": 10.0, "path": 2}],
                   reactions=True, damping_ratio=0.02)
    names = ("contact[1].uz", "contact[1].duz", "contact[2].dduz", "monitor.mid.uz", "monitor.mid.twist",
             "support[3].Rz", "support[4].Rz")
    v, h, out = 25.0, 2e-3, {}
    for backend in ("native", "python"):
        drv = Driver(build_bridge_fmu(spec, tmp_path / backend, (1, 2), backend=backend))
        rows = []
        try:
            for i in range(int(L / v / h)):
                t = i * h
                drv.set_named({"contact[1].s": v * t, "contact[1].v": v, "contact[1].Fz": -6.0e4,
                               "contact[2].s": v * t - 2.0, "contact[2].v": v, "contact[2].Fz": -4.0e4})
                drv.step(t, h)
                rows.append(drv.get(*names))
        finally:
            drv.close()
        out[backend] = np.array(rows)
    scale = np.max(np.abs(out["python"]), axis=0)
    assert np.all(scale > 0)
    assert np.max(np.abs(out["native"] - out["python"]) / scale) < 1e-12
