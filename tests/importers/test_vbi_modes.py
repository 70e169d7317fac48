"""``vbi modes FILE`` on scenarios holding only ``[bridge]``: ANSYS (R6), NASTRAN, and their errors.

``vbi`` runs in this process (``main(argv)``, as tests/orchestrator/test_cli.py does): a
subprocess per call paid the interpreter and the importers' start-up (pyvista, pyyeti) each time.
"""

import re
from types import SimpleNamespace

import numpy as np
import pytest

from orchestrator.cli.main import main
from tests.importers.nastran_beam import analytic_frequencies, write_model
from tests.importers.test_ansys import CENTRE_LINE, R6_HZ


@pytest.fixture
def vbi(capsys, monkeypatch):
    """``vbi ARGS`` run in folder ``cwd``: its exit code, stdout and stderr."""
    def run(*args, cwd):
        monkeypatch.chdir(cwd)
        code = main([str(a) for a in args])
        out, err = capsys.readouterr()
        return SimpleNamespace(returncode=code, stdout=out, stderr=err)
    return run


def frequencies(stdout: str) -> np.ndarray:
    rows = re.findall(r"^\s+\d+\s+eigen\s+(\S+)", stdout, flags=re.M)
    return np.array([float(x) for x in rows])


def test_vbi_modes_on_the_r6_full_file(tmp_path, vbi):
    from ansys.mapdl.reader import examples
    f = tmp_path / "r6.toml"
    f.write_text(f'[bridge]\ntype = "ansys"\nfile = "{examples.fullfile}"\nmodes = 6\n')
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert np.round(frequencies(r.stdout), 3).tolist() == R6_HZ
    assert "ANSYS model file.full, 900 free DOFs, 63 constrained" in r.stdout
    # with coordinates and a path along the centre line (vertical = UX for this cantilever)
    f.write_text(f'[bridge]\ntype = "ansys"\nfile = "{examples.fullfile}"\nnodes = "{examples.hexarchivefile}"\n'
                 f'vertical_dof = "UX"\nmodes = 6\n[[bridge.path]]\nnodes = {list(CENTRE_LINE)}\n')
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert np.round(frequencies(r.stdout), 3).tolist() == R6_HZ


def test_vbi_modes_on_a_nastran_beam(tmp_path, vbi):
    write_model(tmp_path, 100, 1e-3, 1e3)                  # mm-t-s
    f = tmp_path / "nas.toml"
    f.write_text('[bridge]\ntype = "nastran"\nop4 = "beam.op4"\nbdf = "beam.bdf"\nunits = "mm-t-s"\nmodes = 8\n')
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert np.allclose(frequencies(r.stdout), analytic_frequencies(8), rtol=1e-4, atol=0)


def test_bad_import_keys_are_listed_together(tmp_path, vbi):
    f = tmp_path / "bad.toml"
    f.write_text('[bridge]\ntype = "nastran"\nop4 = "missing.op4"\nunits = "furlongs"\nvertical_dof = "R2"\n'
                 'spc = 0\nfile = "x.full"\n')
    r = vbi("modes", f, cwd=tmp_path)
    assert r.returncode == 2
    for text in ("bridge.file: unknown key (value 'x.full')", "(for a bridge of type 'nastran'; a key of type "
                 "'ansys')", "bridge.op4: file not found",
                 "bridge.bdf: missing: the bulk data file", "bridge.units: unknown unit system 'furlongs'",
                 "bridge.vertical_dof: 'R2' is a rotation", "bridge.spc: must be >= 1, got 0"):
        assert text in r.stderr, r.stderr
