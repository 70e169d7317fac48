"""Tier 3: the full-order bridge FMU under fmpy: state roll-back, step-size changes, derivatives, statics."""

import numpy as np
import pytest

from bridge_fmu.build import build_bridge_fmu
from tests.bridge.conftest import EI, L, make_spec
from tests.bridge.fmu_driver import Driver
from vbi_common.errors import ScenarioError

pytestmark = pytest.mark.integration


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    return build_bridge_fmu(make_spec(route="full"), tmp_path_factory.mktemp("full"), (1,))


def _record(d, t0, h, n):
    out = []
    for i in range(n):
        t = t0 + i * h
        d.set_named({"contact[1].s": 20.0 * t, "contact[1].v": 20.0, "contact[1].Fz": -1e5, "contact[1].dFz": 10.0})
        d.step(t, h)
        out.append(d.get("contact[1].uz", "contact[1].duz", "contact[1].dduz", "monitor.mid.uz", "monitor.mid.az"))
    return out


def test_model_description_and_ports(fmu):
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    assert md.coSimulation.modelIdentifier == "VbiFullBridge"
    assert md.coSimulation.canGetAndSetFMUstate
    names = {v.name for v in md.modelVariables}
    assert {"contact[1].s", "contact[1].dFz", "contact[1].dduz", "monitor.mid.uz", "monitor.mid.My"} <= names
    assert "full order, 80 DOFs, average_acceleration" in md.description


def test_state_roll_back_and_step_size_change(fmu):
    d = Driver(fmu)
    _record(d, 0.0, 1e-3, 100)
    state = d.fmu.getFMUstate()
    first = _record(d, 0.1, 1e-3, 50)
    d.fmu.setFMUstate(state)
    assert _record(d, 0.1, 1e-3, 50) == first
    restored = d.fmu.deSerializeFMUstate(d.fmu.serializeFMUstate(state))
    d.fmu.setFMUstate(restored)
    coarse = _record(d, 0.1, 2e-3, 25)                   # another step size: refactorised
    d.fmu.setFMUstate(restored)
    assert _record(d, 0.1, 1e-3, 50) == first            # and back: the first factorisation again
    d.fmu.setFMUstate(restored)
    assert _record(d, 0.1, 2e-3, 25) == coarse
    # the coarse run ends where the fine one does, to the accuracy of the method
    assert coarse[-1][3] == pytest.approx(first[-1][3], rel=1e-2)
    d.fmu.freeFMUstate(state)
    d.fmu.freeFMUstate(restored)
    d.close()
    assert np.isfinite(np.array(coarse)).all()


def test_total_derivatives_match_finite_differences(tmp_path):
    """duz, dduz of a point moving at 30 m/s over the freely vibrating beam vs 5-point differences of uz.

    Stiffness-proportional damping removes the element-scale modes the step load excites
    (their Newmark velocities are not derivatives a difference stencil resolves); the
    lowest modes keep a damping ratio below 1e-3. Samples start 10 ms after the switch to
    the fine step, when the modes the coarse steps could not damp have died out.
    """
    spec = make_spec(route="full", rayleigh={"alpha": 0.0, "beta": 2e-5})
    d = Driver(build_bridge_fmu(spec, tmp_path, (1,)))
    h = 1e-3
    for i in range(60):
        d.set_named({"contact[1].s": 7.0, "contact[1].v": 0.0, "contact[1].Fz": -2e5 if i < 30 else 0.0})
        d.step(i * h, h)
    t0, hf, v, s0 = 60 * h, 1e-5, 30.0, 3.0
    n, skip = 3000, 1000
    uz, duz, dduz = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        d.set_named({"contact[1].s": s0 + v * i * hf, "contact[1].v": v, "contact[1].Fz": 0.0})
        uz[i], duz[i], dduz[i] = d.get("contact[1].uz", "contact[1].duz", "contact[1].dduz")
        d.step(t0 + i * hf, hf)
    d.close()
    s = s0 + v * np.arange(n) * hf
    node_dist = np.abs((s / (L / 40)) - np.round(s / (L / 40))) * (L / 40)
    ok = np.nonzero(node_dist[2:-2] > 3 * v * hf)[0] + 2
    ok = ok[ok >= skip]
    fd1 = (uz[ok - 2] - 8 * uz[ok - 1] + 8 * uz[ok + 1] - uz[ok + 2]) / (12 * hf)
    fd2 = (-uz[ok - 2] + 16 * uz[ok - 1] - 30 * uz[ok] + 16 * uz[ok + 1] - uz[ok + 2]) / (12 * hf**2)
    assert ok.size > 1500
    assert np.max(np.abs(duz[ok] - fd1)) <= 1e-5 * np.max(np.abs(duz))
    assert np.max(np.abs(dduz[ok] - fd2)) <= 1e-4 * np.max(np.abs(dduz))


