"""FMUs built once per session for the interoperability tests (tier 3)."""

import pytest

from .interop_fmus import BRIDGE_CONFIGS, VEHICLE_CONFIGS, build_bridge_config, build_vehicle_config


@pytest.fixture(scope="session")
def interop_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("interop_fmus")


@pytest.fixture(scope="session")
def bridge_fmus(interop_dir):
    """Every bridge FMU configuration of :data:`BRIDGE_CONFIGS`, by name."""
    return {name: build_bridge_config(name, interop_dir / "bridge" / name) for name in BRIDGE_CONFIGS}


@pytest.fixture(scope="session")
def vehicle_fmus(interop_dir):
    """Every vehicle FMU configuration of :data:`VEHICLE_CONFIGS`, by name."""
    return {name: build_vehicle_config(name, interop_dir / "vehicle") for name in VEHICLE_CONFIGS}


@pytest.fixture(scope="session")
def bridge_fmu(bridge_fmus):
    """The R2 beam, one contact, a midspan monitor, 10 modes."""
    return bridge_fmus["one_contact"]
