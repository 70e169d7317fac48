"""Tier 3: the built bridge FMU under fmpy, driven by a small scripted loop."""

import subprocess
import sys
import textwrap

import numpy as np
import pytest
from fmpy.validation import validate_fmu

from bridge_fmu.build import build_bridge_fmu

from .conftest import EI, MU, L, make_spec
from .fmu_driver import Driver

pytestmark = pytest.mark.integration

F1 = np.pi / (2 * L**2) * np.sqrt(EI / MU)      # first natural frequency, Hz
R1_DAF = {0.1: 1.097, 0.3: 1.411, 0.6: 1.731, 1.0: 1.548}   # ../shared/REFERENCES.md R1


def fryba_midspan_daf(alpha, n_modes=199, samples=4000):
    """Peak midspan deflection / static, from Fryba's undamped series (force on the beam)."""
    if abs(alpha - round(alpha)) < 1e-9:
        alpha += 1e-7      # the resonant term is 0/0 at integer alpha; the DAF is continuous in alpha
    v = alpha * 2 * F1 * L
    w = np.pi * v / L
    t = np.linspace(0, L / v, samples)
    j = np.arange(1, n_modes + 1)[:, None]
    wj = (j * np.pi / L) ** 2 * np.sqrt(EI / MU)
    terms = (np.sin(j * w * t) - alpha / j * np.sin(wj * t)) / (j**2 * (j**2 - alpha**2)) * np.sin(j * np.pi / 2)
    u = 2 * L**3 / (np.pi**4 * EI) * terms.sum(axis=0)     # per unit force, downward
    return u.max() / (L**3 / (48 * EI))


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = {}
    for modes in (10, 40):
        out[modes] = build_bridge_fmu(make_spec(modes=modes), tmp_path_factory.mktemp(f"b{modes}"), (1,))
    return out


def test_validator_finds_nothing(fmus):
    for path in fmus.values():
        assert validate_fmu(str(path)) == []


def run_moving_force(path, alpha, h, P=-1.0e5):
    v = alpha * 2 * F1 * L
    d = Driver(path)
    n = int(np.ceil(L / v / h))
    peak = 0.0
    for i in range(n + 1):
        t = i * h
        d.set_named({"contact[1].s": v * t, "contact[1].v": v, "contact[1].Fz": P})
        peak = min(peak, d.get("monitor.mid.uz")[0])
        d.step(t, h)
    d.close()
    return peak / (P * L**3 / (48 * EI))


@pytest.mark.parametrize("modes", [10, 40])
@pytest.mark.parametrize("h", [1e-3, 5e-3])
@pytest.mark.parametrize("alpha", sorted(R1_DAF))
def test_moving_force_daf(fmus, alpha, h, modes):
    series = fryba_midspan_daf(alpha)
    assert series == pytest.approx(R1_DAF[alpha], abs=1.5e-3)   # the table is the series
    daf = run_moving_force(fmus[modes], alpha, h)
    assert daf == pytest.approx(R1_DAF[alpha], rel=5e-3)


def test_total_derivatives_match_finite_differences(fmus):
    """duz, dduz of a point moving at 30 m/s over the freely vibrating beam vs 5-point differences of uz."""
    d = Driver(fmus[10])
    h = 1e-3
    for i in range(60):                       # load the beam at 7 m, then let it vibrate freely
        d.set_named({"contact[1].s": 7.0, "contact[1].v": 0.0, "contact[1].Fz": -2e5 if i < 30 else 0.0})
        d.step(i * h, h)
    t0, hf, v, s0 = 60 * h, 1e-5, 30.0, 3.0
    n = 4000
    uz, duz, dduz = np.empty(n), np.empty(n), np.empty(n)
    for i in range(n):
        d.set_named({"contact[1].s": s0 + v * i * hf, "contact[1].v": v, "contact[1].Fz": 0.0})
        uz[i], duz[i], dduz[i] = d.get("contact[1].uz", "contact[1].duz", "contact[1].dduz")
        d.step(t0 + i * hf, hf)
    d.close()
    s = s0 + v * np.arange(n) * hf
    node_dist = np.abs((s / (L / 40)) - np.round(s / (L / 40))) * (L / 40)
    ok = np.nonzero(node_dist[2:-2] > 3 * v * hf)[0] + 2    # stencils that stay inside one element
    fd1 = (uz[ok - 2] - 8 * uz[ok - 1] + 8 * uz[ok + 1] - uz[ok + 2]) / (12 * hf)
    fd2 = (-uz[ok - 2] + 16 * uz[ok - 1] - 30 * uz[ok] + 16 * uz[ok + 1] - uz[ok + 2]) / (12 * hf**2)
    assert ok.size > 3000
    assert np.max(np.abs(duz[ok] - fd1)) <= 1e-6 * np.max(np.abs(duz))
    assert np.max(np.abs(dduz[ok] - fd2)) <= 1e-6 * np.max(np.abs(dduz))
    assert np.max(np.abs(v * np.gradient(uz, s))) > 0.1 * np.max(np.abs(duz))   # the convective part matters


