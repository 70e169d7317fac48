"""Issue 14: the bridge's contact compliance outputs ``contact[k].C[l]`` (build option
``compliance=True``, bridge_fmu/routes/modal/compliance.py) in both backends.

C is checked against the FMU itself: from a saved state, one step of length H with the
end force of contact l perturbed (``dFz`` = dF / H: Fz ramped from its held start value)
changes the deflections after the step by ``C[:, l] dF`` (finite differences; the step is
linear in the forces, so they are exact up to rounding). Also: Python and native agree to
1e-12, contacts off the deck have zero rows and columns, several contacts on one path
and on the two paths of a torsion beam have the cross terms (against a beam without
torsion, where offset paths deflect alike), the long-interval limit is the beam's
static flexibility (closed form), a state round trip keeps C, a bridge built without
the option is unchanged, and the C code runs clean under valgrind."""

from __future__ import annotations

import dataclasses
import os
import shutil
import subprocess
import sys
import tempfile
import zipfile
from pathlib import Path

import numpy as np
import pytest
from bridge_native_lib import EI, SPAN, beam_spec, build_pair_from_npz, regimes_npz

from bridge_fmu.build import build_bridge_fmu, modal_model
from bridge_fmu.build_key import bridge_build_key
from bridge_fmu.ports import bridge_ports
from bridge_fmu.routes.modal.build import model_data
from bridge_fmu.routes.modal.compliance import (
    COMPLIANCE_STEP,
    compliance_name,
    compliance_ports,
    duz_end_name,
    start_compliance_name,
    start_velocity_compliance_name,
    uz_end_name,
    velocity_compliance_name,
)
from bridge_fmu.routes.modal.native_data import read_bridge_model
from bridge_fmu.routes.modal.native_fmu import build_native_bridge_fmu
from vbi_common.errors import ScenarioError
from vbi_common.packaging.pythonfmu_build import DefaultExperiment

ROOT = Path(__file__).resolve().parents[2]
H = 1e-3
DF = 1.0e5  # N: the step is linear in Fz, so a large perturbation costs no accuracy
BACKENDS = ("native", "python")
TORSION = {"GJ": 2.0e10, "polar_mass_moment": 5.0e4, "modes": 12, "damping_ratio": 0.02,
           "path": [{"offset": 1.5}, {"offset": -1.5}], "monitor": [{"name": "mid", "s": SPAN / 2, "path": 1}]}
#: name -> (beam overrides, contact paths)
CASES = {
    "one_path": ({"spans": [20.0, 25.0], "EI": [EI, 1.2 * EI], "damping_ratio": 0.05,
                  "monitor": [{"name": "m", "s": 10.0}]}, (1, 1, 1)),
    "torsion_two_paths": (TORSION, (1, 2, 1)),
    # longitudinal forces (held in the free step like Fz) and support reactions
    "horizontal": ({"axial": True, "EA": 2.5e11, "fixed_bearing": 1, "horizontal_forces": True, "contact_height": 1.1,
                    "reactions": True, "damping_ratio": 0.03}, (1, 1, 1)),
}


class Bridge:
    """An fmpy FMU2Slave with compliance_step = H set in initialization mode."""

    def __init__(self, fmu: Path, step: float = H):
        from fmpy import extract, read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.n = sum(1 for n in self.vr if n.endswith(".Fz"))
        self.dir = extract(str(fmu), unzipdir=tempfile.mkdtemp(prefix="compliance_"))
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=self.dir,
                             modelIdentifier=self.md.coSimulation.modelIdentifier, instanceName="bridge")
        self.fmu.instantiate()
        self.fmu.setupExperiment(startTime=0.0)
        self.fmu.enterInitializationMode()
        if step is not None:
            self.set({COMPLIANCE_STEP: step})
        self.fmu.exitInitializationMode()

    def set(self, values: dict) -> None:
        self.fmu.setReal([self.vr[k] for k in values], [float(v) for v in values.values()])

    def get(self, names) -> np.ndarray:
        return np.array(self.fmu.getReal([self.vr[n] for n in names]))

    def C(self) -> np.ndarray:
        n = self.n
        return self.get([compliance_name(k, l) for k in range(1, n + 1) for l in range(1, n + 1)]).reshape(n, n)

    def uz(self) -> np.ndarray:
        return self.get([f"contact[{k}].uz" for k in range(1, self.n + 1)])

    def close(self) -> None:
        try:
            self.fmu.terminate()
        finally:
            self.fmu.freeInstance()
            shutil.rmtree(self.dir, ignore_errors=True)


