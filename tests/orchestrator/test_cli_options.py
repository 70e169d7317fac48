"""Every `vbi` option is honoured or refused with a message, never ignored (issue 11).

Also: the FMU cache key covers every file that goes into an FMU.
"""

from __future__ import annotations

import zipfile
from pathlib import Path

import pytest

from orchestrator.cli.main import main

ROOT = Path(__file__).resolve().parents[2]

SCENARIO = """
name = "small sprung mass"
[bridge]
type = "beam"
spans = [10.0]
EI = 1.0e9
mass_per_length = 5000.0
elements_per_span = 8
modes = 3
[[bridge.monitor]]
name = "mid"
s = 5.0
[vehicle]
type = "sprung_mass"
speed = 20.0
mass = 1000.0
stiffness = 1.0e6
[coupling]
step = 1e-3
[run]
stop_time = 0.02
"""


def run(capsys, *argv):
    code = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture()
def scenario(tmp_path, monkeypatch):
    monkeypatch.setenv("VBI_FMU_CACHE", str(tmp_path / "default_cache"))
    f = tmp_path / "s.toml"
    f.write_text(SCENARIO)
    return f


def test_build_file_with_out_puts_both_fmus_there_and_says_where(tmp_path, scenario, capsys):
    out_dir = tmp_path / "new" / "dir"
    code, out, err = run(capsys, "build", scenario, "-o", out_dir)
    assert code == 0, err
    assert sorted(p.name for p in out_dir.glob("*.fmu")) == ["VbiBridge.fmu", "VbiVehicle.fmu"]
    assert str(out_dir / "VbiBridge.fmu") in out and str(out_dir / "VbiVehicle.fmu") in out
    assert not (tmp_path / "default_cache").exists(), "-o without --cache must not fill the default cache"


def test_build_file_with_out_and_cache_goes_through_the_cache(tmp_path, scenario, capsys):
    out_dir, cache = tmp_path / "o", tmp_path / "c"
    code, out, err = run(capsys, "build", scenario, "-o", out_dir, "--cache", cache)
    assert code == 0, err
    assert len(list(cache.glob("bridge-*.fmu"))) == 1 and len(list(cache.glob("vehicle-*.fmu"))) == 1
    cached = next(cache.glob("bridge-*.fmu")).read_bytes()
    assert (out_dir / "VbiBridge.fmu").read_bytes() == cached


def test_build_one_fmu_honours_cache(tmp_path, scenario, capsys):
    for kind, stem in (("bridge", "VbiBridge"), ("vehicle", "VbiVehicle")):
        out_dir, cache = tmp_path / f"o_{kind}", tmp_path / "c"
        code, out, err = run(capsys, "build", kind, scenario, "-o", out_dir, "--cache", cache)
        assert code == 0, err
        assert (out_dir / f"{stem}.fmu").is_file() and str(out_dir / f"{stem}.fmu") in out
        assert len(list(cache.glob(f"{kind}-*.fmu"))) == 1


def test_build_into_the_cache_says_which_cache(tmp_path, scenario, capsys):
    code, out, err = run(capsys, "build", scenario, "--cache", tmp_path / "c2")
    assert code == 0, err
    assert f"cache {tmp_path / 'c2'}" in out and len(list((tmp_path / "c2").glob("*.fmu"))) == 2


def test_run_ssp_refuses_cache(tmp_path, capsys):
    ssp = tmp_path / "x.ssp"
    ssp.write_bytes(b"")
    code, out, err = run(capsys, "run", ssp, "--cache", tmp_path / "c")
    assert code == 2
    assert "--cache" in err and "SSP package carries its own FMUs" in err


def test_sweep_refuses_timeout_without_a_scheduler(scenario, capsys):
    code, out, err = run(capsys, "sweep", scenario, "--vary", "vehicle.speed=10:20:10", "--timeout", "3")
    assert code == 2
    assert "--timeout 3" in err and "--scheduler" in err


@pytest.mark.parametrize("kind", ["bridge", "vehicle"])
def test_cache_key_covers_every_file_in_the_fmu(tmp_path, scenario, capsys, kind):
    """Each code file inside a built FMU is a copy of a file the build key hashes."""
    from vbi_common.packaging.cache_key import digest_files

    code, _, err = run(capsys, "build", kind, scenario, "-o", tmp_path / "o")
    assert code == 0, err
    fmu = next((tmp_path / "o").glob("*.fmu"))
    if kind == "bridge":  # what bridge_build_key / vehicle_build_key hash for the default (native) backend
        from bridge_fmu.routes.modal.native_fmu import native_key_files
        code = [ROOT / "bridge_fmu", *native_key_files()]
    else:
        from vehicle_fmu.build import vehicle_code
        code = vehicle_code("native")
    covered = {}
    for f in digest_files(code):
        covered.setdefault(f.name, set()).add(f.read_bytes())
    with zipfile.ZipFile(fmu) as z:
        # pythonfmu's own runtime (resources/pythonfmu/) is covered by its version in the key;
        # a native FMU carries its C sources under sources/
        code_files = [n for n in z.namelist() if n.startswith(("resources/", "sources/"))
                      and n.endswith((".py", ".c", ".h")) and not n.startswith("resources/pythonfmu/")]
        assert code_files, "the FMU carries no code files?"
        for name in code_files:
            blob = z.read(name)
            assert blob in covered.get(Path(name).name, set()), f"{name} in the FMU is not covered by the cache key"
