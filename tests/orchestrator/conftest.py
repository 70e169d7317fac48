"""Test FMUs built once per session into a temporary folder."""

import pytest

from tests.orchestrator import fmus


@pytest.fixture(scope="session")
def fmu_dir(tmp_path_factory):
    return tmp_path_factory.mktemp("orch_fmus")


@pytest.fixture(scope="session")
def mass_fmu(fmu_dir):
    return fmus.build_mass(fmu_dir / "mass")


@pytest.fixture(scope="session")
def spring_mass_fmu(fmu_dir):
    return fmus.build_spring_mass(fmu_dir / "spring_mass")


@pytest.fixture(scope="session")
def fail_fmu(fmu_dir):
    return fmus.build_fail(fmu_dir / "fail")


@pytest.fixture(scope="session")
def gain_fmu(fmu_dir):
    return fmus.build_gain(fmu_dir / "gain")
