"""Longitudinal contact displacements (issue 16): ``contact[k].ux`` (m, the deck surface's
displacement along +x at ``contact_height`` above the axis, ``u - h dw/dx``: the shapes
that load ``Fx``) and ``contact[k].dux`` (m/s, its total time derivative along the moving
point), declared with ``horizontal_forces = true``.

References: the closed-form statics of a simply supported axial beam held longitudinally at
x = 0 under a longitudinal force Fx at s on the deck surface, ``ux(s) = Fx s / EA +
h^2 Fx (s^3 + (L - s)^3) / (3 EI L^2)`` (the axial bar, and the rotation under the couple
-h Fx at s by the unit-load method); finite differences of ux along a run; the native
runtime against the Python slave (1e-12); the full-order route against the modal route
with every mode.
"""

from __future__ import annotations

import struct
import zipfile

import numpy as np
import pytest
from bridge_native_lib import EI, SPAN, Slave, beam_spec

from bridge_fmu.build import build_bridge_fmu, fe_model
from bridge_fmu.routes.modal.native_data import FLAG_LONGITUDINAL, HEADER, checksum, read_bridge_model

pytestmark = pytest.mark.integration
EA = 2.5e11
N_EL = 20
AXIAL = {"axial": True, "EA": EA, "fixed_bearing": 1, "horizontal_forces": True, "elements_per_span": N_EL}


def spec_of(height: float, **kw):
    return beam_spec(**{**AXIAL, "contact_height": height, **kw})


def all_modes(spec) -> int:
    return fe_model(spec).n_dofs


def static_ux(s: float, Fx: float, h: float) -> float:
    """Closed form: the bar's Fx s / EA plus the lever arm's h^2 Fx (a^3 + b^3) / (3 EI L^2)."""
    a, b = s, SPAN - s
    return Fx * s / EA + h * h * Fx * (a**3 + b**3) / (3.0 * EI * SPAN**2)


def names(fmu) -> list:
    from fmpy import read_model_description
    return [v.name for v in read_model_description(str(fmu)).modelVariables]


@pytest.mark.parametrize("height", [0.0, 1.1])
def test_static_longitudinal_displacement_under_a_constant_fx(tmp_path, height):
    """Every mode, critical damping, one exact step of 200 s: the statics of the FE model,
    which at a node are the closed form (linear bar elements, Hermite bending elements)."""
    Fx = 3.0e5
    base = spec_of(height)
    spec = spec_of(height, modes=all_modes(base), damping_ratio=1.0, monitor=None)
    for s in (2.5, 10.0, 18.75):                      # nodes of the 1.25 m mesh
        for backend in ("native", "python"):
            fmu = build_bridge_fmu(spec, tmp_path / backend, (1,), backend=backend)
            b = Slave(fmu, backend)
            try:
                b.set({"contact[1].s": s, "contact[1].Fx": Fx})
                b.fmu.doStep(currentCommunicationPoint=0.0, communicationStepSize=200.0)
                ux, dux = b.get(["contact[1].ux", "contact[1].dux"])
            finally:
                b.close()
            expected = static_ux(s, Fx, height)
            assert ux == pytest.approx(expected, rel=1e-9), (backend, s)
            assert abs(dux) < 1e-12 * abs(expected) * 1e3, (backend, s)