def inputs(n: int, t: float, horizontal: bool = False) -> dict:
    """Contacts moving at 20 m/s (contact 2 accelerating at 3 m/s^2), forces varying in time;
    the last contact starts just before the deck (on it at s + v H). ``horizontal``: also
    longitudinal forces Fx, dFx."""
    d = {}
    for k in range(1, n + 1):
        s0 = 3.0 - 1.5 * k if k < n else -0.01
        d[f"contact[{k}].s"] = s0 + 20.0 * t + (1.5 * t * t if k == 2 else 0.0)
        d[f"contact[{k}].v"] = 20.0 + (3.0 * t if k == 2 else 0.0)
        d[f"contact[{k}].a"] = 3.0 if k == 2 else 0.0
        d[f"contact[{k}].Fz"] = -6.0e4 * k * (1.0 + 0.3 * np.sin(9.0 * t + k))
        d[f"contact[{k}].dFz"] = -6.0e4 * k * 0.3 * 9.0 * np.cos(9.0 * t + k)
        if horizontal:
            d[f"contact[{k}].Fx"] = 1.5e4 * k * np.cos(7.0 * t + k)
            d[f"contact[{k}].dFx"] = -1.5e4 * k * 7.0 * np.sin(7.0 * t + k)
    return d


def held_forces(b: Bridge) -> dict:
    """The forces the FMU's modes follow now (f_eval, fx_eval): the inputs before the first
    step, after a step its end forces F + dF H (tracked by :func:`run`)."""
    return dict(b.held)


