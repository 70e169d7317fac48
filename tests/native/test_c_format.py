"""Every C file of the repository is formatted as the root ``.clang-format`` says: one brace
style (a function's brace on its own line, every other at the end of its line), 4 spaces,
120 columns, no one-line ifs. ``clang-format --dry-run --Werror`` must find nothing to change.

The files ``.clang-format-ignore`` lists (the FMI 2.0 standard headers) stay as published.
clang-format comes from the ``test`` extra, pinned to one major version (pyproject.toml),
because another major version formats some constructs differently.
"""

from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
#: The major version pinned in pyproject.toml's test extra.
MAJOR = 19
#: Folders that hold no C sources of ours (build output, caches, virtual environments).
SKIP_PARTS = {".git", "_build", "build", "dist", "fmus", "__pycache__", ".venv", "venv", "node_modules"}


def ignored() -> set[Path]:
    lines = (ROOT / ".clang-format-ignore").read_text(encoding="utf-8").splitlines()
    return {(ROOT / line.strip()).resolve() for line in lines if line.strip() and not line.startswith("#")}


def c_files() -> list[Path]:
    skip = ignored()
    return sorted(p for p in ROOT.rglob("*.[ch]")
                  if not SKIP_PARTS & set(p.relative_to(ROOT).parts) and p.resolve() not in skip)


@pytest.fixture(scope="module")
def clang_format() -> str:
    exe = shutil.which("clang-format")
    if exe is None:
        pytest.skip(f"clang-format is not installed (pip install 'clang-format=={MAJOR}.*', in the test extra)")
    version = subprocess.run([exe, "--version"], capture_output=True, text=True, check=True).stdout
    found = re.search(r"version (\d+)\.", version)
    if not found or int(found.group(1)) != MAJOR:
        pytest.skip(f"clang-format {found.group(1) if found else '?'} found, the format is pinned to {MAJOR} "
                    f"(pip install 'clang-format=={MAJOR}.*')")
    return exe


def test_the_files_to_check_are_found():
    files = {p.relative_to(ROOT).as_posix() for p in c_files()}
    assert {"vbi_common/native/fmi2/fmi2Functions.c", "vehicle_fmu/native/core/vv_data.c",
            "tests/native/host_common.h"} <= files
    assert "vbi_common/native/fmi2/fmi2FunctionTypes.h" not in files


def test_every_c_file_is_clang_formatted(clang_format):
    proc = subprocess.run([clang_format, "--dry-run", "--Werror", *map(str, c_files())], cwd=ROOT,
                          capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, ("run clang-format -i on these files (the style is .clang-format):\n"
                                  + "\n".join(sorted({line.split(":")[0] for line in proc.stderr.splitlines()
                                                      if ": error:" in line})))