def test_static_load_settles_on_exact_deflection_and_moment(tmp_path):
    """Rayleigh damping fitted to ratio 1 (lowest and 6th mode): the beam settles on P L^3 / 48 EI.

    Generalized-alpha (rho_inf = 0.5): the trapezoidal rule is not L-stable, and the
    stiff overdamped element modes would ring on at the 1e-8 level for a long time.
    """
    spec = make_spec(route="full", modes=6, damping_ratio=1.0,
                     full={"integrator": "generalized_alpha", "rho_infinity": 0.5},
                     monitor=[{"name": "mid", "s": L / 2}, {"name": "quarter", "s": L / 4}])
    d = Driver(build_bridge_fmu(spec, tmp_path, (1,)))
    P = -1e5
    for i in range(400):
        d.set_named({"contact[1].s": L / 2, "contact[1].Fz": P})
        d.step(i * 0.01, 0.01)
    uz_mid, uz_c, my_quarter, az = d.get("monitor.mid.uz", "contact[1].uz", "monitor.quarter.My", "monitor.mid.az")
    d.close()
    assert uz_mid == pytest.approx(P * L**3 / (48 * EI), rel=1e-8)
    assert uz_c == uz_mid
    assert my_quarter == pytest.approx(-P / 2 * L / 4, rel=1e-8)
    assert abs(az) < 1e-9


def test_path_acceleration_adds_its_term_to_dduz(tmp_path):
    """The beam settled under P at s = a (as above), then a path acceleration A: dduz gains
    exactly A duz/ds, the closed-form slope of a simply supported beam under a point load,
    P b (L^2 - b^2 - 3 a^2) / (6 EI L) with b = L - a (the s'' Phi' q term of the modal route)."""
    spec = make_spec(route="full", modes=6, damping_ratio=1.0,
                     full={"integrator": "generalized_alpha", "rho_infinity": 0.5})
    d = Driver(build_bridge_fmu(spec, tmp_path, (1,)))
    P, a, A = -1e5, 5.0, 4.0
    for i in range(400):
        d.set_named({"contact[1].s": a, "contact[1].Fz": P})
        d.step(i * 0.01, 0.01)
    still = d.get("contact[1].dduz")[0]
    d.set_named({"contact[1].a": A})
    moving = d.get("contact[1].dduz")[0]
    d.close()
    b = L - a
    slope = P * b * (L**2 - b**2 - 3 * a**2) / (6 * EI * L)
    assert moving - still == pytest.approx(A * slope, rel=1e-6)


def test_route_errors_name_the_key():
    with pytest.raises(ScenarioError,
                       match=r"bridge.route: unknown route 'direct'; expected one of \['modal', 'full', 'opensees'\]"):
        make_spec(route="direct")
    with pytest.raises(ScenarioError, match=r"bridge.full: the \[bridge.full\] table applies to route = \"full\" only"):
        make_spec(full={"time_step": 1e-4})
    with pytest.raises(ScenarioError, match=r"bridge.full.integrator: unknown integrator 'euler'; expected one of"):
        make_spec(route="full", full={"integrator": "euler"})
    with pytest.raises(ScenarioError, match=r"bridge.full.rho_infinity: applies to integrator = \"generalized_alpha\""):
        make_spec(route="full", full={"rho_infinity": 0.5})
    spec = make_spec(route="full", modes=3, damping_ratio=[0.01, 0.02, 0.03])
    with pytest.raises(ScenarioError, match=r"bridge.damping_ratio: a list of modal damping ratios has no full-order"):
        build_bridge_fmu(spec, ".", (1,))