def _run(fmu, tag, n_steps, h, v=18.0, s0=-2.0):
    """A contact crossing the deck at v with a varying Fx (with slopes) and Fz; rows of
    (t, s, ux, dux) at each communication point after the step."""
    b = Slave(fmu, tag)
    rows = []
    try:
        t = 0.0
        for n in range(n_steps):
            Fx = 5.0e4 * (1.0 + 0.6 * np.sin(9.0 * t))
            dFx = 5.0e4 * 0.6 * 9.0 * np.cos(9.0 * t)
            Fz = -8.0e4 * (1.0 + 0.3 * np.cos(5.0 * t))
            dFz = 8.0e4 * 0.3 * 5.0 * np.sin(5.0 * t)
            b.set({"contact[1].s": s0 + v * t, "contact[1].v": v, "contact[1].Fx": Fx, "contact[1].dFx": dFx,
                   "contact[1].Fz": Fz, "contact[1].dFz": dFz})
            b.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
            t = (n + 1) * h
            rows.append([t, s0 + v * t, *b.get(["contact[1].ux", "contact[1].dux", "contact[1].uz"])])
    finally:
        b.close()
    return np.array(rows)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    spec = spec_of(1.1, modes=16, damping_ratio=0.02)
    dest = tmp_path_factory.mktemp("longitudinal")
    nat = build_bridge_fmu(spec, dest / "native", (1,), backend="native")
    py = build_bridge_fmu(spec, dest / "python", (1,), backend="python")
    h = 2e-4
    n = int(1.6 / h)
    # the pythonfmu slave over the first 0.5 s (the entry at 0.11 s, 7 m onto the deck): the backends'
    # common code paths; the native run crosses the whole deck
    return spec, nat, py, _run(nat, "native", n, h), _run(py, "python", int(0.5 / h), h), h


def test_native_equals_python_slave(runs):
    _, _, _, a, b, _ = runs
    a = a[:len(b)]
    for col, name in ((2, "ux"), (3, "dux")):
        scale = np.abs(b[:, col]).max()
        assert scale > 0
        err = np.abs(a[:, col] - b[:, col]).max() / scale
        print(f"{name}: max |native - python| / max|python| = {err:.2e}")
        assert err <= 1e-12, name


def test_dux_is_the_total_time_derivative_of_ux(runs):
    """Fourth-order central differences of ux (over +-2 h) against dux, away from the element
    ends (where the slope of the linear axial interpolation jumps, and so does dux). The
    contact's entry excites the modes up to 419 Hz: the stencil's error ~ (w h)^4 / 30 is
    6.5e-4 of max|dux| at h = 0.2 ms (4.2e-5 at 0.1 ms: the h^4 of a consistent derivative)."""
    _, _, _, a, _, h = runs
    t, s, ux, dux = a[:, 0], a[:, 1], a[:, 2], a[:, 3]
    fd = (8.0 * (ux[3:-1] - ux[1:-3]) - (ux[4:] - ux[:-4])) / (12.0 * h)
    le = SPAN / N_EL
    lo, hi = s[:-4], s[4:]
    on = (lo > 0) & (hi < SPAN) & (np.floor(lo / le) == np.floor(hi / le))
    scale = np.abs(dux).max()
    err = np.abs(fd[on] - dux[2:-2][on]).max() / scale
    print(f"dux vs finite differences of ux: {err:.2e} of max|dux| = {scale:.3g} m/s ({on.sum()} samples)")
    assert on.sum() > 0.8 * t.size and scale > 0
    assert err < 2e-3
    # the off-deck samples are exactly zero
    off = s > SPAN
    assert off.any() and np.all(ux[off] == 0.0) and np.all(dux[off] == 0.0)


def test_full_route_matches_the_modal_route_with_every_mode(tmp_path):
    """The same FE model with the same stiffness-proportional damping (beta = 2e-5 s: the
    8 kHz top modes that the entry excites at 50 %, the first mode at 1e-4): the full-order
    FMU's Newmark sub-steps (0.05 ms) against the modal FMU with all 60 modes, integrated
    exactly. Measured 4.0e-5 (ux), 3.6e-3 (dux), 9.5e-6 (uz) relative L2; a quarter of that
    at 0.025 ms sub-steps (Newmark's h^2 period error)."""
    damping = {"rayleigh": {"alpha": 0.0, "beta": 2e-5}, "monitor": None}
    n = all_modes(spec_of(1.1, modes=8, **damping))
    modal = build_bridge_fmu(spec_of(1.1, modes=n, **damping), tmp_path / "modal", (1,), backend="native")
    full = build_bridge_fmu(spec_of(1.1, modes=8, route="full", full={"time_step": 5e-5}, **damping),
                            tmp_path / "full", (1,), backend="python")
    assert names(full) == names(modal)
    h = 1e-3
    a, b = _run(modal, "modal", 700, h), _run(full, "full", 700, h)
    for col, name, tol in ((2, "ux", 2e-4), (3, "dux", 1e-2), (4, "uz", 5e-5)):
        rel = np.linalg.norm(a[:, col] - b[:, col]) / np.linalg.norm(a[:, col])
        print(f"full vs modal (all modes) {name}: {rel:.2e} relative L2")
        assert rel < tol, name


