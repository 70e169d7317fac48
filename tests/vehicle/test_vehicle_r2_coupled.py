"""Acceptance: the sprung mass of REFERENCES.md R2 over the flexible beam, coupled
through the vehicle FMU and the bridge FMU by a Gauss-Seidel loop written here
(vehicle first, force slope interpolated for the bridge, deflections back to the
vehicle), against the table of R2 (peak midspan deflection within 0.5 %)."""

import hashlib
import importlib.util
import inspect
import json
from pathlib import Path

import numpy as np
import pytest
from vehicle_fmu_runner import FmuInstance

from vbi_common.errors import ProblemCollector
from vehicle_fmu.build import build_vehicle_fmu
from vehicle_fmu.spec.vehicle import load_vehicle

pytestmark = pytest.mark.integration

L, V0 = 25.0, 25.0
RAMP = {"type": "ramp", "start": L / 3, "end": L / 2, "height": 0.01}
#: case: (vehicle table extras, acceleration, R2 peak midspan uz in m, time of the peak in s)
CASES = {
    "smooth": ({}, 0.0, -0.41855e-3, 0.436),
    "ramp": ({"irregularity": RAMP}, 0.0, -0.46721e-3, 0.454),
    "ramp_damped": ({"irregularity": RAMP, "damping": 4e5}, 0.0, -0.46260e-3, 0.424),
    "ramp_damped_accelerating": ({"irregularity": RAMP, "damping": 4e5}, 10.0, -0.46912e-3, 0.414),
}


def r2_bridge(dest, n_contacts=1, modes=20):
    from bridge_fmu.build import build_bridge_fmu
    from bridge_fmu.spec.bridge import parse_bridge
    pc = ProblemCollector()
    spec = parse_bridge({"type": "beam", "spans": [L], "EI": 3.5e10 * 1.3901, "mass_per_length": 18358.0,
                         "elements_per_span": 40, "modes": modes, "damping_ratio": 0.0,
                         "monitor": [{"name": "mid", "s": L / 2}]}, pc)
    pc.raise_if_any()
    return build_bridge_fmu(spec, dest, contact_paths=(1,) * n_contacts)


@pytest.fixture(scope="module")
def bridge_fmu(tmp_path_factory):
    return r2_bridge(tmp_path_factory.mktemp("r2_bridge") / "bridge.fmu")


@pytest.fixture(scope="module")
def vehicle_fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("r2_vehicle")
    out = {}
    for name, (extra, _, _, _) in CASES.items():
        spec = load_vehicle(dict(type="sprung_mass", speed=V0, start=0.0, mass=5750.0, stiffness=1.595e6, **extra))
        out[name] = build_vehicle_fmu(spec, d / f"{name}.fmu")
    return out


def couple(vehicle_path, bridge_path, acceleration, h, n_contacts=1, t_end=None):
    """Gauss-Seidel: vehicle over [t, t+h] on the bridge's deflection polynomial at t,
    then the bridge with the force slope over the interval; returns t, midspan uz and
    the bridge's midspan acceleration. Runs until every contact has left the beam."""
    veh, bri = FmuInstance(vehicle_path, "vehicle"), FmuInstance(bridge_path, "bridge")
    for inst in (veh, bri):
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
    veh.set({"acceleration": acceleration})
    for inst in (veh, bri):
        inst.fmu.exitInitializationMode()
    ks = range(1, n_contacts + 1)

    def names(*what):
        return [f"contact[{k}].{w}" for k in ks for w in what]

    vout, bout = names("s", "v", "Fz"), names("uz", "duz", "dduz")
    state = veh.get(vout)
    bri.set(dict(zip(vout, state)) | dict.fromkeys(names("dFz"), 0.0))
    veh.set(dict(zip(bout, bri.get(bout))))
    state = veh.get(vout)
    times, mid = [0.0], [bri.get(["monitor.mid.uz", "monitor.mid.az"])]
    n = 0
    while state[3 * (n_contacts - 1)] < L if t_end is None else n * h < t_end - 1e-12:
        t = n * h
        veh.fmu.doStep(t, h)
        new = veh.get(vout)
        slopes = (new[2::3] - state[2::3]) / h
        bri.set(dict(zip(vout, state)) | dict(zip(names("dFz"), slopes)))
        bri.fmu.doStep(t, h)
        bri.set(dict(zip(vout, new)) | dict.fromkeys(names("dFz"), 0.0))
        veh.set(dict(zip(bout, bri.get(bout))))
        state = veh.get(vout)
        n += 1
        times.append(n * h)
        mid.append(bri.get(["monitor.mid.uz", "monitor.mid.az"]))
    veh.free()
    bri.free()
    mid = np.array(mid)
    return np.array(times), mid[:, 0], mid[:, 1]