def step_from_held(b: Bridge, dF: np.ndarray, dF0: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """uz, duz after one step of length H from the state as it is (restored after): Fz ramped
    from the forces the modes follow + dF0 to those + dF (Fx held), read once the master has
    set the speeds at t + H, v + a H."""
    state = b.fmu.getFMUstate()
    n = b.n
    d = held_forces(b)
    for k in range(1, n + 1):
        d[f"contact[{k}].Fz"] = d[f"contact[{k}].Fz"] + dF0[k - 1]
        d[f"contact[{k}].dFz"] = (dF[k - 1] - dF0[k - 1]) / H
    d.update({f"contact[{k}].dFx": 0.0 for k in range(1, n + 1) if f"contact[{k}].dFx" in b.vr})
    b.set(d)
    v = b.get([f"contact[{k}].v" for k in range(1, n + 1)])
    a = b.get([f"contact[{k}].a" for k in range(1, n + 1)])
    b.fmu.doStep(currentCommunicationPoint=b.t, communicationStepSize=H)
    b.set({f"contact[{k}].v": v[k - 1] + a[k - 1] * H for k in range(1, n + 1)})
    uz, duz = b.uz(), b.get([f"contact[{k}].duz" for k in range(1, n + 1)])
    b.fmu.setFMUstate(state)
    b.fmu.freeFMUstate(state)
    return uz, duz


def end_outputs(b: Bridge) -> tuple[np.ndarray, ...]:
    """uz_end, duz_end, Cv, C0, Cv0."""
    n = b.n
    pairs = [(k, l) for k in range(1, n + 1) for l in range(1, n + 1)]  # noqa: E741
    return (b.get([uz_end_name(k) for k in range(1, n + 1)]), b.get([duz_end_name(k) for k in range(1, n + 1)]),
            *(b.get([f(k, l) for k, l in pairs]).reshape(n, n)
              for f in (velocity_compliance_name, start_compliance_name, start_velocity_compliance_name)))


def check_end_outputs(b: Bridge, exact: bool = False) -> tuple[float, float]:
    """uz_end + C0 dF0 + C dF and duz_end + Cv0 dF0 + Cv dF against the FMU's own step from the
    held forces + dF0 to those + dF: dF = dF0 = 0, each unit column of the end and of the start
    force, a held change (dF0 = dF) and random start and end changes of all contacts at once;
    returns the largest errors relative to max |uz|, max |duz| of the perturbed steps. ``exact``:
    the step with dF = 0 must read back uz_end, duz_end bit for bit (the native runtime's
    expressions are the step's own)."""
    n = b.n
    uz_end, duz_end, Cv, C0, Cv0 = end_outputs(b)
    C = b.C()
    rng = np.random.default_rng(n)
    zero, unit = np.zeros(n), DF * np.eye(n)
    held = DF * rng.uniform(-1.0, 1.0, n)
    cases = [(zero, zero)] + [(unit[l], zero) for l in range(n)] + [(zero, unit[l]) for l in range(n)] + \
        [(held, held), (DF * rng.uniform(-1.0, 1.0, n), DF * rng.uniform(-1.0, 1.0, n))]
    worst_u = worst_d = 0.0
    for i, (dF, dF0) in enumerate(cases):
        uz, duz = step_from_held(b, dF, dF0)
        if exact and i == 0:
            assert uz.tobytes() == uz_end.tobytes() and duz.tobytes() == duz_end.tobytes()
        eu = np.abs(uz - (uz_end + C0 @ dF0 + C @ dF)).max() / max(np.abs(uz).max(), 1e-300)
        ed = np.abs(duz - (duz_end + Cv0 @ dF0 + Cv @ dF)).max() / max(np.abs(duz).max(), 1e-300)
        worst_u, worst_d = max(worst_u, eu), max(worst_d, ed)
    return worst_u, worst_d


def finite_difference(b: Bridge) -> np.ndarray:
    """d uz(t + H) / d Fz_l(t + H), column by column, from the state as it is (restored after)."""
    state = b.fmu.getFMUstate()
    n = b.n
    dfz = b.get([f"contact[{k}].dFz" for k in range(1, n + 1)])
    b.fmu.doStep(currentCommunicationPoint=b.t, communicationStepSize=H)
    u0 = b.uz()
    cols = []
    for l in range(1, n + 1):  # noqa: E741
        b.fmu.setFMUstate(state)
        b.set({f"contact[{l}].dFz": dfz[l - 1] + DF / H})
        b.fmu.doStep(currentCommunicationPoint=b.t, communicationStepSize=H)
        cols.append((b.uz() - u0) / DF)
    b.fmu.setFMUstate(state)
    b.fmu.freeFMUstate(state)
    return np.array(cols).T


def with_step(ports, step):
    """The port table with compliance_step's start value set to ``step``."""
    return [dataclasses.replace(p, start=step) if p.name == COMPLIANCE_STEP else p for p in ports]


@pytest.fixture(scope="module")
def regimes(tmp_path_factory):
    """Native and Python FMUs of a beam whose modes span every branch of the exact step (a
    rigid mode, w h from 0 to 400, zeta 0 .. 50), contacts on two paths, compliance_step H."""
    npz, ports = regimes_npz(3)
    nat, py = build_pair_from_npz(npz, with_step(ports + compliance_ports((1, 2, 1)), H),
                                  tmp_path_factory.mktemp("regimes"))
    return {"native": nat, "python": py}


@pytest.fixture(scope="module")
def fmus(tmp_path_factory):
    out = {}
    for name, (overrides, cp) in CASES.items():
        spec = beam_spec(**overrides)
        dest = tmp_path_factory.mktemp(name)
        out[name] = {be: build_bridge_fmu(spec, dest / be, cp, be, compliance=True) for be in BACKENDS}
        out[name]["plain"] = build_bridge_fmu(spec, dest / "plain", cp, "native")
        out[name]["plain_python"] = build_bridge_fmu(spec, dest / "plain_python", cp, "python")
    return out


def run(b: Bridge, steps: int, t0: float = 0.0):
    """``steps`` steps of the input history, then the inputs of the next interval set (the
    master's order); yields after the inputs at each communication point."""
    b.t = t0
    forces = [f"contact[{k}].{q}" for k in range(1, b.n + 1) for q in ("Fz", "Fx") if f"contact[{k}].{q}" in b.vr]
    for i in range(steps + 1):
        b.set(inputs(b.n, b.t, "contact[1].Fx" in b.vr))
        if getattr(b, "held", None) is None:   # before the first step the modes follow the inputs
            b.held = dict(zip(forces, b.get(forces)))
        yield i
        if i < steps:
            F = b.get(forces)
            dF = b.get([f.replace(".F", ".dF") for f in forces])
            b.fmu.doStep(currentCommunicationPoint=b.t, communicationStepSize=H)
            b.held = dict(zip(forces, F + dF * H))   # the step's end forces, as the FMU computes them
            b.t += H


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", sorted(CASES))
def test_C_is_the_derivative_of_the_step(fmus, case, backend):
    b = Bridge(fmus[case][backend])
    try:
        checked = 0
        for i in run(b, 120):
            if i % 40:
                continue
            C = b.C()
            fd = finite_difference(b)
            scale = np.abs(C).max()
            assert scale > 0.0
            assert np.abs(fd - C).max() <= 1e-6 * scale, (i, fd, C)
            assert np.array_equal(C, C.T)
            assert np.linalg.eigvalsh(C).min() >= -1e-12 * scale  # positive semi-definite
            checked += 1
        assert checked == 4  # including the state after initialization (i = 0)
    finally:
        b.close()


@pytest.mark.parametrize("backend", BACKENDS)
@pytest.mark.parametrize("case", sorted(CASES))
def test_end_values_are_the_free_step_and_Cv_C0_Cv0_its_derivatives(fmus, case, backend):
    """uz_end + C0 dF0 + C dF and duz_end + Cv0 dF0 + Cv dF are the FMU's own uz, duz after a
    step of H from the forces its modes follow + dF0 to those + dF (the speed set to v + a H):
    at the start (the forces set), and after steps (the steps' end forces), with one contact
    accelerating and one entering the deck."""
    b = Bridge(fmus[case][backend])
    try:
        worst = []
        for i in run(b, 120):
            if i % 40 == 0:
                worst.append(check_end_outputs(b, exact=backend == "native"))
        eu, ed = np.max(worst, axis=0)
        print(f"{case} {backend}: uz_end + C0 dF0 + C dF {eu:.2g}, duz_end + Cv0 dF0 + Cv dF {ed:.2g} of the "
              f"step's max |uz|, |duz|")
        assert eu <= 1e-10 and ed <= 1e-10
    finally:
        b.close()


@pytest.mark.parametrize("backend", BACKENDS)
def test_C_is_the_derivative_of_the_step_in_every_regime_of_the_modal_step(regimes, backend):
    b = Bridge(regimes[backend], step=None)  # the start value H
    try:
        for i in run(b, 80):
            if i % 40 == 0:
                C, fd = b.C(), finite_difference(b)
                assert np.abs(fd - C).max() <= 1e-6 * np.abs(C).max(), (i, fd, C)
                assert max(check_end_outputs(b)) <= 1e-10
    finally:
        b.close()


@pytest.mark.parametrize("mode, seed, calls", [("chaos", 21, 6000), ("valid", 22, 1500)])
def test_fuzz_a_compliance_fmu(regimes, tmp_path, mode, seed, calls):
    """tests/native/bridge_native_fuzz.py on the native compliance FMU: no crash, every error
    with a message, OK values finite (C among the outputs)."""
    with zipfile.ZipFile(regimes["native"]) as z:
        z.extractall(tmp_path / "unzipped")
    proc = subprocess.run([sys.executable, str(ROOT / "tests/native/bridge_native_fuzz.py"), str(tmp_path / "unzipped"),
                           str(seed), str(calls), mode], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, f"exit {proc.returncode}:\n{proc.stderr[-3000:]}"


@pytest.mark.parametrize("case", sorted(CASES))
def test_python_and_native_agree_and_the_option_changes_no_other_output(fmus, case):
    f = fmus[case]
    nat, py = Bridge(f["native"]), Bridge(f["python"])
    plain, plain_py = Bridge(f["plain"], None), Bridge(f["plain_python"], None)
    others = [v.name for v in plain.md.modelVariables if v.causality == "output"]
    worst, identical = 0.0, True
    worst_end = np.zeros(5)   # uz_end, duz_end, Cv, C0, Cv0: relative to their max
    same_cv = True
    try:
        for _ in zip(run(nat, 200), run(py, 200), run(plain, 200), run(plain_py, 200)):
            Cn, Cp = nat.C(), py.C()
            worst = max(worst, np.abs(Cn - Cp).max() / np.abs(Cn).max())
            identical = identical and Cn.tobytes() == Cp.tobytes()
            for i, (x, y) in enumerate(zip(end_outputs(nat), end_outputs(py))):
                worst_end[i] = max(worst_end[i], np.abs(x - y).max() / np.abs(x).max())
            same_cv = same_cv and all(x.tobytes() == y.tobytes()
                                      for x, y in zip(end_outputs(nat)[2:], end_outputs(py)[2:]))
            assert nat.get(others).tobytes() == plain.get(others).tobytes()
            assert py.get(others).tobytes() == plain_py.get(others).tobytes()
    finally:
        for b in (nat, py, plain, plain_py):
            b.close()
    assert worst <= 1e-12 and worst_end.max() <= 1e-12
    print(f"{case}: python vs native, largest difference of max |.|: C {worst:.3g} (bit-identical: {identical}), "
          f"uz_end {worst_end[0]:.3g}, duz_end {worst_end[1]:.3g}, Cv {worst_end[2]:.3g}, C0 {worst_end[3]:.3g}, "
          f"Cv0 {worst_end[4]:.3g} (Cv, C0, Cv0 bit-identical: {same_cv})")


@pytest.mark.parametrize("backend", BACKENDS)
def test_contacts_off_the_deck_have_zero_rows_and_columns(fmus, backend):
    b = Bridge(fmus["one_path"][backend])
    try:
        length = 45.0
        b.t = 0.0
        d = inputs(3, 0.0)
        # contact 1 on the deck, 2 ahead of the bridge's end, 3 before its start (but
        # reaching it within H: it is on at s + v H)
        d.update({"contact[1].s": 10.0, "contact[2].s": length + 0.5, "contact[3].s": -20.0 * H / 2})
        b.set(d)
        C = b.C()
        assert C[0, 0] > 0.0 and C[2, 2] > 0.0 and C[0, 2] != 0.0
        assert np.all(C[1] == 0.0) and np.all(C[:, 1] == 0.0)
        assert np.array_equal(finite_difference(b)[:, 1], np.zeros(3))
        uz_end, duz_end, Cv, C0, Cv0 = end_outputs(b)
        assert uz_end[0] < 0.0 and uz_end[2] < 0.0 and Cv[0, 0] != 0.0 and Cv[2, 0] != 0.0
        assert uz_end[1] == 0.0 and duz_end[1] == 0.0 and np.all(Cv[1] == 0.0) and np.all(Cv[:, 1] == 0.0)
        # C0, Cv0: contact 3 is off the deck at s (it loads nothing at the ramp's start), on at s + v H
        assert C0[0, 0] > 0.0 and C0[2, 0] != 0.0 and Cv0[0, 0] != 0.0
        assert np.all(C0[1] == 0.0) and np.all(C0[:, 1] == 0.0) and np.all(C0[:, 2] == 0.0)
        assert np.all(Cv0[1] == 0.0) and np.all(Cv0[:, 1] == 0.0) and np.all(Cv0[:, 2] == 0.0)
        b.set({"contact[3].s": -20.0 * H * 2})          # still off the deck after H
        assert np.all(b.C()[2] == 0.0) and np.all(b.C()[:, 2] == 0.0)
        uz_end, duz_end, Cv, C0, Cv0 = end_outputs(b)
        assert uz_end[2] == 0.0 and duz_end[2] == 0.0 and np.all(Cv[2] == 0.0) and np.all(Cv[:, 2] == 0.0)
        assert np.all(C0[2] == 0.0) and np.all(Cv0[2] == 0.0)
    finally:
        b.close()


@pytest.mark.parametrize("backend", BACKENDS)
def test_torsion_couples_the_two_paths(tmp_path, backend):
    """Left and right contact at the same s: without torsion the offset paths deflect alike
    (C_12 = C_11 = C_22); with torsion the twist adds to C_11, C_22 and subtracts from C_12."""
    flat = {k: v for k, v in TORSION.items() if k not in ("GJ", "polar_mass_moment")}
    out = {}
    for name, overrides in (("flat", flat), ("torsion", TORSION)):
        b = Bridge(build_bridge_fmu(beam_spec(**overrides), tmp_path / name, (1, 2), backend, compliance=True))
        try:
            b.set({"contact[1].s": 11.0, "contact[2].s": 11.0, "contact[1].v": 20.0, "contact[2].v": 20.0})
            out[name] = b.C()
        finally:
            b.close()
    f, t = out["flat"], out["torsion"]
    assert f[0, 1] == pytest.approx(f[0, 0], rel=1e-12) and f[1, 1] == pytest.approx(f[0, 0], rel=1e-12)
    # over 1 ms the response is inertial: the polar inertia makes the left-right term small or
    # negative (a push on one side lifts the other)
    assert abs(t[0, 1]) < 0.5 * t[0, 0] and t[1, 1] == pytest.approx(t[0, 0], rel=1e-9)


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_long_interval_gives_the_static_flexibility_of_the_beam(tmp_path, backend):
    """For H -> infinity the ramp's end response is static: c1q -> 1/w^2, C -> Phi W^-2 Phi^T,
    the flexibility of a simply supported beam (closed form, Euler-Bernoulli) up to the
    truncation of 10 modes."""
    spec = beam_spec(damping_ratio=0.05)
    b = Bridge(build_bridge_fmu(spec, tmp_path / "b", (1, 1), backend, compliance=True), step=1.0e3)
    try:
        a, x = 0.4 * SPAN, 0.7 * SPAN
        b.set({"contact[1].s": a, "contact[2].s": x})
        C = b.C()
    finally:
        b.close()
    L = SPAN

    def flex(xa, xb):  # deflection at xb per unit load at xa (both 0 .. L)
        lo, hi = min(xa, xb), max(xa, xb)
        bb = L - hi
        return bb * lo * (L * L - bb * bb - lo * lo) / (6.0 * EI * L)

    ref = np.array([[flex(a, a), flex(a, x)], [flex(x, a), flex(x, x)]])
    assert np.abs(C - ref).max() <= 2e-3 * np.abs(ref).max()


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_short_interval_gives_the_response_of_the_modal_masses(tmp_path, backend):
    """For w H << 1 every mode is a unit mass under the force ramp p0 -> p1:
    q(H) = p0 H^2/3 + p1 H^2/6 and q'(H) = (p0 + p1) H/2, so (closed form, the shapes from the
    modal model) C = Phi(s') Phi(s')^T H^2/6, C0 = Phi(s') Phi(s)^T H^2/3, and the rates
    Cv = Phi(s') Phi(s')^T H/2 + v Phi'(s') Phi(s')^T H^2/6, Cv0 = Phi(s') Phi(s)^T H/2 + v Phi'(s') Phi(s)^T H^2/3,
    up to O((w H)^2, zeta w H) of the highest of 10 modes (w H = 0.03 at H = 10 us)."""
    from bridge_fmu.kernels.modal import evaluate_shapes

    h, v = 1e-5, 20.0
    spec = beam_spec(damping_ratio=0.001)
    b = Bridge(build_bridge_fmu(spec, tmp_path / "b", (1, 1), backend, compliance=True), step=h)
    s = np.array([0.4 * SPAN, 0.7 * SPAN])
    try:
        b.set({"contact[1].s": s[0], "contact[2].s": s[1], "contact[1].v": v, "contact[2].v": v})
        C = b.C()
        _, _, Cv, C0, Cv0 = end_outputs(b)
    finally:
        b.close()
    model = modal_model(spec)
    assert model.omega.max() * h < 0.05
    f0 = evaluate_shapes(model.paths[0], s)[0]
    f1, d1, _ = evaluate_shapes(model.paths[0], s + v * h)
    refs = {"C": (C, f1 @ f1.T * h * h / 6), "C0": (C0, f1 @ f0.T * h * h / 3),
            "Cv": (Cv, f1 @ f1.T * h / 2 + v * (d1 @ f1.T) * h * h / 6),
            "Cv0": (Cv0, f1 @ f0.T * h / 2 + v * (d1 @ f0.T) * h * h / 3)}
    for name, (got, ref) in refs.items():
        assert np.abs(got - ref).max() <= 2e-4 * np.abs(ref).max(), (name, got, ref)   # measured <= 4.4e-5


@pytest.mark.parametrize("backend", BACKENDS)
def test_a_state_round_trip_keeps_C(fmus, backend):
    b = Bridge(fmus["torsion_two_paths"][backend])
    try:
        runner = run(b, 60)
        for i in runner:
            if i == 30:
                break
        def everything():
            return np.concatenate([b.C().ravel(), *(x.ravel() for x in end_outputs(b))])

        C0 = everything()
        state = b.fmu.getFMUstate()
        blob = b.fmu.serializeFMUstate(state)
        for _ in range(5):
            b.fmu.doStep(currentCommunicationPoint=b.t, communicationStepSize=H)
            b.t += H
            b.set(inputs(b.n, b.t))
        assert not np.array_equal(everything(), C0)
        b.fmu.setFMUstate(state)
        assert everything().tobytes() == C0.tobytes()    # the held forces f_eval are state
        b.fmu.setFMUstate(b.fmu.deSerializeFMUstate(blob))
        assert everything().tobytes() == C0.tobytes()
        b.fmu.freeFMUstate(state)
    finally:
        b.close()


@pytest.mark.parametrize("backend", BACKENDS)
def test_no_compliance_step_no_compliance_and_a_negative_one_is_refused(fmus, backend):
    from fmpy.fmi1 import FMICallException

    b = Bridge(fmus["one_path"][backend], step=None)
    try:
        b.set(inputs(3, 0.0))
        assert np.all(b.C() == 0.0) and all(np.all(x == 0.0) for x in end_outputs(b))
        b.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=H)
        assert np.all(b.C() == 0.0) and np.any(b.uz() != 0.0)
        assert all(np.all(x == 0.0) for x in end_outputs(b))
    finally:
        b.close()
    with pytest.raises(FMICallException):
        Bridge(fmus["one_path"][backend], step=-1e-3)


def test_ports_layout_and_build_key(fmus):
    spec = beam_spec()
    cp = (1, 1)
    extra = compliance_ports(cp)
    assert [p.name for p in extra] == [COMPLIANCE_STEP, "contact[1].C[1]", "contact[1].C[2]", "contact[2].C[1]",
                                       "contact[2].C[2]", "contact[1].uz_end", "contact[2].uz_end",
                                       "contact[1].duz_end", "contact[2].duz_end", "contact[1].Cv[1]",
                                       "contact[1].Cv[2]", "contact[2].Cv[1]", "contact[2].Cv[2]",
                                       "contact[1].C0[1]", "contact[1].C0[2]", "contact[2].C0[1]",
                                       "contact[2].C0[2]", "contact[1].Cv0[1]", "contact[1].Cv0[2]",
                                       "contact[2].Cv0[1]", "contact[2].Cv0[2]"]
    assert [uz_end_name(2), duz_end_name(1), velocity_compliance_name(2, 1), start_compliance_name(1, 2),
            start_velocity_compliance_name(2, 2)] == \
        ["contact[2].uz_end", "contact[1].duz_end", "contact[2].Cv[1]", "contact[1].C0[2]", "contact[2].Cv0[2]"]
    assert extra[0].causality == "parameter" and extra[0].variability == "fixed" and extra[0].start == 0.0
    assert all(p.unit == "m/N" and p.causality == "output" for p in extra[1:5])
    assert [p.unit for p in extra[5:]] == ["m"] * 2 + ["m/s"] * 2 + ["m/(N.s)"] * 4 + ["m/N"] * 4 + ["m/(N.s)"] * 4
    assert all(p.causality == "output" for p in extra[5:])
    both = ("contact[1].s", "contact[1].v", "contact[1].a", "contact[2].s", "contact[2].v", "contact[2].a")
    assert extra[3].depends_on == both and extra[11].depends_on == both
    assert extra[9].depends_on == ("contact[1].s", "contact[1].v", "contact[1].a")
    assert extra[5].depends_on == both and extra[5].initial_depends_on == both + ("contact[1].Fz", "contact[2].Fz")
    assert extra[14].depends_on == ("contact[1].s", "contact[1].v", "contact[1].a", "contact[2].s")   # C0[1][2]
    assert extra[20].depends_on == ("contact[2].s", "contact[2].v", "contact[2].a")                   # Cv0[2][2]
    from fmpy import read_model_description
    md_on = read_model_description(str(fmus["one_path"]["native"]))
    md_off = read_model_description(str(fmus["one_path"]["plain"]))
    on = [(v.name, v.valueReference, v.causality) for v in md_on.modelVariables]
    off = [(v.name, v.valueReference, v.causality) for v in md_off.modelVariables]
    assert on[:len(off)] == off and len(on) == len(off) + 1 + 9 + 6 + 3 * 9   # appended after every other port
    vr0 = md_on.modelVariables[len(off)].valueReference      # compliance_step
    vr = {v.name: v.valueReference for v in md_on.modelVariables}
    assert vr["contact[2].uz_end"] == vr0 + 1 + 9 + 1 and vr["contact[1].duz_end"] == vr0 + 1 + 9 + 3
    assert vr["contact[2].Cv[3]"] == vr0 + 1 + 9 + 6 + 3 + 2
    assert vr["contact[2].C0[3]"] == vr0 + 1 + 9 + 6 + 9 + 5 and vr["contact[3].Cv0[1]"] == vr0 + 1 + 9 + 6 + 18 + 6
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md_on.outputs}
    assert deps["contact[2].Cv[3]"] == {f"contact[{k}].{q}" for k in (2, 3) for q in ("s", "v", "a")}
    assert deps["contact[1].uz_end"] == {f"contact[{k}].{q}" for k in (1, 2, 3) for q in ("s", "v", "a")}
    assert deps["contact[3].C0[1]"] == {"contact[3].s", "contact[3].v", "contact[3].a", "contact[1].s"}
    with zipfile.ZipFile(fmus["one_path"]["plain"]) as z:
        m = read_bridge_model(z.read("resources/bridge_model.bin"))
        assert not m["compliance"] and not m["compliance_end"]
    with zipfile.ZipFile(fmus["one_path"]["native"]) as z:
        m = read_bridge_model(z.read("resources/bridge_model.bin"))
        assert m["compliance"] and m["compliance_end"]
    roles = {name: (int(r), int(i)) for name, (r, i, _) in zip(m["names"], m["variables"])}
    assert roles["contact[3].uz_end"] == (19, 2) and roles["contact[1].duz_end"] == (20, 0)
    assert roles["contact[2].Cv[3]"] == (21, 5) and roles["contact[2].C[3]"] == (16, 5)
    assert roles["contact[3].C0[1]"] == (22, 6) and roles["contact[1].Cv0[2]"] == (23, 1)
    assert bridge_build_key(spec, cp, "native") != bridge_build_key(spec, cp, "native", compliance=True)
    assert bridge_build_key(spec, cp, "python", compliance=False) == bridge_build_key(spec, cp, "python")