def test_ports_only_with_horizontal_forces_and_the_model_file_flag(tmp_path):
    plain = beam_spec(axial=True, EA=EA)                                    # axial DOFs, no Fx
    fx = spec_of(0.5)
    n_plain = names(build_bridge_fmu(plain, tmp_path / "plain", (1, 1), backend="native"))
    assert not any(n.endswith((".ux", ".dux")) for n in n_plain)
    fmu = build_bridge_fmu(fx, tmp_path / "fx", (1, 1), backend="native")
    n_fx = names(fmu)
    for k in (1, 2):
        i = n_fx.index(f"contact[{k}].dduz")
        assert n_fx[i + 1:i + 3] == [f"contact[{k}].ux", f"contact[{k}].dux"]
    with zipfile.ZipFile(fmu) as z:
        m = read_bridge_model(z.read("resources/bridge_model.bin"))
    assert m["longitudinal"] and "fx_coef" in m
    roles = {name: (int(r), int(i)) for name, (r, i, _) in zip(m["names"], m["variables"])}
    assert roles["contact[2].ux"] == (17, 1) and roles["contact[2].dux"] == (18, 1)
    from fmpy import read_model_description
    md = read_model_description(str(fmu))
    deps = {u.variable.name: {d.name for d in u.dependencies} for u in md.outputs}
    assert deps["contact[1].ux"] == {"contact[1].s"}
    assert deps["contact[1].dux"] == {"contact[1].s", "contact[1].v"}


def test_flag_bit_4_needs_bit_2(tmp_path, capfd):
    """A file that claims the ux outputs without the longitudinal-force shapes is refused at
    fmi2Instantiate, with the reason."""
    from fmpy import extract, read_model_description
    from fmpy.fmi2 import FMU2Slave
    fmu = build_bridge_fmu(spec_of(0.5), tmp_path / "fx", (1,), backend="native")
    with zipfile.ZipFile(fmu) as z:
        blob = bytearray(z.read("resources/bridge_model.bin"))
    head = list(HEADER.unpack_from(blob))
    assert head[8] & FLAG_LONGITUDINAL and head[8] & 4
    head[8] &= ~4
    HEADER.pack_into(blob, 0, *head)
    struct.pack_into("<Q", blob, len(blob) - 8, checksum(bytes(blob[:-8])))
    md = read_model_description(str(fmu))
    d = extract(str(fmu), unzipdir=str(tmp_path / "bad"))
    (tmp_path / "bad" / "resources" / "bridge_model.bin").write_bytes(bytes(blob))
    s = FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                  instanceName="bad")
    with pytest.raises(Exception, match="Failed to instantiate"):
        s.instantiate(loggingOn=True)
    assert "need the longitudinal-force shapes (bit 2)" in capfd.readouterr().out


