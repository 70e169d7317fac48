"""FMUs built once per session for the interoperability tests (tier 3).

The folder is the session's (tests/session_dirs.py), shared by the pytest-xdist workers: the first
worker to ask builds a set under a file lock and writes its list; the others wait for it and read it.
"""

import fcntl
import json
from pathlib import Path

import pytest

from tests.session_dirs import session_folder

from .interop_fmus import BRIDGE_CONFIGS, VEHICLE_CONFIGS, build_bridge_config, build_vehicle_config


@pytest.fixture(scope="session")
def interop_dir(tmp_path_factory):
    return session_folder(tmp_path_factory, "interop_fmus")


def _built_once(folder: Path, name: str, build) -> dict[str, Path]:
    """``build()`` (name -> FMU path) made once for the session's folder: the lock's holder builds and
    writes ``<name>.json`` last, so a set is read only whole."""
    listing = folder / f"{name}.json"
    with open(folder / f".{name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not listing.is_file():
            listing.write_text(json.dumps({k: str(v) for k, v in build().items()}))
    return {k: Path(v) for k, v in json.loads(listing.read_text()).items()}


@pytest.fixture(scope="session")
def bridge_fmus(interop_dir):
    """Every bridge FMU configuration of :data:`BRIDGE_CONFIGS`, by name."""
    return _built_once(interop_dir, "bridge", lambda: {name: build_bridge_config(name, interop_dir / "bridge" / name)
                                                       for name in BRIDGE_CONFIGS})


@pytest.fixture(scope="session")
def vehicle_fmus(interop_dir):
    """Every vehicle FMU configuration of :data:`VEHICLE_CONFIGS`, by name."""
    return _built_once(interop_dir, "vehicle", lambda: {name: build_vehicle_config(name, interop_dir / "vehicle")
                                                        for name in VEHICLE_CONFIGS})


@pytest.fixture(scope="session")
def bridge_fmu(bridge_fmus):
    """The R2 beam, one contact, a midspan monitor, 10 modes."""
    return bridge_fmus["one_contact"]