def _record(d, t0, h, n):
    out = []
    for i in range(n):
        t = t0 + i * h
        d.set_named({"contact[1].s": 20.0 * t, "contact[1].v": 20.0, "contact[1].Fz": -1e5, "contact[1].dFz": 10.0})
        d.step(t, h)
        out.append(d.get("contact[1].uz", "contact[1].duz", "contact[1].dduz", "monitor.mid.uz", "monitor.mid.az"))
    return out


def test_fmu_state_roll_back_is_bit_identical(fmus):
    d = Driver(fmus[10])
    _record(d, 0.0, 1e-3, 100)
    state = d.fmu.getFMUstate()
    first = _record(d, 0.1, 1e-3, 50)
    d.fmu.setFMUstate(state)
    again = _record(d, 0.1, 1e-3, 50)
    assert first == again
    blob = d.fmu.serializeFMUstate(state)
    restored = d.fmu.deSerializeFMUstate(blob)
    _record(d, 0.15, 1e-3, 10)
    d.fmu.setFMUstate(restored)
    assert _record(d, 0.1, 1e-3, 50) == first
    d.fmu.freeFMUstate(state)
    d.fmu.freeFMUstate(restored)
    d.close()


def test_static_load_gives_exact_deflection_and_moment(tmp_path):
    """Critically damped modes settle on the static solution: P L^3/48EI and M = P x/2 (static mode at the load)."""
    spec = make_spec(modes=6, damping_ratio=1.0, static_modes=[L / 2],
                     monitor=[{"name": "mid", "s": L / 2}, {"name": "quarter", "s": L / 4}])
    d = Driver(build_bridge_fmu(spec, tmp_path, (1,)))
    P = -1e5
    for i in range(300):
        d.set_named({"contact[1].s": L / 2, "contact[1].Fz": P})
        d.step(i * 0.01, 0.01)
    uz_mid, my_quarter, az = d.get("monitor.mid.uz", "monitor.quarter.My", "monitor.mid.az")
    d.close()
    assert uz_mid == pytest.approx(P * L**3 / (48 * EI), rel=1e-8)
    assert my_quarter == pytest.approx(-P / 2 * L / 4, rel=1e-8)    # sagging is positive
    assert abs(az) < 1e-9


def test_paths_offsets_and_rigid_ground(tmp_path):
    spec = make_spec(path=[{"offset": -0.7175}, {"offset": 0.7175}])
    d = Driver(build_bridge_fmu(spec, tmp_path, (1, 2, 1)))
    for i in range(50):
        d.set_named({"contact[1].s": 10.0, "contact[2].s": 10.0, "contact[3].s": -5.0,
                     "contact[1].Fz": -5e4, "contact[2].Fz": -5e4, "contact[3].Fz": -1e9})
        d.step(i * 1e-3, 1e-3)
    u1, u2, u3 = d.get("contact[1].uz", "contact[2].uz", "contact[3].uz")
    d.close()
    assert u1 < 0 and u1 == u2          # a planar beam: the same deflection under both rails
    assert u3 == 0.0                    # off the bridge: no deflection, and its huge load did nothing
    d = Driver(build_bridge_fmu(make_spec(), tmp_path / "one", (1,)))
    for i in range(50):
        d.set_named({"contact[1].s": 10.0, "contact[1].Fz": -1e5})
        d.step(i * 1e-3, 1e-3)
    assert d.get("contact[1].uz")[0] == pytest.approx(u1, rel=1e-12)
    d.close()


def test_build_into_new_folder_and_contact_path_check(tmp_path):
    target = tmp_path / "a" / "b"
    path = build_bridge_fmu(make_spec(), target, (1,))
    assert path.parent == target and path.name == "VbiBridge.fmu"
    from vbi_common.errors import ScenarioError
    with pytest.raises(ScenarioError, match=r"contacts on path\(s\) \[2\], but the bridge has 1 path"):
        build_bridge_fmu(make_spec(), tmp_path, (1, 2))


BLOCKER = textwrap.dedent("""
    import sys, importlib.abc
    class Block(importlib.abc.MetaPathFinder):
        def find_spec(self, name, path, target=None):
            if name.split('.')[0] in ('bridge_fmu', 'orchestrator', 'vehicle_fmu'):
                raise ImportError('blocked: ' + name)
            return None
    sys.meta_path.insert(0, Block())
    import fmpy
    r = fmpy.simulate_fmu(sys.argv[1], stop_time=0.2, step_size=1e-3,
                          start_values={'contact[1].s': 12.5, 'contact[1].Fz': -1e5},
                          output=['monitor.mid.uz'])
    print(min(r['monitor.mid.uz']))
""")


def test_runs_without_vbi_cosim_importable(fmus, tmp_path):
    """The FMU carries its own code: it runs with our packages made unimportable."""
    res = subprocess.run([sys.executable, "-c", BLOCKER, str(fmus[10])], cwd=tmp_path,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert float(res.stdout.strip().splitlines()[-1]) < -1e-4
