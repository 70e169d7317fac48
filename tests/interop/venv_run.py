"""Run the bridge and vehicle FMUs with nothing but fmpy and numpy (run inside a fresh venv).

    python venv_run.py BRIDGE.fmu VEHICLE.fmu RESULT.json

Writes a JSON object with
* ``isolated``: whether vbi-cosim's packages are importable (they must not be);
* ``moving_force``: the bridge's ``monitor.mid.uz`` history under a 100 kN force at
  25 m/s, step 1 ms (the loop of ``interop_fmus.fmpy_history``);
* ``vehicle_at_rest``: the vehicle's ``contact[1].Fz`` on rigid flat ground;
* ``coupled``: the midspan history of vehicle and bridge coupled by this file's loop.

This file imports neither vbi-cosim nor anything outside fmpy, numpy and the
standard library, on purpose: it is what a user without vbi-cosim would write.
"""

import importlib.util
import json
import shutil
import sys

from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

H = 1e-3


class Instance:
    def __init__(self, path, name):
        md = read_model_description(path)
        self.vr = {v.name: v.valueReference for v in md.modelVariables}
        self.dir = extract(path)
        self.fmu = FMU2Slave(guid=md.guid, unzipDirectory=self.dir,
                             modelIdentifier=md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def set(self, **values):
        self.fmu.setReal([self.vr[n] for n in values], list(values.values()))

    def get(self, *names):
        return self.fmu.getReal([self.vr[n] for n in names])

    def step(self, n):
        self.fmu.doStep(currentCommunicationPoint=n * H, communicationStepSize=H)

    def close(self):
        self.fmu.terminate()
        self.fmu.freeInstance()
        shutil.rmtree(self.dir, ignore_errors=True)


def named(**kw):
    """Keyword names cannot hold '[' and '.': map contact_1_s -> contact[1].s."""
    out = {}
    for k, v in kw.items():
        head, idx, port = k.split("_", 2)
        out[f"{head}[{idx}].{port}"] = v
    return out


def moving_force(bridge_path, n_steps=1200, speed=25.0, Fz=-1.0e5):
    b = Instance(bridge_path, "bridge")
    history = []
    for n in range(n_steps + 1):
        t = n * H
        b.set(**named(contact_1_s=speed * t, contact_1_v=speed, contact_1_Fz=Fz, contact_1_dFz=0.0))
        history.append(b.get("monitor.mid.uz")[0])
        if n < n_steps:
            b.step(n)
    b.close()
    return history


def vehicle_at_rest(vehicle_path, n_steps=200):
    v = Instance(vehicle_path, "vehicle")
    forces = []
    for n in range(n_steps + 1):
        v.set(**named(contact_1_uz=0.0, contact_1_duz=0.0, contact_1_dduz=0.0))
        forces.append(v.get("contact[1].Fz")[0])
        if n < n_steps:
            v.step(n)
    v.close()
    return forces


def coupled(bridge_path, vehicle_path, t_end=1.0):
    """Each step at t_n: vehicle s, v -> bridge; bridge uz, duz, dduz -> vehicle; vehicle Fz -> bridge; step both."""
    b, v = Instance(bridge_path, "bridge"), Instance(vehicle_path, "vehicle")
    history = []
    for n in range(int(round(t_end / H)) + 1):
        s, ds = v.get("contact[1].s", "contact[1].v")
        b.set(**named(contact_1_s=s, contact_1_v=ds))
        uz, duz, dduz = b.get("contact[1].uz", "contact[1].duz", "contact[1].dduz")
        v.set(**named(contact_1_uz=uz, contact_1_duz=duz, contact_1_dduz=dduz))
        (Fz,) = v.get("contact[1].Fz")
        b.set(**named(contact_1_Fz=Fz, contact_1_dFz=0.0))
        history.append(b.get("monitor.mid.uz")[0])
        b.step(n)
        v.step(n)
    b.close()
    v.close()
    return history


def main(bridge_path, vehicle_path, result_path):
    isolated = all(importlib.util.find_spec(p) is None
                   for p in ("orchestrator", "bridge_fmu", "vehicle_fmu", "vbi_common"))
    result = {"isolated": isolated, "python": sys.executable,
              "moving_force": moving_force(bridge_path), "vehicle_at_rest": vehicle_at_rest(vehicle_path),
              "coupled": coupled(bridge_path, vehicle_path)}
    with open(result_path, "w", encoding="utf-8") as f:
        json.dump(result, f)


if __name__ == "__main__":
    main(*sys.argv[1:4])
