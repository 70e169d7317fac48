"""C translation units compiled once per test session, for the tests that compile the same
sources with the same flags (the FMI wrapper into every C unit test and into each FMU library,
a model's sources for the host and the MinGW-w64 check, the C hosts of several files).

An object is keyed by the compiler, its flags and the translation unit as the preprocessor
gives it (``cc FLAGS -I... -E source``: the source and every header it includes, with their
paths), so a changed file or flag compiles again and nothing else does. The objects live in a
folder of the session (beside the pytest-xdist workers' own temporary folders, so the workers
share it; pytest removes old ones); a file lock per object keeps two workers from compiling it
at once. A compile that fails (``-Werror``: any warning) leaves no object and raises with the
compiler's output, every time it is asked for.
"""

from __future__ import annotations

import fcntl
import hashlib
import os
import subprocess
from collections.abc import Sequence
from pathlib import Path

#: The C unit tests' flags (tests/native/c), and those of their host objects: position-independent,
#: so that the test programs and an FMU library link the same objects (MinGW-w64 takes FLAGS: all
#: Windows code is position-independent, and it warns about -fPIC).
FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic")
PIC_FLAGS = (*FLAGS, "-fPIC")


def session_folder(tmp_path_factory) -> Path:
    """The session's object folder (shared by its pytest-xdist workers: tests/session_dirs.py)."""
    from tests.session_dirs import session_folder as shared

    return shared(tmp_path_factory, "c-objects")


class CompileError(AssertionError):
    """The compiler refused a translation unit (its output is the message)."""


def _run(cmd: Sequence[str]) -> subprocess.CompletedProcess:
    return subprocess.run(list(map(str, cmd)), capture_output=True, timeout=300)


def compile_object(cc: str, flags: Sequence[str], includes: Sequence[Path | str], source: Path | str,
                   folder: Path) -> Path:
    """``source`` compiled with ``cc flags -I includes -c`` into ``folder`` (once per content)."""
    args = [*flags, *(f"-I{i}" for i in includes)]
    pre = _run([cc, *args, "-E", source])
    if pre.returncode != 0:
        raise CompileError(f"{cc} -E {source}:\n{pre.stderr.decode(errors='replace')}")
    key = hashlib.sha256("\0".join([os.path.realpath(cc), *flags]).encode() + b"\0" + pre.stdout).hexdigest()[:24]
    obj = folder / f"{Path(source).stem}-{key}.o"
    with open(folder / f".{obj.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not obj.is_file():
            tmp = obj.with_name(f".{obj.name}.{os.getpid()}.tmp")
            done = _run([cc, *args, "-c", source, "-o", tmp])
            if done.returncode != 0:
                tmp.unlink(missing_ok=True)
                raise CompileError(f"{cc} {' '.join(args)} -c {source}:\n{done.stderr.decode(errors='replace')}")
            os.replace(tmp, obj)
    return obj


def compile_objects(cc: str, flags: Sequence[str], includes: Sequence[Path | str], sources: Sequence[Path | str],
                    folder: Path) -> list[Path]:
    return [compile_object(cc, flags, includes, s, folder) for s in sources]


def link(cc: str, objects: Sequence[Path], out: Path, flags: Sequence[str] = (), libs: Sequence[str] = ("-lm",)
         ) -> Path:
    """``cc flags objects -o out libs``."""
    done = _run([cc, *flags, *objects, "-o", out, *libs])
    if done.returncode != 0:
        raise CompileError(f"linking {out.name}:\n{done.stderr.decode(errors='replace')}")
    return out


#: The C hosts' flags (tests/native/native_host.c, cosim_host.c) and the FMI 2.0 headers they include.
C_HOST_FLAGS = ("-std=c99", "-O2", "-Wall", "-Wextra", "-Werror")
FMI2_HEADERS = Path(__file__).resolve().parents[2] / "vbi_common" / "native" / "fmi2"


def host_program(cc: str, source: Path, tmp_path_factory, libs: Sequence[str] = ("-ldl", "-lpthread", "-lm")
                 ) -> Path:
    """A C host program (one source over the FMI 2.0 headers) compiled and linked once per session."""
    folder = session_folder(tmp_path_factory)
    obj = compile_object(cc, C_HOST_FLAGS, [FMI2_HEADERS], source, folder)
    exe = obj.with_suffix("")
    with open(folder / f".{exe.name}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        if not exe.is_file():
            tmp = exe.with_name(f".{exe.name}.{os.getpid()}.tmp")
            link(cc, [obj], tmp, libs=libs)
            os.replace(tmp, exe)
    return exe