def test_valgrind_memcheck_with_longitudinal_outputs(tmp_path, tmp_path_factory):
    """The C host (tests/native/native_host.c) runs an FMU with ux/dux (two contacts, one
    entering) under valgrind: threads, state restore and reset; no error, nothing definitely
    lost; its history equals fmpy's bit for bit."""
    import os
    import shutil
    import subprocess
    from pathlib import Path
    valgrind = shutil.which("valgrind")
    cc = shutil.which(os.environ.get("CC", "cc")) or shutil.which("gcc")
    if valgrind is None or cc is None:
        pytest.skip("valgrind or a C compiler is not installed (Debian packages valgrind, gcc)")
    root = Path(__file__).resolve().parents[2]
    from tests.native.c_objects import host_program

    exe = host_program(cc, root / "tests/native/native_host.c", tmp_path_factory)     # once per session
    fmu = build_bridge_fmu(spec_of(1.1, reactions=True), tmp_path / "fmu", (1, 1), backend="native")
    with zipfile.ZipFile(fmu) as z:
        z.extractall(tmp_path / "unzipped")
    h, n = 1e-3, 60
    inputs = {}
    for k in (1, 2):
        inputs.update({f"contact[{k}].s": ({1: 2.0, 2: -0.4}[k], 20.0),   # contact 2 enters at t = 0.02 s
                       # f"contact[{k}].v": (20.0, 0.0),
                       f"contact[{k}].Fz": (-5e4 * k, 0.0), f"contact[{k}].Fx": (2e4 * k, 1e5),
                       f"contact[{k}].dFx": (1e5, 0.0)})
    outputs = [f"contact[{k}].{q}" for k in (1, 2) for q in ("ux", "dux", "uz")] + ["support[1].Rx"]
    args = [str(tmp_path / "unzipped"), repr(h), str(n)]
    args += [f"{name}={a!r}" + (f"{b:+.17g}*t" if b else "") for name, (a, b) in inputs.items()]
    cmd = [valgrind, "--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite",
           str(exe), "--threads", "2", "--state", "--reset", *args, *outputs]
    proc = subprocess.run(cmd, capture_output=True, text=True, env={}, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    assert "ERROR SUMMARY: 0 errors" in proc.stderr
    assert "definitely lost: 0 bytes" in proc.stderr or "All heap blocks were freed" in proc.stderr
    rows = np.array([[float(x) for x in line.split(",")] for line in proc.stdout.strip().splitlines()[1:]])
    b = Slave(fmu, "reference")
    try:
        ref = []
        for i in range(n + 1):
            t = i * h
            b.set({name: a + c * t for name, (a, c) in inputs.items()})
            ref.append([t, *b.get(outputs)])
            if i < n:
                b.fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
    finally:
        b.close()
    ref = np.array(ref)
    assert rows.tobytes() == ref.tobytes()
    assert np.abs(ref[:, 1]).max() > 0 and np.abs(ref[:, 5]).max() > 0 and ref[0, 4] == 0.0  # c2.dux


def test_a_port_table_from_before_without_ux_still_runs_on_both_backends(tmp_path, monkeypatch):
    """Model data with Fx but a port table without ux/dux (as built before them): the native
    model file has no flag bit 4 and is read; both backends give the other outputs exactly as
    the FMU with ux does."""
    import bridge_native_lib
    from bridge_native_lib import build_pair_from_npz, drive
    from test_bridge_native_spatial import with_fx

    from bridge_fmu.build import modal_model, port_options
    from bridge_fmu.ports import bridge_ports
    from bridge_fmu.routes.modal.build import model_data
    spec = spec_of(0.7, reactions=True)
    cp = (1, 1)
    new = bridge_ports(cp, ["mid"], True, **port_options(spec))
    old = [p for p in new if not p.name.endswith((".ux", ".dux"))]
    assert len(new) - len(old) == 4
    npz = model_data(spec, modal_model(spec), cp)
    old_pair = build_pair_from_npz(npz, old, tmp_path / "old")
    new_nat = build_bridge_fmu(spec, tmp_path / "new", cp, backend="native")
    with zipfile.ZipFile(old_pair[0]) as z:
        assert not read_bridge_model(z.read("resources/bridge_model.bin"))["longitudinal"]
    slaves = [Slave(f, tag) for f, tag in ((new_nat, "new"), (old_pair[0], "old_native"), (old_pair[1], "old_py"))]
    try:
        common = slaves[1].outputs
        assert common == [o for o in slaves[0].outputs if not o.endswith((".ux", ".dux"))]
        for s in slaves:
            s.outputs = common
        monkeypatch.setattr(bridge_native_lib, "scripted_inputs", with_fx)
        a, b, c = drive(slaves, 60)
    finally:
        for s in slaves:
            s.close()
    assert np.array_equal(a, b) and np.abs(a - c).max() <= 1e-12 * np.abs(a).max()
    assert np.abs(a[:, common.index("support[1].Rx")]).max() > 1e3      # the Fx inputs were applied