@pytest.mark.parametrize("case", list(CASES))
def test_r2_peak_midspan_deflection(case, bridge_fmu, vehicle_fmus):
    _, accel, peak, t_peak = CASES[case]
    t, uz, _ = couple(vehicle_fmus[case], bridge_fmu, accel, 1e-3)
    i = int(np.argmin(uz))
    print(f"{case}: peak {uz[i] * 1e3:.5f} mm at {t[i]:.3f} s (R2 {peak * 1e3:.5f} mm at {t_peak} s), "
          f"error {(uz[i] - peak) / abs(peak) * 100:+.3f} %")
    assert uz[i] == pytest.approx(peak, rel=0.005)
    assert t[i] == pytest.approx(t_peak, abs=0.01)


def rigid_coach_on_beam_reference(speed, n_modes=20):
    """ICE 3 coach with its wheelsets riding on the simply supported beam, by hand:
    sine modes, the coach of REFERENCES.md R5 (6 DOF), rail load S1 + m_w (g + w''),
    w'' the total acceleration of the beam under the wheelset (its Q'' enters the
    modal mass matrix). Monolithic, solve_ivp rtol 1e-6, atol 1e-9 m (5e-7 of the peak;
    measured against rtol 1e-10, atol 1e-12: the peak moves by 9e-9 relative and no point of
    the history by more than 1e-7 of the peak, against the tests' 0.5 %; rtol 1e-8, atol
    1e-11 takes twice the right-hand sides, 39206 against 19328). The coach is
    written in scalar float arithmetic: numpy's per-call overhead on four-element arrays
    is most of what a right-hand side costs. Returns t, midspan w."""
    from scipy.integrate import solve_ivp
    from scipy.linalg.lapack import dposv
    EI, mu, g = 3.5e10 * 1.3901, 18358.0, 9.81
    mc, Ic, mb, Ib, mw = 47800.0, 1957888.0, 3500.0, 3500.0 * 2.5 ** 2 / 12, 1800.0
    k1, c1, k2, c2 = 2.4e6, 2.0e4, 0.7e6, 4.0e4
    l, b = 17.375 / 2, 2.5 / 2
    F2, offs = mc / 2 * g, (0.0, 2.5, 17.375, 19.875)
    F1 = (F2 + mb * g) / 2
    n = n_modes
    kap = np.arange(1, n + 1) * np.pi / L
    Mj, wj2 = mu * L / 2, (kap ** 2 * np.sqrt(EI / mu)) ** 2
    modal_mass = np.diag(np.full(n, Mj))

    def rhs(t, y):
        Q, Qd = y[:n], y[n:2 * n]
        zc, thc, zb1, thb1, zb2, thb2, vc, vthc, vb1, vthb1, vb2, vthb2 = y[2 * n:].tolist()
        s = [speed * t - o for o in offs]
        on = np.array([[1.0 if 0.0 <= x <= L else 0.0] for x in s])
        arg = np.multiply.outer(s, kap)
        phi, dphi = on * np.sin(arg), on * kap * np.cos(arg)       # ddphi = -kap^2 phi
        r, rd = phi @ Q, phi @ Qd + speed * (dphi @ Q)
        r_acc_rest = 2 * speed * (dphi @ Qd) - speed ** 2 * (phi @ (kap ** 2 * Q))   # w'' without the Q'' part
        S2f = F2 + k2 * (zb1 - (zc - l * thc)) + c2 * (vb1 - (vc - l * vthc))
        S2r = F2 + k2 * (zb2 - (zc + l * thc)) + c2 * (vb2 - (vc + l * vthc))
        pz = np.array([zb1 - b * thb1, zb1 + b * thb1, zb2 - b * thb2, zb2 + b * thb2])
        pv = np.array([vb1 - b * vthb1, vb1 + b * vthb1, vb2 - b * vthb2, vb2 + b * vthb2])
        S1 = F1 + k1 * (r - pz) + c1 * (rd - pv)
        # (M + m_w Phi^T Phi) Q'' = -Phi^T (S1 + m_w (g + rest)) - M w^2 Q, symmetric positive definite
        Qdd = dposv(modal_mass + mw * (phi.T @ phi), -phi.T @ (S1 + mw * (g + r_acc_rest)) - Mj * wj2 * Q)[1]
        s1 = S1.tolist()
        acc = [(S2f + S2r - mc * g) / mc, l * (S2r - S2f) / Ic,
               (s1[0] + s1[1] - S2f - mb * g) / mb, b * (s1[1] - s1[0]) / Ib,
               (s1[2] + s1[3] - S2r - mb * g) / mb, b * (s1[3] - s1[2]) / Ib]
        return np.concatenate([Qd, Qdd, y[2 * n + 6:], acc])

    t_end = (L + offs[-1]) / speed
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n_modes + 12), method="DOP853", rtol=1e-6, atol=1e-9,
                    max_step=1e-3, dense_output=True)
    t = np.linspace(0.0, t_end, 20001)
    return t, np.sin(kap * L / 2) @ sol.sol(t)[:n_modes]


