"""Folders shared by every process of one test session: what several test files build alike (compiled
C objects, the FMUs of the scenario files) is built once for the session, not once per file or worker.

pytest-xdist gives each worker ``<session folder>/popen-gwN`` as its temporary folder; the folder here
is beside those (in the session folder, which pytest removes with its old ones), the worker's own one
without xdist. Whatever is written there must be written atomically (``os.replace``) or under a lock:
two workers may build the same thing at once.
"""

from __future__ import annotations

import os
from pathlib import Path


def session_folder(tmp_path_factory, name: str) -> Path:
    """``<session folder>/<name>``, made if missing."""
    base = tmp_path_factory.getbasetemp()
    if os.environ.get("PYTEST_XDIST_WORKER"):
        base = base.parent
    folder = base / name
    folder.mkdir(exist_ok=True)
    return folder
