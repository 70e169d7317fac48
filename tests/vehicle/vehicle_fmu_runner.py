"""Drive a built vehicle FMU through fmpy's low-level FMI 2.0 API (test helper)."""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave


class FmuInstance:
    """An instantiated FMU with name-based get/set."""

    def __init__(self, path, name="vehicle"):
        self.md = read_model_description(str(path))
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.dir = extract(str(path))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName=name)
        self.fmu.instantiate()
        self.initialized = False  # fmi2Terminate is allowed only after initialisation (FMI 2.0)

    def vr(self, names):
        return [self.vars[n].valueReference for n in names]

    def set(self, values: Mapping[str, float]):
        reals = {n: v for n, v in values.items() if self.vars[n].type == "Real"}
        ints = {n: v for n, v in values.items() if self.vars[n].type == "Integer"}
        if reals:
            self.fmu.setReal(self.vr(reals), list(reals.values()))
        if ints:
            self.fmu.setInteger(self.vr(ints), [int(v) for v in ints.values()])

    def get(self, names: Sequence[str]) -> np.ndarray:
        reals = [n for n in names if self.vars[n].type == "Real"]
        out = dict(zip(reals, self.fmu.getReal(self.vr(reals)))) if reals else {}
        bools = [n for n in names if self.vars[n].type == "Boolean"]
        if bools:
            out.update(zip(bools, [float(b) for b in self.fmu.getBoolean(self.vr(bools))]))
        return np.array([out[n] for n in names])

    def free(self):
        if self.initialized:
            self.fmu.terminate()
        self.fmu.freeInstance()


def run_fmu(path, h: float, t_end: float, outputs: Sequence[str], parameters: Mapping[str, float] | None = None,
            inputs: Callable[[float], Mapping[str, float]] | None = None) -> dict[str, np.ndarray]:
    """Run with exchange step ``h``; inputs(t) are set at every t_n before outputs are read.

    Returns a dict of arrays including ``time``.
    """
    inst = FmuInstance(path)
    f = inst.fmu
    f.setupExperiment(startTime=0.0)
    f.enterInitializationMode()
    if parameters:
        inst.set(parameters)
    if inputs:
        inst.set(inputs(0.0))
    f.exitInitializationMode()
    inst.initialized = True
    n = int(round(t_end / h))
    rows = []
    for i in range(n + 1):
        t = i * h
        if inputs:
            inst.set(inputs(t))
        rows.append(inst.get(outputs))
        if i < n:
            f.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    inst.free()
    data = np.array(rows)
    res = {name: data[:, j] for j, name in enumerate(outputs)}
    res["time"] = np.arange(n + 1) * h
    return res
