"""Install-time compile of the native FMU libraries; everything else is in pyproject.toml.

``pip install -e .`` (and a wheel build) runs ``build_py``; after it, every model folder
with a ``native.json`` manifest (``bridge_fmu/native``, ``vehicle_fmu/native``) is
compiled with the FMI 2.0 wrapper by ``vbi_common/native/build_native.py`` into
``<folder>/_build/<platform>/<ModelIdentifier>.so`` (for a wheel also copied into the
build tree). Without a C compiler the install still succeeds: the missing library is
reported here, and ``vbi`` says once that it falls back to the Python backend (for the
co-simulation loop of ``orchestrator/cosim/native``: to the reference loop).
"""

import importlib.util
import shutil
import sys
from pathlib import Path

from setuptools import setup
from setuptools.command.build_py import build_py

ROOT = Path(__file__).resolve().parent


def _builder():
    path = ROOT / "vbi_common" / "native" / "build_native.py"
    spec = importlib.util.spec_from_file_location("_vbi_build_native", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


class BuildPyWithNative(build_py):
    """build_py, then the native libraries (a failure to compile is reported, not fatal)."""

    def run(self):
        super().run()
        builder = _builder()
        # FMU models (bridge_fmu/native, vehicle_fmu/native) and the orchestrator's compiled
        # co-simulation loop (orchestrator/cosim/native, "fmi_wrapper": false)
        manifests = [*ROOT.glob(f"*/native/{builder.MANIFEST}"), *ROOT.glob(f"*/*/native/{builder.MANIFEST}")]
        for manifest in sorted(manifests):
            try:
                model = builder.read_manifest(manifest.parent)
                lib = builder.compile_library(model)
            except (builder.NativeBuildError, OSError) as exc:
                reason = str(exc).strip().splitlines()[0] if str(exc).strip() else repr(exc)
                print(f"vbi-cosim: the native library of {manifest.parent.relative_to(ROOT)} was not built "
                      f"({reason}); vbi falls back to Python for it", file=sys.stderr)
                continue
            print(f"vbi-cosim: built {lib.relative_to(ROOT)}")
            if not getattr(self, "editable_mode", False):
                target = Path(self.build_lib) / lib.relative_to(ROOT)
                target.parent.mkdir(parents=True, exist_ok=True)
                shutil.copy2(lib, target)


setup(cmdclass={"build_py": BuildPyWithNative})