def test_a_table_with_C_only_runs_as_before_and_bit_5_needs_bit_3(regimes, tmp_path, capfd):
    """A port table with compliance_step and C but none of the end ports (the layout of model
    flag bit 3 alone) builds and runs on both backends with the C of the full option bit for bit;
    a model file that claims the end outputs (bit 5) without bit 3 is refused at fmi2Instantiate."""
    import struct

    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave

    from bridge_fmu.routes.modal.native_data import FLAG_COMPLIANCE, FLAG_COMPLIANCE_END, HEADER, checksum
    npz, ports = regimes_npz(3)
    c_only = [p for p in compliance_ports((1, 2, 1)) if ".C[" in p.name or p.name == COMPLIANCE_STEP]
    nat, py = build_pair_from_npz(npz, with_step(ports + c_only, H), tmp_path / "c_only")
    with zipfile.ZipFile(nat) as z:
        blob = bytearray(z.read("resources/bridge_model.bin"))
    m = read_bridge_model(bytes(blob))
    assert m["compliance"] and not m["compliance_end"]
    old, new, full = Bridge(nat, step=None), Bridge(py, step=None), Bridge(regimes["native"], step=None)
    try:
        assert "contact[1].uz_end" not in old.vr and "contact[1].uz_end" not in new.vr
        for _ in zip(run(old, 30), run(new, 30), run(full, 30)):
            assert old.C().tobytes() == full.C().tobytes() == new.C().tobytes()
    finally:
        for b in (old, new, full):
            b.close()
    with zipfile.ZipFile(regimes["native"]) as z:
        blob = bytearray(z.read("resources/bridge_model.bin"))
    head = list(HEADER.unpack_from(blob))
    assert head[8] & FLAG_COMPLIANCE_END and head[8] & FLAG_COMPLIANCE
    head[8] &= ~FLAG_COMPLIANCE
    HEADER.pack_into(blob, 0, *head)
    struct.pack_into("<Q", blob, len(blob) - 8, checksum(bytes(blob[:-8])))
    md = read_model_description(str(regimes["native"]))
    d = extract(str(regimes["native"]), unzipdir=str(tmp_path / "bad"))
    (tmp_path / "bad" / "resources" / "bridge_model.bin").write_bytes(bytes(blob))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier, instanceName="bad")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(loggingOn=True)
    assert "need the compliance ports (bit 3)" in capfd.readouterr().out


