"""Build self-contained pythonfmu FMUs with a complete ``modelDescription.xml``.

pythonfmu 0.7.0 writes no units and leaves ``ModelStructure/InitialUnknowns`` empty.
This module builds the FMU with pythonfmu, then rewrites its model description from
the FMU's port table (:mod:`orchestrator.fmu_ports`): unit definitions, per-variable
units and descriptions, output dependencies (direct feedthrough), initial unknowns and
a default experiment. Everything the slave runs (its script, the runtime modules it
imports and its data files) travels inside the FMU under ``resources/``.
"""

from __future__ import annotations

import shutil
import sys
import tempfile
import zipfile
from dataclasses import dataclass
from pathlib import Path
from typing import Mapping, Sequence
from xml.dom.minidom import parseString
from xml.etree import ElementTree as ET

from orchestrator import fmu_ports
from orchestrator.errors import ScenarioError
from orchestrator.fmu_ports import Port

#: SI base-unit exponents of every unit our ports use (FMI 2.0 BaseUnit attributes).
UNIT_BASES: dict[str, dict[str, int]] = {
    "1": {},
    "m": {"m": 1},
    "m/s": {"m": 1, "s": -1},
    "m/s2": {"m": 1, "s": -2},
    "s": {"s": 1},
    "kg": {"kg": 1},
    "kg.m2": {"kg": 1, "m": 2},
    "N": {"kg": 1, "m": 1, "s": -2},
    "N/s": {"kg": 1, "m": 1, "s": -3},
    "N.m": {"kg": 1, "m": 2, "s": -2},
    "N/m": {"kg": 1, "s": -2},
    "N.s/m": {"kg": 1, "s": -1},
    "N.m2": {"kg": 1, "m": 3, "s": -2},
    "kg/m": {"kg": 1, "m": -1},
    "rad": {"rad": 1},
    "rad/s": {"rad": 1, "s": -1},
    "rad/s2": {"rad": 1, "s": -2},
    "Hz": {"s": -1},
}


@dataclass(frozen=True)
class DefaultExperiment:
    start_time: float = 0.0
    stop_time: float = 1.0
    step_size: float = 1e-3


def build_fmu(
    slave_script: Path,
    dest: Path,
    ports: Sequence[Port],
    runtime: Sequence[Path] = (),
    data_files: Mapping[str, bytes] | None = None,
    description: str = "",
    default_experiment: DefaultExperiment | None = None,
) -> Path:
    """Build an FMI 2.0 co-simulation FMU.

    Parameters
    ----------
    slave_script : Path
        Python file holding exactly one concrete ``Fmi2Slave`` subclass (its class
        name is the model identifier).
    dest : Path
        Output ``.fmu`` file, or a folder to write ``<ModelIdentifier>.fmu`` into.
    ports : sequence of Port
        The variables, in the order the slave registers them.
    runtime : sequence of Path
        Modules or packages the slave imports, copied next to the script.
        :mod:`orchestrator.fmu_ports` is always added.
    data_files : mapping of str to bytes
        Extra files for ``resources/`` (model data), by file name.
    description, default_experiment
        Written into the model description.

    Returns
    -------
    Path
        The written FMU file.
    """
    from pythonfmu.builder import FmuBuilder

    dest = Path(dest)
    unknown_units = sorted({p.unit for p in ports if p.unit not in UNIT_BASES})
    if unknown_units:
        raise ScenarioError(f"ports use units without a definition: {unknown_units}; "
                            f"known units are {sorted(UNIT_BASES)}")
    names = [p.name for p in ports]
    if len(set(names)) != len(names):
        raise ScenarioError(f"port names are not unique: {sorted({n for n in names if names.count(n) > 1})}")

    with tempfile.TemporaryDirectory(prefix="vbi_fmu_") as tmp:
        tmp = Path(tmp)
        src = tmp / "src"
        src.mkdir()
        script = src / slave_script.name
        shutil.copy2(slave_script, script)
        extras = [Path(fmu_ports.__file__), *map(Path, runtime)]
        project_files = []
        for item in extras:
            target = src / item.name
            if item.is_dir():
                shutil.copytree(item, target, ignore=shutil.ignore_patterns("__pycache__", "*.pyc"))
            else:
                shutil.copy2(item, target)
            project_files.append(target)
        fmu_ports.write_ports(str(src / fmu_ports.PORTS_FILE), ports)
        project_files.append(src / fmu_ports.PORTS_FILE)
        for fname, blob in (data_files or {}).items():
            (src / fname).write_bytes(blob)
            project_files.append(src / fname)

        raw_dir = tmp / "raw"
        raw_dir.mkdir()
        saved_path = list(sys.path)
        saved_modules = set(sys.modules)
        try:
            raw = FmuBuilder.build_FMU(
                script, dest=raw_dir, project_files=project_files,
                canGetAndSetFMUstate=True, canSerializeFMUstate=True,
            )
        finally:
            sys.path[:] = saved_path
            for name in set(sys.modules) - saved_modules:
                mod = sys.modules.get(name)
                if getattr(mod, "__file__", None) and str(tmp) in str(mod.__file__):
                    del sys.modules[name]
        raw = Path(raw)
        target = dest / raw.name if (dest.is_dir() or dest.suffix != ".fmu") else dest
        target.parent.mkdir(parents=True, exist_ok=True)
        _rewrite(raw, target, ports, description, default_experiment)
    return target


