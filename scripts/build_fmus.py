"""Build the bridge and vehicle FMUs of a scenario file, for use in other tools.

    python scripts/build_fmus.py SCENARIO.toml -o OUT_DIR

Reads the ``[bridge]`` and ``[vehicle]`` tables (and ``[run] gravity``) of the
scenario, validates them like ``vbi run`` does, and writes ``OUT_DIR/VbiBridge.fmu``
(one contact per vehicle contact, on the vehicle's paths) and ``OUT_DIR/VbiVehicle.fmu``
(or only the bridge when the scenario has no ``[vehicle]``). Prints the coupling
table: which vehicle output goes to which bridge input and back.

Exit status 0 on success, 2 for a bad scenario (every problem listed, with its key).
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

from bridge_fmu.build import build_bridge_fmu
from bridge_fmu.spec.bridge import parse_bridge
from vbi_common.errors import ProblemCollector, ScenarioError
from vehicle_fmu.build import build_vehicle_fmu
from vehicle_fmu.spec.vehicle import parse_vehicle

#: Vehicle output -> bridge input, and bridge output -> vehicle input, per contact (INTERFACE.md).
VEHICLE_TO_BRIDGE = ("s", "v", "Fz")
BRIDGE_TO_VEHICLE = ("uz", "duz", "dduz")


def build_scenario_fmus(scenario: Path, out_dir: Path) -> dict:
    """Build the FMUs of ``scenario`` into ``out_dir``.

    Returns {"bridge": path, "vehicle": path or None, "contacts": n}."""
    scenario = Path(scenario)
    problems = ProblemCollector(scenario)
    try:
        data = tomllib.loads(scenario.read_text(encoding="utf-8"))
    except (OSError, tomllib.TOMLDecodeError) as exc:
        raise ScenarioError(f"cannot read the scenario: {exc}", scenario) from None
    if "bridge" not in data:
        raise ScenarioError("bridge: missing [bridge] table", scenario)
    gravity = data.get("run", {}).get("gravity", 9.81)
    bridge = parse_bridge(data["bridge"], problems, "bridge", scenario.parent)
    vehicle = None
    if "vehicle" in data:
        vehicle = parse_vehicle(data["vehicle"], problems, "vehicle", scenario.parent, gravity=gravity)
    problems.raise_if_any()
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    contact_paths = vehicle.contact_paths if vehicle is not None else None
    result = {"bridge": build_bridge_fmu(bridge, out_dir, contact_paths), "vehicle": None,
              "contacts": len(contact_paths or bridge.contact_paths or (1,))}
    if vehicle is not None:
        result["vehicle"] = build_vehicle_fmu(vehicle, out_dir / "VbiVehicle.fmu")
    return result


def coupling_table(n_contacts: int) -> list[tuple[str, str]]:
    """(source, target) pairs that couple the two FMUs, ``vehicle.contact[k].s -> bridge.contact[k].s`` etc."""
    pairs = []
    for k in range(1, n_contacts + 1):
        pairs += [(f"vehicle.contact[{k}].{p}", f"bridge.contact[{k}].{p}") for p in VEHICLE_TO_BRIDGE]
        pairs += [(f"bridge.contact[{k}].{p}", f"vehicle.contact[{k}].{p}") for p in BRIDGE_TO_VEHICLE]
    return pairs


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("scenario", type=Path)
    parser.add_argument("-o", "--out", type=Path, default=Path("."), help="output folder (default: .)")
    args = parser.parse_args(argv)
    try:
        built = build_scenario_fmus(args.scenario, args.out)
    except ScenarioError as exc:
        print(exc, file=sys.stderr)
        return 2
    print(f"bridge FMU:  {built['bridge']}")
    if built["vehicle"] is not None:
        print(f"vehicle FMU: {built['vehicle']}")
        print("connections:")
        for src, dst in coupling_table(built["contacts"]):
            print(f"  {src} -> {dst}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
