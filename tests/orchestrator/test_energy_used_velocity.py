"""A vehicle that declares ``contact[k].duz_used`` and ``contact[k].work_error`` (implicit contacts) has
its vehicle-side power taken with that velocity and the work the held mean leaves out added to its
work (the history of this case is held to its golden record: test_golden.py, implicit_contacts_1e9)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import orchestrator as vbi
from orchestrator.cosim.coupling.plan import GAUSS_SEIDEL, build_plan
from orchestrator.scenarios.parse import load_scenario

from .test_stiff_contacts import scenario


def test_the_vehicle_power_uses_duz_used(tmp_path):
    sc = load_scenario(scenario(tmp_path, "1e9", "1e-3", extra='contacts = "implicit"'))
    sc = dataclasses.replace(sc, run=dataclasses.replace(sc.run, stop_time=0.3))
    system = vbi.to_system(sc, tmp_path / "fmus")
    assembly = vbi.assemble(system)
    plan = build_plan(assembly, GAUSS_SEIDEL, np.zeros(len(assembly.connections), dtype=bool))
    # bit 0 duz_used, bit 1 work_error, both of the vehicle (instance 0)
    assert plan.energy_read.tolist() == [3] and plan.energy_reads[0].n == 2
    assert plan.energy_reads[0].index.tolist() == [0, 1]
    a = vbi.Orchestrator(system, dataclasses.replace(vbi.run_options(sc), plot=False)).run()
    col = "coupling.energy_residual"
    # the bridge holds the vehicle's force over the interval and duz_used is the bridge's own duz at t_{n+1}:
    # both sides' trapezoid power is the same product; what remains is the work_error the vehicle
    # integrated (the force's variation within each interval), small but not zero
    c = a.summary()["coupling"]["contacts"]["bridge.contact[1]"]
    assert 0.0 < a[col][-1] < 1e-4 and a.summary()["coupling"]["energy_residual_rel"] == pytest.approx(a[col][-1])
    assert c["work_bridge_J"] != c["work_vehicle_J"]
