"""The spatial bridge (issue 16) in both backends: torsion (offset paths, monitor twist),
longitudinal contact forces with a lever arm and axial DOFs (inputs ``contact[k].Fx``,
``dFx``), support reactions (``support[i].Rz``, ``.Rx``). The native FMU and the
pythonfmu FMU, built from the same model data, agree to 1e-10 relative L2 under the
scripted loop of bridge_native_lib with longitudinal forces added; the model file is
layout version 2 and version 1 files (planar bridges) are still read."""

from __future__ import annotations

import struct
import zipfile

import bridge_native_lib
import numpy as np
import pytest
from bridge_native_lib import SPAN, Slave, beam_spec, drive, relative_l2, scripted_inputs

from bridge_fmu.build import build_bridge_fmu
from bridge_fmu.routes.modal.native_data import HEADER, HEADER_V1, checksum, read_bridge_model

pytestmark = pytest.mark.integration
TOLERANCE = 1e-10
N_STEPS = 160

SPATIAL = {"GJ": 2.0e10, "polar_mass_moment": 5.0e4, "damping_ratio": 0.02, "modes": 14,
           "path": [{"offset": 1.75, "name": "left"}, {"offset": -1.75, "name": "right"}],
           "monitor": [{"name": "mid", "s": SPAN / 2, "path": 1}, {"name": "q", "s": SPAN / 4, "path": 2}]}
CASES = {
    "torsion": (SPATIAL, (1, 2, 1)),
    "torsion_fx_reactions": ({**SPATIAL, "horizontal_forces": True, "contact_height": 1.1, "reactions": True,
                              "axial": True, "EA": 2.5e11, "fixed_bearing": 2, "static_modes": 2}, (1, 2)),
    "planar_reactions_fx": ({"horizontal_forces": True, "contact_height": 0.9, "reactions": True,
                             "spans": [20.0, 25.0], "EI": [3.5e10 * 1.3901, 4e10], "damping_ratio": 0.05,
                             "monitor": [{"name": "m1", "s": 10.0}]}, (1, 1, 1)),
}


def with_fx(n, k_contacts, t):
    d = scripted_inputs(n, k_contacts, t)
    for k in range(1, k_contacts + 1):
        d[f"contact[{k}].Fx"] = 6.0e3 * k * (1.0 + 0.5 * np.cos(3.0 * t + k))
        d[f"contact[{k}].dFx"] = -6.0e3 * k * 0.5 * 3.0 * np.sin(3.0 * t + k)
    return d


@pytest.fixture(scope="module", params=sorted(CASES))
def pair(request, tmp_path_factory):
    overrides, cp = CASES[request.param]
    spec = beam_spec(**overrides)
    dest = tmp_path_factory.mktemp(request.param)
    return request.param, build_bridge_fmu(spec, dest / "native", cp, backend="native"), \
        build_bridge_fmu(spec, dest / "python", cp, backend="python")


def test_native_equals_pythonfmu_with_torsion_fx_and_reactions(pair, monkeypatch):
    name, nat_fmu, py_fmu = pair
    nat, py = Slave(nat_fmu, "native"), Slave(py_fmu, "python")
    horizontal = any(n.endswith(".Fx") for n in nat.vr)
    if horizontal:
        monkeypatch.setattr(bridge_native_lib, "scripted_inputs", with_fx)
    try:
        assert nat.outputs == py.outputs and nat.vr == py.vr
        a, b = drive([nat, py], N_STEPS)
    finally:
        nat.close()
        py.close()
    rel = relative_l2(a, b)
    print(f"{name}: {len(nat.outputs)} outputs, worst relative L2 {rel.max():.3g} "
          f"({nat.outputs[int(np.argmax(rel))]})")
    assert np.all(np.isfinite(a)) and rel.max() <= TOLERANCE, dict(zip(nat.outputs, rel))
    outs = nat.outputs
    if "torsion" in name:
        assert "monitor.mid.twist" in outs and np.abs(a[:, outs.index("monitor.mid.twist")]).max() > 0
        # contacts on the two paths of a twisting deck see different deflections
        assert np.abs(a[:, outs.index("contact[1].uz")] - a[:, outs.index("contact[2].uz")]).max() > 0
    if "reactions" in name:
        rz = [o for o in outs if o.endswith(".Rz")]
        assert rz and all(np.abs(a[:, outs.index(o)]).max() > 0 for o in rz)
    if "fx" in name and "support[2].Rx" in outs:
        assert np.abs(a[:, outs.index("support[2].Rx")]).max() > 1e3


def test_model_file_is_version_2_and_carries_the_sections(pair):
    name, nat_fmu, _ = pair
    with zipfile.ZipFile(nat_fmu) as z:
        m = read_bridge_model(z.read("resources/bridge_model.bin"))
    assert m["version"] == 2
    assert ("monitor_twist" in m) == ("torsion" in name)
    assert ("fx_coef" in m) == ("fx" in name)
    assert ("reaction_rows" in m) == ("reactions" in name)


def _as_version_1(blob: bytes) -> bytes:
    """A planar v2 model file rewritten in the v1 layout (no n_reactions word)."""
    head = list(HEADER.unpack_from(blob))
    assert head[-1] == 0 and head[8] <= 1, "only planar files without reactions have a v1 form"
    body = blob[HEADER.size:-8]
    head[1] = 1
    head[3] = HEADER_V1.size + len(body) + 8
    out = HEADER_V1.pack(*head[:-1]) + body
    return out + struct.pack("<Q", checksum(out))


def test_version_1_files_are_still_read_and_other_versions_refused(tmp_path):
    spec = beam_spec()
    fmu = build_bridge_fmu(spec, tmp_path / "v2", (1,), backend="native")
    with zipfile.ZipFile(fmu) as z:
        files = {n: z.read(n) for n in z.namelist()}
    v1 = _as_version_1(files["resources/bridge_model.bin"])
    assert read_bridge_model(v1)["version"] == 1
    results = []
    for tag, blob in (("v2", files["resources/bridge_model.bin"]), ("v1", v1)):
        path = tmp_path / f"{tag}.fmu"
        with zipfile.ZipFile(path, "w") as z:
            for n, data in files.items():
                z.writestr(n, blob if n == "resources/bridge_model.bin" else data)
        s = Slave(path, tag)
        try:
            results.append(drive([s], 40)[0])
        finally:
            s.close()
    assert np.array_equal(results[0], results[1])
    bad = bytearray(v1)
    bad[8] = 7
    with pytest.raises(ValueError, match="layout version 7"):
        read_bridge_model(bytes(bad))
