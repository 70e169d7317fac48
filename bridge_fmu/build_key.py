"""The bridge FMU's cache key: cheap to compute, so that a cached FMU is found without
importing the FE assembly or the eigensolver (scipy)."""

from __future__ import annotations

import hashlib
from collections.abc import Sequence
from pathlib import Path

from bridge_fmu.spec.bridge import BridgeSpec
from vbi_common.packaging.cache_key import build_digest

HERE = Path(__file__).resolve().parent


def bridge_build_key(spec: BridgeSpec, contact_paths: Sequence[int] | None = None, backend: str = "native",
                     compliance: bool = False) -> str:
    """A text that changes whenever the built FMU would change (for content-hash caching).

    Covers the backend actually used and every file that goes into that FMU (for
    ``native``: the C sources of bridge_fmu/native and of the wrapper, its build code),
    and the build option ``compliance`` of :func:`bridge_fmu.build.build_bridge_fmu`
    (only when set, so the keys of FMUs without it are unchanged).
    """
    from bridge_fmu.routes.modal.native_fmu import native_key_files, resolve_backend

    backend = resolve_backend(backend, spec.route)
    builder = [HERE, *native_key_files()] if backend == "native" else [HERE]
    parts = [repr(spec), repr(tuple(contact_paths or spec.contact_paths or (1,))), f"backend={backend}",
             build_digest(builder)]
    if compliance:
        parts.append("compliance=True")
    for f in (spec.mass_matrix, spec.stiffness_matrix, spec.dofs, spec.nodes, spec.model) + \
            (spec.imported.files() if spec.imported is not None else ()):
        if f is not None:
            parts.append(hashlib.sha256(Path(f).read_bytes()).hexdigest())
    return "\n".join(parts)