def test_routes_without_a_step_map_are_refused(tmp_path):
    with pytest.raises(ScenarioError, match="bridge.route.*modal"):
        build_bridge_fmu(beam_spec(route="full"), tmp_path, (1,), "python", compliance=True)


@pytest.fixture(scope="module")
def host(tmp_path_factory):
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if cc is None:
        pytest.skip("no C compiler (cc or gcc) on PATH; apt-get install gcc")
    from tests.native.c_objects import host_program

    return host_program(cc, ROOT / "tests/native/native_host.c", tmp_path_factory)     # once per session


def test_valgrind_memcheck_with_compliance(host, tmp_path):
    """The C host (tests/native/native_host.c) runs a compliance FMU whose compliance_step
    starts at H (the model file's start value) under valgrind: threads, state restore and
    reset; no error, nothing definitely lost; its history of C, uz_end, duz_end and Cv equals
    fmpy's bit for bit (with Cv, C0, Cv0)."""
    valgrind = shutil.which("valgrind")
    if valgrind is None:
        pytest.skip("valgrind is not installed (Debian package valgrind)")
    spec = beam_spec(**TORSION)
    cp = (1, 2, 1)
    ports = with_step(bridge_ports(cp, ["mid"], True, has_twist=True) + compliance_ports(cp), H)
    fmu = build_native_bridge_fmu(tmp_path / "fmu", ports, model_data(spec, modal_model(spec), cp), "compliance",
                                  DefaultExperiment())
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "unzipped")
    outputs = [compliance_name(k, l) for k in (1, 2, 3) for l in (1, 2, 3)] + ["contact[1].uz"] + \
        [f(k) for f in (uz_end_name, duz_end_name) for k in (1, 2, 3)] + \
        [f(k, l) for f in (velocity_compliance_name, start_compliance_name, start_velocity_compliance_name)
         for k in (1, 2, 3) for l in (1, 2, 3)]
    args = [str(tmp_path / "unzipped"), repr(H), "60"]
    for k in (1, 2, 3):
        args += [f"contact[{k}].s={-1.0 + 4.0 * k!r}+20*t", f"contact[{k}].v=20", f"contact[{k}].Fz={-5e4 * k!r}"]
    cmd = [valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
           str(host), "--threads", "2", "--state", "--reset", *args, *outputs]
    proc = subprocess.run(cmd, capture_output=True, text=True, env={}, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    assert "definitely lost: 0 bytes" in proc.stderr or "All heap blocks were freed" in proc.stderr
    rows = np.array([[float(x) for x in line.split(",")] for line in proc.stdout.strip().splitlines()[1:]])
    b = Bridge(fmu, step=None)  # the start value H
    try:
        ref = []
        for i in range(61):
            t = i * H
            b.set({f"contact[{k}].{q}": val for k in (1, 2, 3)
                   for q, val in (("s", -1.0 + 4.0 * k + 20 * t), ("v", 20.0), ("Fz", -5e4 * k))})
            ref.append([t, *b.get(outputs)])
            if i < 60:
                b.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=H)
    finally:
        b.close()
    assert rows.tobytes() == np.array(ref).tobytes()
    assert np.abs(rows[:, 2]).max() > 0.0  # the cross term C_12 (left and right paths)
    assert np.abs(rows[:, 11:14]).min() > 0.0 and np.abs(rows[:, 18]).max() > 0.0   # uz_end, Cv_12
