"""Compile a native FMU model together with the FMI 2.0 wrapper into a shared library.

A model folder (``bridge_fmu/native``, ``vehicle_fmu/native``) holds its C files, in
subfolders if it likes, and a manifest ``native.json`` that names them relative to it::

    {"model_identifier": "VbiVehicle",
     "sources": ["core/vv_data.c", ..., "fmi/vehicle_model.c"],
     "headers": ["core/vehicle_core.h", ..., "fmi/vehicle_model.h"]}

Every FMU is built from two parts of ``vbi_common/native``, then the model's files:

- ``fmi2/``: the FMI 2.0 wrapper (every entry point, the state machine, the model API
  ``vbi_model.h``) and the FMI 2.0 standard headers;
- ``data/``: what the models' data readers share: the resource file reader
  (``vbi_resource.c``) and the little-endian byte reader (``vbi_bytes.h``).

An FMU's ``sources/`` folder is flat (vbi_common.packaging.native), so every file name
is unique across the parts and the C files include each other by name; the compiler gets
one ``-I`` per folder that holds a header. The library is
``<folder>/_build/<platform>/<model_identifier>.so`` (FMI 2.0 platform names:
``linux64``, ``darwin64``), built with::

    cc -std=c99 -O2 -Wall -Wextra -fPIC -fvisibility=hidden -shared -I fmi2 -I data -I <folder>/... ... -lm

``setup.py`` loads this file by path at ``pip install`` time (so it imports only the
standard library); the FMU builders call :func:`ensure_library`, which compiles when the
library is missing or older than a source.
"""

from __future__ import annotations

import json
import os
import platform
import shutil
import subprocess
import sys
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

WRAPPER_DIR = Path(__file__).resolve().parent / "fmi2"
WRAPPER_SOURCES = ("fmi2Functions.c", "vbi_instance.c", "vbi_fmustate.c")
WRAPPER_HEADERS = ("vbi_model.h", "vbi_instance.h", "fmi2Functions.h", "fmi2FunctionTypes.h", "fmi2TypesPlatform.h")
#: The data readers' shared code, compiled into every FMU with the wrapper.
DATA_DIR = Path(__file__).resolve().parent / "data"
DATA_SOURCES = ("vbi_resource.c",)
DATA_HEADERS = ("vbi_bytes.h", "vbi_resource.h")
MANIFEST = "native.json"
BUILD_DIR = "_build"
CFLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-fPIC", "-fvisibility=hidden")
LIBS = ("-lm",)
#: Environment variable that names the C compiler (else cc, gcc or clang on PATH).
COMPILER_ENV = "CC"


class NativeBuildError(RuntimeError):
    """The native library cannot be built here (no compiler, unsupported platform, compile error)."""


@dataclass(frozen=True)
class NativeModel:
    """A native model folder and what its library is made of.

    Attributes
    ----------
    folder : Path
    model_identifier : str
    sources : tuple of Path
        The wrapper's C files, the shared data readers', then the model's.
    headers : tuple of Path
        The wrapper's headers (FMI 2.0 standard headers included), the shared data
        readers', then the model's.
    """

    folder: Path
    model_identifier: str
    sources: tuple
    headers: tuple

    @property
    def files(self) -> tuple:
        """Every file that goes into the library (and into an FMU's ``sources/``)."""
        return self.sources + self.headers

    @property
    def include_dirs(self) -> tuple:
        """The folders that hold a header, in order of first appearance, then the model folder."""
        dirs = dict.fromkeys([*(h.parent for h in self.headers), self.folder])
        return tuple(dirs)


