"""Port tables and builders of the orchestrator's test FMUs (sources in tests/fmu_sources/)."""

from __future__ import annotations

from pathlib import Path

from vbi_common.fmu_ports import Port
from vbi_common.packaging.pythonfmu_build import build_fmu

SOURCES = Path(__file__).resolve().parents[1] / "fmu_sources"


def _par(name, unit, start, description=""):
    return Port(name, "parameter", unit, description, variability="fixed", start=start)


MASS_PORTS = [
    Port("F", "input", "N", "force on the mass at t_n", start=0.0),
    Port("dF", "input", "N/s", "slope of F over the step", start=0.0),
    _par("m", "kg", 1.0), _par("k", "N/m", 1.0), _par("x0", "m", 0.0), _par("v0", "m/s", 0.0),
    Port("x", "output", "m", "displacement"),
    Port("v", "output", "m/s", "velocity"),
]

SPRING_MASS_PORTS = [
    Port("x", "input", "m", "displacement of the tie point at t_n", start=0.0),
    Port("dx", "input", "m/s", "slope of x over the step", start=0.0),
    _par("m", "kg", 1.0), _par("k", "N/m", 1.0), _par("kc", "N/m", 1.0),
    _par("x0", "m", 0.0), _par("v0", "m/s", 0.0),
    Port("x2", "output", "m", "displacement of the mass"),
    Port("F", "output", "N", "coupling spring force on the tie point", depends_on=("x",)),
]

FAIL_PORTS = [
    Port("u", "input", "N", "passed through to echo", start=0.0),
    _par("fail_at", "s", 0.5), _par("mode", "1", 0.0, "0: fmi2Discard, 1: NaN output, 2: fmi2Fatal"),
    Port("y", "output", "1", "the clock value t / (1 s)"),
    Port("echo", "output", "N", "u", depends_on=("u",)),
]

GAIN_PORTS = [
    Port("u", "input", "1", "input", start=0.0),
    _par("k", "1", 1.0, "gain"),
    Port("y", "output", "1", "k u", depends_on=("u",)),
    Port("t", "output", "s", "clock"),
]


def build_mass(dest: Path) -> Path:
    return build_fmu(SOURCES / "orch_mass_slave.py", dest, MASS_PORTS)


def build_spring_mass(dest: Path) -> Path:
    return build_fmu(SOURCES / "orch_spring_mass_slave.py", dest, SPRING_MASS_PORTS)


def build_fail(dest: Path) -> Path:
    return build_fmu(SOURCES / "orch_fail_slave.py", dest, FAIL_PORTS)


def build_gain(dest: Path) -> Path:
    return build_fmu(SOURCES / "gain_slave.py", dest, GAIN_PORTS)
