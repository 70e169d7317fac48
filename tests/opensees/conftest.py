"""OpenSees tests need the optional extra ``opensees`` (openseespy, and libblas3 liblapack3)."""

import pytest


def _missing() -> str | None:
    try:
        import openseespy.opensees  # noqa: F401
    except (ImportError, RuntimeError) as exc:   # RuntimeError: the Debian BLAS/LAPACK libraries are missing
        return f"needs openseespy (pip install 'vbi-cosim[opensees]' and apt-get install libblas3 liblapack3): {exc}"
    return None


def pytest_collection_modifyitems(config, items):
    reason = _missing()
    if reason is None:
        return
    skip = pytest.mark.skip(reason=reason)
    for item in items:
        if "tests/opensees" in str(item.fspath).replace("\\", "/") or "h_opensees" in item.nodeid:
            item.add_marker(skip)
