"""Issue 14, item 5: the bridge input contact[k].a (s'') in both bridge backends.

The bridge predicts the contact at s + v h + a h^2/2 over the interval and adds s'' Phi' q
to contact[k].dduz. Both are checked through the FMU's own outputs only: the position
by setting s to the predicted value afterwards (no change), the dduz term by reading
Phi' q off duz (duz = Phi q' + v Phi' q, so duz(v = 1) - duz(v = 0) = Phi' q)."""

from __future__ import annotations

import pytest
from bridge_native_lib import SPAN, beam_spec

from bridge_fmu.build import build_bridge_fmu
from orchestrator.cosim.fmi.fmu_info import read_fmu_info


def _bridge(tmp_path, backend):
    from fmpy import extract
    from fmpy.fmi2 import FMU2Slave

    fmu = build_bridge_fmu(beam_spec(), tmp_path / f"bridge_{backend}.fmu", (1,), backend)
    info = read_fmu_info(fmu)
    vr = {n: v.value_reference for n, v in info.variables.items()}
    from fmpy import read_model_description

    desc = read_model_description(str(fmu))
    slave = FMU2Slave(guid=desc.guid, unzipDirectory=extract(str(fmu), unzipdir=str(tmp_path / backend)),
                      modelIdentifier=desc.coSimulation.modelIdentifier, instanceName="b")
    slave.instantiate()
    slave.setupExperiment(startTime=0.0)
    slave.enterInitializationMode()
    slave.exitInitializationMode()
    return slave, vr


@pytest.mark.parametrize("backend", ["native", "python"])
def test_the_bridge_uses_the_path_acceleration(tmp_path, backend):
    b, vr = _bridge(tmp_path, backend)
    c = lambda q: vr[f"contact[1].{q}"]  # noqa: E731
    h, s, v, a = 1e-2, 0.3 * SPAN, 20.0, -3.0
    b.setReal([c("s"), c("v"), c("a"), c("Fz"), c("dFz")], [s, v, a, -1e5, 0.0])
    for k in range(5):
        b.doStep(k * h, h)
        s_next = s + v * h + 0.5 * a * h * h
        v = v + a * h
        before = b.getReal([c("uz"), c("duz"), c("dduz")])
        b.setReal([c("s")], [s_next])
        assert b.getReal([c("uz"), c("duz")]) == pytest.approx(before[:2], rel=1e-13, abs=0.0)
        s = s_next
        b.setReal([c("v")], [v])
    # the dduz term: a * Phi' q, with Phi' q read off duz
    b.setReal([c("v"), c("a")], [0.0, 0.0])
    duz0, dduz0 = b.getReal([c("duz"), c("dduz")])
    b.setReal([c("v")], [1.0])
    phi_prime_q = b.getReal([c("duz")])[0] - duz0
    b.setReal([c("v"), c("a")], [0.0, a])
    (dduz_a,) = b.getReal([c("dduz")])
    assert abs(phi_prime_q) > 1e-8
    assert dduz_a - dduz0 == pytest.approx(a * phi_prime_q, rel=1e-9)
    b.terminate()
    b.freeInstance()


def test_a_declares_the_input_and_dduz_depends_on_it(tmp_path):
    info = read_fmu_info(build_bridge_fmu(beam_spec(), tmp_path / "b.fmu", (1,), "native"))
    a = info.variables["contact[1].a"]
    assert a.causality == "input" and a.start in ("0.0", "0")
    assert "contact[1].a" in info.variables["contact[1].dduz"].depends_on


VEHICLE = """name = "braking"
[bridge]
type = "beam"
spans = [20.0]
EI = 1e10
mass_per_length = 8000.0
elements_per_span = 10
modes = 5
[[bridge.monitor]]
name = "mid"
s = 10.0
[vehicle]
type = "sprung_mass"
speed = 10.0
start = 2.0
acceleration = -20.0
mass = 10000.0
stiffness = 1e6
[coupling]
step = 1e-2
# set down on the deck at t = 0 with a 10 ms step: the first-load transient keeps the energy
# residual above 0.1 until 0.3 s (0.029 at the end of the run; docs/coupling.md, "Never silent")
energy_warmup_time = 0.5
[run]
stop_time = 1.0
backend = "{backend}"
[outputs]
variables = ["contact[1].s", "contact[1].v", "contact[1].a", "bridge.contact[1].a", "monitor.mid.uz"]
"""


@pytest.mark.parametrize("backend", ["native", "python"])
def test_the_vehicle_outputs_its_path_acceleration_and_the_bridge_gets_it(tmp_path, backend):
    import numpy as np

    import orchestrator as vbi
    from orchestrator.scenarios.parse import load_scenario

    p = tmp_path / "v.toml"
    p.write_text(VEHICLE.format(backend=backend))
    r = vbi.run_scenario(load_scenario(p))
    a, t = r["contact[1].a"], r.time
    assert np.all(a[t < 0.5 - 1e-9] == -20.0) and np.all(a[t > 0.5 + 1e-9] == 0.0)  # at rest from 0.5 s
    assert r["bridge.contact[1].a"].tobytes() == a.tobytes()  # connected (settled at every point)
    assert r["contact[1].s"][-1] == pytest.approx(2.0 + 10.0 * 0.5 - 10.0 * 0.25)
