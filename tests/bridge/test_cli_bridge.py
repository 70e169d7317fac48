"""`vbi modes` and `vbi build bridge` on a scenario file."""

import re

import numpy as np
from fmpy.validation import validate_fmu

from orchestrator.cli.main import main

from .conftest import EI, MU, L

SCENARIO = f"""
name = "simply supported beam"

[bridge]
type = "beam"
spans = [{L}]
EI = {EI}
mass_per_length = {MU}
elements_per_span = 40
modes = 5
damping_ratio = 0.02

[[bridge.monitor]]
name = "mid"
s = {L / 2}
"""


def test_vbi_modes_prints_the_analytic_frequencies(tmp_path, capsys):
    f = tmp_path / "beam.toml"
    f.write_text(SCENARIO)
    assert main(["modes", str(f)]) == 0
    out = capsys.readouterr().out
    rows = [r for r in out.splitlines() if re.match(r"\s+\d+\s+eigen", r)]
    assert len(rows) == 5
    freqs = np.array([float(r.split()[2]) for r in rows])
    ref = np.array([(n * np.pi / L) ** 2 * np.sqrt(EI / MU) / (2 * np.pi) for n in range(1, 6)])
    assert np.allclose(freqs, ref, rtol=1e-4)
    assert all(float(r.split()[4]) == 0.02 for r in rows)
    assert "eff. mass" in out


def test_vbi_build_bridge_into_an_empty_folder(tmp_path):
    f = tmp_path / "beam.toml"
    f.write_text(SCENARIO)
    target = tmp_path / "new" / "folder"
    assert main(["build", "bridge", str(f), "-o", str(target)]) == 0
    built = list(target.glob("*.fmu"))
    assert [p.name for p in built] == ["VbiBridge.fmu"]
    assert validate_fmu(str(built[0])) == []


def test_vbi_modes_reports_a_bad_bridge(tmp_path, capsys):
    f = tmp_path / "bad.toml"
    f.write_text(SCENARIO.replace(f"EI = {EI}", "EI = -1.0"))
    assert main(["modes", str(f)]) == 2
    err = capsys.readouterr().err
    assert "bridge.EI" in err and "must be > 0" in err and "bad.toml" in err
