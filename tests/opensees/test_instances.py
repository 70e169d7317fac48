"""One OpenSees domain per process: the FMU under fmpy, a second instance, reset, state, the builder."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import FMU2Slave

from bridge_fmu.build import build_bridge_fmu, fe_model
from bridge_fmu.spec.bridge import load_bridge_spec
from vbi_common.errors import ScenarioError

SS_BEAM = Path(__file__).resolve().parent / "models" / "ss_beam_25m.py"
DISCARD = 2


@pytest.fixture(scope="module")
def fmu(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("os_fmu")
    f = tmp / "b.toml"
    f.write_text(f'[bridge]\ntype = "opensees"\nmodel = "{SS_BEAM}"\nroute = "opensees"\ncontact_paths = [1]\n'
                 f'[[bridge.monitor]]\nname = "mid"\ns = 12.5\n', encoding="utf-8")
    spec = load_bridge_spec(f)
    path = build_bridge_fmu(spec, tmp, backend="python")
    md = read_model_description(str(path))
    return spec, md, extract(str(path)), {v.name: v.valueReference for v in md.modelVariables}


def start(fmu, name: str) -> FMU2Slave:
    _, md, unzipped, _ = fmu
    s = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName=name)
    s.instantiate(loggingOn=True)
    s.setupExperiment(startTime=0.0)
    s.enterInitializationMode()
    s.exitInitializationMode()
    return s


def steps(fmu, s: FMU2Slave, n: int = 200, h: float = 1e-3) -> float:
    vr = fmu[3]
    ins = [vr["contact[1].s"], vr["contact[1].v"], vr["contact[1].Fz"], vr["contact[1].dFz"]]
    for k in range(n):
        s.setReal(ins, [25.0 * k * h, 25.0, -1.0e5, 0.0])
        s.doStep(k * h, h)
    return s.getReal([vr["monitor.mid.uz"]])[0]


def test_capabilities_say_one_instance_and_no_state(fmu):
    cs = fmu[1].coSimulation
    assert cs.canBeInstantiatedOnlyOncePerProcess and not cs.canGetAndSetFMUstate and not cs.canSerializeFMUstate


def test_a_second_instance_is_refused_and_the_first_runs_on(fmu, capfd):
    a = start(fmu, "first")
    uz_a = steps(fmu, a, 100)
    assert uz_a < 0
    b = start(fmu, "second")
    with pytest.raises(FMICallException) as err:
        steps(fmu, b, 1)
    assert err.value.status == DISCARD
    out = capfd.readouterr()
    assert ("OpenSees keeps one model domain per process and it is in use by FMU instance 'first'; "
            "FMU instance 'second' cannot have it") in out.err + out.out
    # the builder, too, must not touch the domain while an instance has it
    with pytest.raises(ScenarioError) as err:
        fe_model(fmu[0])
    assert "in use by FMU instance 'first'" in str(err.value)
    # the first instance was not disturbed: it goes on from where it was
    vr = fmu[3]
    ins = [vr["contact[1].s"], vr["contact[1].v"], vr["contact[1].Fz"], vr["contact[1].dFz"]]
    a.setReal(ins, [2.5, 25.0, -1.0e5, 0.0])
    a.doStep(0.1, 1e-3)
    # no FMU state
    with pytest.raises(FMICallException):
        a.getFMUstate()
    out = capfd.readouterr()
    assert "canGetAndSetFMUstate = false" in out.err + out.out
    b.terminate()
    b.freeInstance()
    a.terminate()
    a.freeInstance()
    # once the first is gone, a new instance has the domain
    c = start(fmu, "third")
    assert steps(fmu, c, 100) == pytest.approx(uz_a, rel=1e-12)
    # and a reset instance (a sweep reuses instances) starts again from the model file
    c.reset()
    c.setupExperiment(startTime=0.0)
    c.enterInitializationMode()
    c.exitInitializationMode()
    assert steps(fmu, c, 100) == pytest.approx(uz_a, rel=1e-12)
    c.terminate()
    c.freeInstance()
    assert np.isfinite(uz_a)
