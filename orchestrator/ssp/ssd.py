"""The SSP 1.0 namespaces, and typed reading of a SystemStructure.ssd's elements.

:class:`SsdReader` reads attributes, numbers and parameter values of one package's
``SystemStructure.ssd``, collecting every problem with the element and attribute it is
about; :func:`source_in_package` resolves a Component's ``source`` to an entry of the
package and refuses anything outside it. :mod:`orchestrator.ssp.package` writes and
reads packages with them.
"""

from __future__ import annotations

import math
import re
from pathlib import Path
from xml.etree import ElementTree as ET

from vbi_common.errors import ProblemCollector

SSD = "http://ssp-standard.org/SSP1/SystemStructureDescription"
SSC = "http://ssp-standard.org/SSP1/SystemStructureCommon"
SSV = "http://ssp-standard.org/SSP1/SystemStructureParameterValues"
OSP = "http://opensimulationplatform.com/SSP/OSPAnnotations"
VBI = "https://github.com/vbi-cosim/ssp/1.0"
NS = {"ssd": SSD, "ssc": SSC, "ssv": SSV, "osp": OSP, "vbi": VBI}
for _prefix, _uri in NS.items():
    ET.register_namespace(_prefix, _uri)


def qname(prefix: str, tag: str) -> str:
    return f"{{{NS[prefix]}}}{tag}"


class SsdReader:
    """Typed reading of the SystemStructure.ssd of one package; every problem names the element and
    attribute (``DefaultExperiment.stopTime``, ``Component 'bridge'.source``) and the package."""

    def __init__(self, path: Path):
        self.path = path
        self.problems = ProblemCollector(path)

    def number(self, text: str | None, key: str, default=None, kind=float, positive: bool = False,
               lo: float | None = None, hi: float | None = None):
        if text is None:
            if default is None:
                self.problems.add(key, "missing: expected a number")
            return default
        try:
            value = kind(text.strip())
        except ValueError:
            self.problems.add(key, f"expected {'an integer' if kind is int else 'a number'}, got {text!r}")
            return default
        if kind is float and not math.isfinite(value):
            self.problems.add(key, f"expected a finite number, got {text!r}")
            return default
        if positive and not value > 0:
            self.problems.add(key, f"expected a number > 0, got {text!r}")
            return default
        if (lo is not None and value < lo) or (hi is not None and value > hi):
            self.problems.add(key, f"expected {'an integer' if kind is int else 'a number'} in {lo}..{hi}, "
                                   f"got {text!r}")
            return default
        return value

    def attribute(self, el: ET.Element, name: str, key: str) -> str | None:
        value = el.get(name)
        if value is None or not value.strip():
            self.problems.add(f"{key}.{name}", "missing: a required attribute")
            return None
        return value

    def parameter_value(self, p: ET.Element, key: str):
        for vtype in ("Real", "Integer", "Boolean", "String"):
            el = p.find(f"ssv:{vtype}", NS)
            if el is None:
                continue
            text = el.get("value")
            if text is None:
                self.problems.add(key, f"ssv:{vtype} has no value attribute")
                return None
            if vtype == "Real":
                return self.number(text, key, math.nan)
            if vtype == "Integer":
                return self.number(text, key, 0, int)
            if vtype == "Boolean":
                if text not in ("true", "false", "1", "0"):
                    self.problems.add(key, f"expected true, false, 1 or 0, got {text!r}")
                return text in ("true", "1")
            return text
        self.problems.add(key, "has no Real, Integer, Boolean or String value")
        return None


def source_in_package(reader: SsdReader, source: str, names: set[str], key: str) -> str | None:
    """The package entry a Component's ``source`` names; a problem for anything outside the package."""
    if re.match(r"^[A-Za-z][A-Za-z0-9+.-]*:", source):
        reader.problems.add(key, f"{source!r} is a URI; expected a path inside the package, e.g. "
                                 "resources/bridge.fmu")
        return None
    parts = source.split("/")
    if source.startswith("/") or "\\" in source or ".." in parts:
        reader.problems.add(key, f"{source!r} leaves the package; expected a path inside it, e.g. "
                                 "resources/bridge.fmu")
        return None
    entry = "/".join(x for x in parts if x not in ("", "."))
    if entry not in names:
        have = sorted(n for n in names if n.endswith(".fmu"))
        reader.problems.add(key, f"{source!r} is not a file in the package; expected one of {have}")
        return None
    return entry