def read_manifest(folder: Path) -> NativeModel:
    """The model (or library) a folder's ``native.json`` describes.

    ``"fmi_wrapper": false`` marks a library that is not an FMU (the orchestrator's
    compiled co-simulation loop, which calls FMUs): it is built from the folder's own
    sources, with only the FMI 2.0 standard headers of the wrapper on the include path.
    """
    folder = Path(folder).resolve()
    with open(folder / MANIFEST, encoding="utf-8") as f:
        m = json.load(f)
    wrapped = m.get("fmi_wrapper", True)
    standard = tuple(h for h in WRAPPER_HEADERS if h.startswith("fmi2"))
    sources = (tuple(WRAPPER_DIR / s for s in WRAPPER_SOURCES) + tuple(DATA_DIR / s for s in DATA_SOURCES)
               if wrapped else ()) + tuple(folder / s for s in m["sources"])
    headers = (tuple(WRAPPER_DIR / h for h in WRAPPER_HEADERS) + tuple(DATA_DIR / h for h in DATA_HEADERS)
               if wrapped else tuple(WRAPPER_DIR / h for h in standard)) + tuple(
        folder / h for h in m.get("headers", ()))
    missing = [str(p) for p in sources + headers if not p.is_file()]
    if missing:
        raise NativeBuildError(f"{folder / MANIFEST} lists files that do not exist: {missing}")
    names = [p.name for p in sources + headers]
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise NativeBuildError(f"{folder / MANIFEST}: an FMU's sources/ folder is flat, but these file names occur "
                               f"twice: {repeated}")
    return NativeModel(folder, str(m["model_identifier"]), sources, headers)


def platform_folder() -> str:
    """FMI 2.0 name of this platform's binaries folder."""
    bits = "64" if sys.maxsize > 2**32 else "32"
    system = platform.system()
    if system == "Linux":
        return "linux" + bits
    if system == "Darwin":
        return "darwin" + bits
    if system == "Windows":
        return "win" + bits
    raise NativeBuildError(f"no FMI 2.0 platform name for {system}")


def library_suffix() -> str:
    return {"Darwin": ".dylib", "Windows": ".dll"}.get(platform.system(), ".so")


def library_path(model: NativeModel) -> Path:
    return model.folder / BUILD_DIR / platform_folder() / (model.model_identifier + library_suffix())


def find_compiler() -> str | None:
    """The C compiler: $CC, else cc, gcc or clang on PATH; None if there is none."""
    for name in ([os.environ[COMPILER_ENV]] if os.environ.get(COMPILER_ENV) else []) + ["cc", "gcc", "clang"]:
        found = shutil.which(name.split()[0])
        if found:
            return found
    return None


def compile_command(model: NativeModel, out: Path, compiler: str, extra_flags: Sequence[str] = ()) -> list[str]:
    includes = [arg for d in model.include_dirs for arg in ("-I", str(d))]
    return [compiler, *CFLAGS, *extra_flags, "-shared", *includes, *map(str, model.sources), "-o", str(out), *LIBS]


def compile_library(model: NativeModel, out: Path | None = None, extra_flags: Sequence[str] = (),
                    compiler: str | None = None) -> Path:
    """Compile the model's library into ``out`` (default :func:`library_path`); atomic replace.

    Raises
    ------
    NativeBuildError
        No C compiler, a platform without a build recipe, or the compiler failed
        (its output is in the message).
    """
    if platform.system() == "Windows":
        raise NativeBuildError("building native FMUs on Windows is not supported by this script; compile the "
                               "FMU's sources/ with your toolchain")
    compiler = compiler or find_compiler()
    if compiler is None:
        raise NativeBuildError("no C compiler found (set $CC or install cc/gcc/clang)")
    out = Path(out) if out is not None else library_path(model)
    out.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{model.model_identifier}.", suffix=library_suffix(), dir=out.parent)
    os.close(fd)
    try:
        proc = subprocess.run(compile_command(model, Path(tmp), compiler, extra_flags), capture_output=True,
                              text=True, timeout=300)
        if proc.returncode != 0:
            raise NativeBuildError(f"compiling {model.model_identifier} failed:\n{proc.stdout}{proc.stderr}")
        os.replace(tmp, out)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return out


def is_up_to_date(model: NativeModel, lib: Path | None = None) -> bool:
    lib = lib or library_path(model)
    if not lib.is_file():
        return False
    built = lib.stat().st_mtime
    return all(f.stat().st_mtime <= built for f in model.files + (model.folder / MANIFEST, Path(__file__)))


def ensure_library(model: NativeModel) -> Path:
    """The model's library, compiled first if it is missing or older than a source."""
    lib = library_path(model)
    if not is_up_to_date(model, lib):
        compile_library(model, lib)
    return lib


def main(argv: Sequence[str]) -> int:
    """``python build_native.py FOLDER...``: compile each model folder (used by setup.py)."""
    status = 0
    for folder in argv:
        try:
            print(compile_library(read_manifest(Path(folder))))
        except (NativeBuildError, OSError) as exc:
            print(f"{folder}: {exc}", file=sys.stderr)
            status = 1
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