def _rewrite(raw: Path, target: Path, ports: Sequence[Port], description: str,
             default_experiment: DefaultExperiment | None) -> None:
    with zipfile.ZipFile(raw) as zin:
        xml = zin.read("modelDescription.xml")
        root = ET.fromstring(xml)
        for el in root.iter():  # drop pythonfmu's indentation so the output pretty-prints cleanly
            el.text = None
            el.tail = None
        _complete_model_description(root, ports, description, default_experiment)
        text = parseString(ET.tostring(root, encoding="UTF-8")).toprettyxml(indent="  ", encoding="UTF-8")
        tmp_target = target.with_suffix(".fmu.part")
        with zipfile.ZipFile(tmp_target, "w", zipfile.ZIP_DEFLATED) as zout:
            for info in zin.infolist():
                if info.filename == "modelDescription.xml":
                    continue
                zout.writestr(info, zin.read(info.filename))
            zout.writestr("modelDescription.xml", text)
    tmp_target.replace(target)


def _complete_model_description(root: ET.Element, ports: Sequence[Port], description: str,
                                default_experiment: DefaultExperiment | None) -> None:
    from orchestrator import __version__

    root.set("generationTool", f"vbi-cosim {__version__} (PythonFMU 0.7.0)")
    if description:
        root.set("description", description)

    variables = root.find("ModelVariables")
    svs = variables.findall("ScalarVariable")
    by_name = {p.name: p for p in ports}
    if [sv.get("name") for sv in svs] != [p.name for p in ports]:
        raise RuntimeError("the slave registered other variables than its port table lists")
    index = {sv.get("name"): i + 1 for i, sv in enumerate(svs)}
    for sv in svs:
        port = by_name[sv.get("name")]
        if port.description:
            sv.set("description", port.description)
        typed = sv.find(port.type)
        if port.type == "Real" and port.unit != "1":
            typed.set("unit", port.unit)

    # UnitDefinitions goes right after the CoSimulation element (FMI 2.0 schema order).
    used = sorted({p.unit for p in ports if p.type == "Real" and p.unit != "1"})
    for old in root.findall("UnitDefinitions"):
        root.remove(old)
    if used:
        units = ET.Element("UnitDefinitions")
        for u in used:
            unit = ET.SubElement(units, "Unit", name=u)
            ET.SubElement(unit, "BaseUnit", {k: str(v) for k, v in UNIT_BASES[u].items()})
        children = list(root)
        pos = children.index(root.find("CoSimulation")) + 1
        root.insert(pos, units)

    for old in root.findall("DefaultExperiment"):
        root.remove(old)
    if default_experiment is not None:
        de = ET.Element("DefaultExperiment", startTime=repr(default_experiment.start_time),
                        stopTime=repr(default_experiment.stop_time),
                        stepSize=repr(default_experiment.step_size))
        children = list(root)
        root.insert(children.index(variables), de)

    structure = root.find("ModelStructure")
    root.remove(structure)
    structure = ET.SubElement(root, "ModelStructure")
    outputs = [p for p in ports if p.causality == "output"]
    if outputs:
        for element in ("Outputs", "InitialUnknowns"):
            node = ET.SubElement(structure, element)
            for p in outputs:
                deps = []
                wanted = p.depends_on
                if element == "InitialUnknowns" and p.initial_depends_on is not None:
                    wanted = p.initial_depends_on
                for d in wanted:
                    if d not in index:
                        raise RuntimeError(f"output {p.name} depends on unknown variable {d}")
                    deps.append(str(index[d]))
                ET.SubElement(node, "Unknown", index=str(index[p.name]), dependencies=" ".join(deps))
