"""Acceptance: the sprung mass of REFERENCES.md R2 over the flexible beam, coupled
through the vehicle FMU and the bridge FMU by a Gauss-Seidel loop written here
(vehicle first, force slope interpolated for the bridge, deflections back to the
vehicle), against the table of R2 (peak midspan deflection within 0.5 %)."""

import numpy as np
import pytest

from orchestrator.errors import ProblemCollector
from vehicle_fmu.build import build_vehicle_fmu
from vehicle_fmu.spec import load_vehicle
from vehicle_fmu_runner import FmuInstance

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


@pytest.fixture(scope="module")
def bridge_fmu(tmp_path_factory):
    from bridge_fmu.build import build_bridge_fmu
    from bridge_fmu.spec import parse_bridge
    pc = ProblemCollector()
    spec = parse_bridge({"type": "beam", "spans": [L], "EI": 3.5e10 * 1.3901, "mass_per_length": 18358.0,
                         "elements_per_span": 40, "modes": 20, "damping_ratio": 0.0,
                         "monitor": [{"name": "mid", "s": L / 2}]}, pc)
    pc.raise_if_any()
    return build_bridge_fmu(spec, tmp_path_factory.mktemp("r2_bridge") / "bridge.fmu", contact_paths=(1,))


@pytest.fixture(scope="module")
def vehicle_fmus(tmp_path_factory):
    d = tmp_path_factory.mktemp("r2_vehicle")
    out = {}
    for name, (extra, _, _, _) in CASES.items():
        spec = load_vehicle(dict(type="sprung_mass", speed=V0, start=0.0, mass=5750.0, stiffness=1.595e6, **extra))
        out[name] = build_vehicle_fmu(spec, d / f"{name}.fmu")
    return out


def couple(vehicle_path, bridge_path, acceleration, h):
    """Gauss-Seidel: vehicle over [t, t+h] on the bridge's deflection polynomial at t,
    then the bridge with the force slope over the interval; returns t, midspan uz."""
    veh, bri = FmuInstance(vehicle_path, "vehicle"), FmuInstance(bridge_path, "bridge")
    for inst in (veh, bri):
        inst.fmu.setupExperiment(startTime=0.0)
        inst.fmu.enterInitializationMode()
    veh.set({"acceleration": acceleration})
    for inst in (veh, bri):
        inst.fmu.exitInitializationMode()
    vout = ["contact[1].s", "contact[1].v", "contact[1].Fz"]
    bout = ["contact[1].uz", "contact[1].duz", "contact[1].dduz"]
    s, v, Fz = veh.get(vout)
    bri.set({"contact[1].s": s, "contact[1].v": v, "contact[1].Fz": Fz, "contact[1].dFz": 0.0})
    veh.set(dict(zip(["contact[1].uz", "contact[1].duz", "contact[1].dduz"], bri.get(bout))))
    s, v, Fz = veh.get(vout)
    times, mid = [0.0], [bri.get(["monitor.mid.uz"])[0]]
    n = 0
    while s < L:
        t = n * h
        veh.fmu.doStep(t, h)
        s1, v1, Fz1 = veh.get(vout)
        bri.set({"contact[1].s": s, "contact[1].v": v, "contact[1].Fz": Fz, "contact[1].dFz": (Fz1 - Fz) / h})
        bri.fmu.doStep(t, h)
        bri.set({"contact[1].s": s1, "contact[1].v": v1, "contact[1].Fz": Fz1, "contact[1].dFz": 0.0})
        veh.set(dict(zip(["contact[1].uz", "contact[1].duz", "contact[1].dduz"], bri.get(bout))))
        s, v, Fz = veh.get(vout)
        n += 1
        times.append(n * h)
        mid.append(bri.get(["monitor.mid.uz"])[0])
    veh.free()
    bri.free()
    return np.array(times), np.array(mid)


@pytest.mark.parametrize("case", list(CASES))
def test_r2_peak_midspan_deflection(case, bridge_fmu, vehicle_fmus):
    _, accel, peak, t_peak = CASES[case]
    t, uz = couple(vehicle_fmus[case], bridge_fmu, accel, 1e-3)
    i = int(np.argmin(uz))
    print(f"{case}: peak {uz[i] * 1e3:.5f} mm at {t[i]:.3f} s (R2 {peak * 1e3:.5f} mm at {t_peak} s), "
          f"error {(uz[i] - peak) / abs(peak) * 100:+.3f} %")
    assert uz[i] == pytest.approx(peak, rel=0.005)
    assert t[i] == pytest.approx(t_peak, abs=0.01)