COACH_SPEED, COACH_MODES = 40.0, 10
COACH_PEAK = Path(__file__).with_name("data") / "coach_on_beam_peak.json"
_RECORDER = Path(__file__).resolve().parents[2] / "scripts" / "record_vehicle_references.py"


def coach_inputs_digest() -> str:
    """SHA-256 of what the monolithic coach's peak is computed from: its code, L, the speed and modes,
    the recorder, the SciPy and NumPy versions."""
    import scipy

    data = repr((L, COACH_SPEED, COACH_MODES, scipy.__version__, np.__version__)).encode()
    return hashlib.sha256(b"\0".join([inspect.getsource(rigid_coach_on_beam_reference).encode(), data,
                                      _RECORDER.read_bytes()])).hexdigest()


def _recorder():
    spec = importlib.util.spec_from_file_location("record_vehicle_references", _RECORDER)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def stored_coach_peak(strict: bool = False) -> dict[str, float]:
    """The monolithic coach's peak (``w_min``, ``t_min``) stored by scripts/record_vehicle_references.py
    where its inputs' digest matches; else (a changed reference, another SciPy) solved again, or with
    ``strict`` a failure."""
    stored = json.loads(COACH_PEAK.read_text(encoding="utf-8"))
    if stored.pop("inputs_sha256") == coach_inputs_digest():
        return stored
    assert not strict, f"{COACH_PEAK.name} was computed from other inputs: python scripts/{_RECORDER.name}"
    return _recorder().coach_peak()


@pytest.fixture(scope="module")
def coach_reference():
    return stored_coach_peak()


@pytest.fixture(scope="module")
def coach_bridge(tmp_path_factory):
    """The beam with four contacts and 10 modes, for both coach tests."""
    return r2_bridge(tmp_path_factory.mktemp("r2_coach") / "bridge4.fmu", n_contacts=4, modes=COACH_MODES)


@pytest.mark.slow
def test_the_stored_coach_peak_is_the_monolithic_solution():
    """data/coach_on_beam_peak.json against the monolithic coach solved now (the default tests use it)."""
    now, stored = _recorder().coach_peak(), stored_coach_peak(strict=True)
    assert now["t_min"] == pytest.approx(stored["t_min"], abs=1e-3)     # samples 6e-5 s apart
    assert now["w_min"] == pytest.approx(stored["w_min"], rel=1e-9)


@pytest.mark.parametrize("contact,h", [("rigid", 5e-3), ("hertz", 5e-4)])
def test_coach_coupled(contact, h, coach_reference, coach_bridge, tmp_path):
    """The ICE 3 coach coupled through the two FMUs: with rigid wheel-rail contact at
    5 ms, with Hertz contact at 0.5 ms (explicit coupling of the ~200 Hz contact mode
    needs h well below 1/200 s); peak midspan deflection within 0.5 % of the monolithic
    rigid-contact solution written here (the Hertz compliance changes it by < 0.05 %)."""
    spec = load_vehicle(dict(type="rail_car", preset="ice3", contact=contact, speed=COACH_SPEED, start=0.0))
    vehicle = build_vehicle_fmu(spec, tmp_path / "coach.fmu")
    ref = coach_reference          # the monolithic solution's peak (test_the_stored_coach_peak_is_...)
    t, uz, az = couple(vehicle, coach_bridge, 0.0, h, n_contacts=4)
    print(f"{contact} coach at h = {h * 1e3:g} ms: peak {uz.min() * 1e3:.5f} mm (monolithic rigid "
          f"{ref['w_min'] * 1e3:.5f} mm), |az| max {np.abs(az).max():.3g} m/s2")
    assert uz.min() == pytest.approx(ref["w_min"], rel=0.005)
    assert t[np.argmin(uz)] == pytest.approx(ref["t_min"], abs=0.01)
    assert np.abs(az).max() < 5.0
