"""Importer tests need the optional extra ``fe`` (ansys-mapdl-reader, pyyeti)."""

import pytest


def pytest_collection_modifyitems(config, items):
    missing = []
    for mod, pkg in (("ansys.mapdl.reader", "ansys-mapdl-reader"), ("pyyeti", "pyyeti")):
        try:
            __import__(mod)
        except ImportError:
            missing.append(pkg)
    if not missing:
        return
    skip = pytest.mark.skip(reason=f"needs {', '.join(missing)} (pip install 'vbi-cosim[fe]')")
    for item in items:
        if "importers" in str(item.fspath):
            item.add_marker(skip)
