"""The one OpenSees domain of a process, and running a model file in it.

OpenSees (and OpenSeesPy) keeps a single model domain per process: two models built
in one process overwrite each other. Whoever builds a model here claims the domain
first (:func:`claim_domain`), names itself (an FMU instance, the builder reading a
model file) and releases it when done; a second claimant gets :class:`DomainBusy`
with the name of the owner. The record lives in one module object of ``sys.modules``
so that every copy of these kernels in the process (one per unzipped FMU) shares it.

A model file is run like ``python bridge_model.py``: top to bottom, in a fresh
namespace, after ``ops.wipe()``; what it leaves in its namespace (``paths``,
``vertical_dof``, ``units``) says how vbi-cosim couples to it.
"""

from __future__ import annotations

import gc
import runpy
import sys
import types
import weakref
from typing import Any

_REGISTRY_NAME = "_vbi_opensees_domain"


class DomainBusy(RuntimeError):
    """The process's OpenSees domain is owned by someone else."""


def _registry() -> types.ModuleType:
    reg = sys.modules.get(_REGISTRY_NAME)
    if reg is None:
        reg = types.ModuleType(_REGISTRY_NAME, "owner of this process's OpenSees domain (vbi-cosim)")
        reg.owner = None        # (weakref to the owner object, description)
        sys.modules[_REGISTRY_NAME] = reg
    return reg


def domain_owner() -> str | None:
    """Who owns the domain now (a description), or None when it is free.

    An owner that no longer exists does not count (:func:`claim_domain` also collects
    an owner that only a reference cycle keeps).
    """
    reg = _registry()
    if reg.owner is None:
        return None
    ref, what = reg.owner
    if ref() is None:
        reg.owner = None
        return None
    return what


def claim_domain(owner: Any, what: str) -> None:
    """Make ``owner`` (any object; held weakly) the owner of the process's OpenSees domain.

    Raises
    ------
    DomainBusy
        Another live object owns it.
    """
    reg = _registry()
    current = domain_owner()
    if current is not None and reg.owner[0]() is not owner:
        gc.collect()            # an instance freed but still held by a reference cycle
        current = domain_owner()
    if current is not None and reg.owner[0]() is not owner:
        raise DomainBusy(f"OpenSees keeps one model domain per process and it is in use by {current}; "
                         f"{what} cannot have it: run one OpenSees bridge per process (one FMU instance at a "
                         f"time), or free the other instance first")
    reg.owner = (weakref.ref(owner), what)


def release_domain(owner: Any) -> None:
    """Give the domain back if ``owner`` holds it (safe to call when it does not)."""
    reg = _registry()
    if reg.owner is not None and reg.owner[0]() is owner:
        reg.owner = None


def run_model_file(path: str) -> dict:
    """Run an OpenSeesPy model file in a wiped domain; its namespace.

    The caller must own the domain. Exceptions of the file propagate unchanged.
    """
    import openseespy.opensees as ops

    ops.wipe()
    return runpy.run_path(str(path), run_name="__opensees_model__")
