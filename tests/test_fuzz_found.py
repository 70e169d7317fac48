"""The defects the input fuzz tests (tests/test_fuzz_*.py) found, one input each, pinned.

Each was a traceback (``internal error``), a crash, a hang, a silently accepted
non-finite number or an archive entry outside its folder; each must now end with exit 2
(or 1) and a message naming the file and the key.
"""

from __future__ import annotations

import re
import time
import tomllib
import zipfile

import pytest

from tests import fuzz_inputs as fz
from tests.test_fuzz_fmu_files import _add, _only, md_edit, rewrite

ROOT = fz.ROOT


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_found")
    return fz.build_tiny(folder / "fmus", fz.shared_cache(tmp_path_factory), ssp=True)


def cli(*argv, limit=30.0):
    o = fz.call_cli(list(argv), limit)
    assert not o.exception and "internal error" not in o.err, o.exception or o.err
    return o


def scenario(tmp_path, text: str, name="case.toml", **changes):
    """``text`` with ``changes`` ("table.key" = value; None deletes) written to ``tmp_path/name``."""
    t = tomllib.loads(text)
    for key, value in changes.items():
        *tables, leaf = key.split("__")
        node = t
        for k in tables:
            node = node.setdefault(k, {})
        if value is None:
            node.pop(leaf, None)
        else:
            node[leaf] = value
    path = tmp_path / name
    path.write_text(fz.dumps(t), encoding="utf-8")
    return path


def refused(o, path, *needles):
    assert o.code == 2, (o.code, o.err)
    assert path.name in o.err, o.err
    for n in needles:
        assert n in o.err, o.err


# -- scenario and system files -------------------------------------------------------------

def test_non_finite_start_values_of_a_system_file(built, tmp_path):
    text = built.system.read_text().replace("acceleration = 0.0", "acceleration = -inf")
    assert "-inf" in text
    path = tmp_path / "system.toml"
    path.write_text(text)
    refused(cli("validate", path), path, "fmu[1].parameters.acceleration: expected a finite Real value, got -inf")
    # the SSP export of it used to crash in int(-inf) writing the package
    text = built.system.read_text().replace('"irregularity.seed" = 0', '"irregularity.seed" = -inf')
    assert "-inf" in text
    path.write_text(text)
    o = cli("export-ssp", path, "-o", tmp_path / "x.ssp")
    refused(o, path, "fmu[1].parameters.irregularity.seed: expected a Integer value, got -inf")
    assert not (tmp_path / "x.ssp").exists()


@pytest.mark.parametrize("limit", ["{ x = 1 }", '"1,5"', "inf", "[[1, 2], [3]]"])
def test_reference_limit(tmp_path, limit):
    text = (ROOT / "scenarios" / "d_hslm_a5.toml").read_text()
    text = re.sub(r"^limit = .*$", f"limit = {limit}", text, count=1, flags=re.M)
    path = tmp_path / "ref.toml"
    path.write_text(text)
    refused(cli("validate", path), path, "reference[1].limit")


def test_integers_beyond_a_double(tmp_path):
    path = scenario(tmp_path, fz.TINY_BEAM, bridge__spans=[10 ** 400])
    refused(cli("validate", path), path, "bridge.spans[1]")
    path = scenario(tmp_path, fz.TINY_BEAM, sweep__acceleration_limit=10 ** 400)
    refused(cli("validate", path), path, "sweep.acceleration_limit")


def test_run_lengths_beyond_a_billion_steps(tmp_path):
    path = scenario(tmp_path, fz.TINY_BEAM, bridge__spans=[1e308], run__stop_time=None)   # the derived stop time
    refused(cli("validate", path), path, "run.stop_time: not given")
    path = scenario(tmp_path, fz.TINY_BEAM, run__stop_time=1e300)
    refused(cli("validate", path), path, "run.stop_time", "exchange steps")
    path = scenario(tmp_path, fz.TINY_BEAM, run__output_interval=1.7976931348623157e308)
    refused(cli("validate", path), path, "run.output_interval")


def test_a_train_of_huge_length_is_refused_at_once(tmp_path):
    text = (ROOT / "scenarios" / "e2_ice3_eight_coaches_slow.toml").read_text()
    path = tmp_path / "train.toml"
    path.write_text(re.sub(r"^cars = \d+", f"cars = {2 ** 63 - 1}", text, count=1, flags=re.M))
    t0 = time.perf_counter()
    refused(cli("validate", path, limit=10.0), path, "vehicle.cars: must be <= 100")
    assert time.perf_counter() - t0 < 5.0


@pytest.mark.parametrize("vary", ["vehicle.speed=0:1e400", "vehicle.speed=1e400", "vehicle.speed=1:2:1e-320",
                                  "vehicle.train=A1..A99999999999"])
def test_vary_values_beyond_a_double_or_a_million(tmp_path, vary):
    path = scenario(tmp_path, fz.TINY_BEAM)
    o = cli("sweep", path, "--vary", vary, "-j", "1", "--out", tmp_path / "out", limit=10.0)
    assert o.code == 2 and "--vary" in o.err, o.err


def test_vehicle_matrices_beyond_a_double(tmp_path):
    path = scenario(tmp_path, fz.TINY_ROUGH, vehicle__body_mass=1e-308)
    refused(cli("validate", path), path, "vehicle: ", "not finite in double precision")


@pytest.mark.parametrize("key, value, needle", [("tyre_damping", 5e11, "vehicle: an exchange step"),
                                                ("max_substep", 1e-12, "vehicle.max_substep"),
                                                ("speed", 1e7, "vehicle.irregularity")])
def test_millions_of_vehicle_substeps_per_step(tmp_path, key, value, needle):
    path = scenario(tmp_path, fz.TINY_ROUGH, **{f"vehicle__{key}": value})
    t0 = time.perf_counter()
    refused(cli("run", path, "--out", tmp_path / "out", "--no-plot", "-q"), path, needle, "RK4 substeps")
    assert time.perf_counter() - t0 < 10.0


# -- FMU and SSP files ---------------------------------------------------------------------

SO = re.compile(r"^binaries/[^/]+/[^/]+\.so$")


@pytest.mark.parametrize("label, edit, needle", [
    ("truncated binary", _only(lambda n: bool(SO.match(n)), lambda n, d: [(n, d[:4096])]), "truncated or damaged"),
    ("entry ../x", _add(("../vbi_found_escape.txt", b"x")), "climbs out of the folder"),
    ("absolute entry", _add(("/tmp/vbi_found_escape.txt", b"x")), "is an absolute path"),
    ("unknown causality", md_edit(lambda d: re.sub(rb'causality="\w+"', b'causality="sideways"', d, count=1)),
     "sideways"),
    ("duplicate entry", _add(("modelDescription.xml", b"<fmiModelDescription/>")), "two entries"),
])
def test_damaged_fmus(built, tmp_path, label, edit, needle):
    fmu = rewrite(built.bridge, tmp_path / "damaged.fmu", edit)
    o = cli("inspect", fmu)       # a truncated library used to kill the process (SIGBUS in dlopen)
    refused(o, fmu, needle)
    assert not (tmp_path.parent / "vbi_found_escape.txt").exists()


def _ssd(f):
    return _only(lambda n: n == "SystemStructure.ssd", lambda n, d: [(n, f(d))])


@pytest.mark.parametrize("label, edit, needle", [
    ("entry ../x", _add(("../vbi_found_escape.txt", b"x")), "climbs out of the folder"),
    ("SSD garbage", _ssd(lambda d: b"\xff garbage <<"), "SystemStructure.ssd is not valid XML"),
    ("no System", _ssd(lambda d: re.sub(rb"<ssd:System .*?</ssd:System>", b"", d, count=1, flags=re.S)),
     "no ssd:System element"),
    ("source outside", _ssd(lambda d: re.sub(rb'source="[^"]*"', b'source="../../x.fmu"', d, count=1)),
     "leaves the package"),
    ("no source", _ssd(lambda d: re.sub(rb' source="[^"]*"', b"", d, count=1)), ".source: missing"),
    ("Real text", _ssd(lambda d: re.sub(rb'<ssv:Real value="[^"]*"', b'<ssv:Real value="fast"', d, count=1)),
     "Parameter 'speed': expected a number, got 'fast'"),
    ("Integer 1.5", _ssd(lambda d: re.sub(rb'<ssv:Integer value="[^"]*"', b'<ssv:Integer value="1.5"', d, count=1)),
     "expected an integer"),
    ("outputInterval nan", _ssd(lambda d: re.sub(rb'outputInterval="[^"]*"', b'outputInterval="nan"', d)),
     "vbi:Coupling.outputInterval: expected a finite number, got 'nan'"),
    ("outputInterval twice", _ssd(lambda d: d.replace(b"<vbi:Coupling ", b'<vbi:Coupling outputInterval="1" ', 1)),
     "duplicate attribute"),
    ("connections disagree", _ssd(lambda d: re.sub(rb'endConnector="[^"]*"', b'endConnector="contact[9].x"', d,
                                                   count=1)), "disagree"),
])
def test_damaged_ssp_packages(built, tmp_path, label, edit, needle):
    package = rewrite(built.ssp, tmp_path / "damaged.ssp", edit)
    refused(cli("run", package, "--out", tmp_path / "out", "--no-plot", "-q"), package, needle)
    assert not (tmp_path.parent / "vbi_found_escape.txt").exists()


def test_an_ssp_package_with_a_wrong_guid_names_the_package(built, tmp_path):
    bad = rewrite(built.bridge, tmp_path / "inner.fmu",
                  md_edit(lambda d: re.sub(rb'guid="[^"]*"', b'guid="{00000000-0000-0000-0000-000000000000}"', d)))
    package = rewrite(built.ssp, tmp_path / "guid.ssp",
                      _only(lambda n: n == "resources/bridge.fmu", lambda n, d: [(n, bad.read_bytes())]))
    o = cli("run", package, "--out", tmp_path / "out", "--no-plot", "-q")
    assert o.code == 1 and package.name in o.err and "fmi2Instantiate" in o.err, o.err
    with zipfile.ZipFile(package) as z:
        assert "resources/bridge.fmu" in z.namelist()
