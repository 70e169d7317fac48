"""The vehicle numerics core (vehicle_fmu/native/core) compiled with a flat test shim and loaded with ctypes.

Test helper: lets the tests drive the C core step by step next to the Python
runtime, without the FMI layer in between.
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import shutil
import subprocess
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
NATIVE = ROOT / "vehicle_fmu" / "native"
CORE = NATIVE / "core"
#: The shared little-endian byte reader the core's data reader uses (vbi_bytes.h).
DATA = ROOT / "vbi_common" / "native" / "data"
SHIM = Path(__file__).resolve().parent / "vehicle_core_shim.c"
#: The numerics core: every source of the native model under core/ (not the FMI glue of fmi/).
CORE_SOURCES = tuple(f for f in json.loads((NATIVE / "native.json").read_text())["sources"] if f.startswith("core/"))
CFLAGS = ["-std=c99", "-O2", "-Wall", "-Wextra", "-Werror", "-pedantic", "-fPIC", "-shared", "-DVV_EXPORT_CORE"]

_LIB = None
_D = ctypes.POINTER(ctypes.c_double)


def compiler_available() -> bool:
    return shutil.which("gcc") is not None or shutil.which("cc") is not None


def _build() -> Path:
    sources = [NATIVE / f for f in CORE_SOURCES] + [SHIM]
    headers = [CORE / "vehicle_core.h", CORE / "vv_internal.h", CORE / "vv_reader.h", DATA / "vbi_bytes.h"]
    digest = hashlib.sha256(b"".join(p.read_bytes() for p in sources + headers)).hexdigest()[:16]
    out = Path(tempfile.gettempdir()) / f"vbi_vehicle_core_{digest}.so"
    if not out.exists():
        cc = shutil.which("gcc") or shutil.which("cc")
        tmp = out.with_suffix(".tmp.so")
        subprocess.run([cc, *CFLAGS, "-I", str(CORE), "-I", str(DATA), *map(str, sources), "-o", str(tmp), "-lm"],
                       check=True, capture_output=True, text=True)
        tmp.replace(out)
    return out


def lib() -> ctypes.CDLL:
    global _LIB
    if _LIB is None:
        L = ctypes.CDLL(str(_build()))
        L.shim_create.restype = ctypes.c_void_p
        L.shim_create.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_char_p, ctypes.c_size_t]
        L.shim_free.argtypes = [ctypes.c_void_p]
        L.shim_error.restype = ctypes.c_char_p
        L.shim_error.argtypes = [ctypes.c_void_p]
        L.shim_sizes.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_int)]
        L.shim_configure.argtypes = [ctypes.c_void_p, ctypes.c_longlong, ctypes.c_double, ctypes.c_double,
                                     ctypes.c_double]
        L.shim_profile.argtypes = [ctypes.c_void_p, _D, ctypes.c_size_t, _D, _D, _D]
        L.shim_initial.argtypes = [ctypes.c_void_p, _D, _D, _D]
        L.shim_step.argtypes = [ctypes.c_void_p, _D, _D, ctypes.c_double, ctypes.c_double, _D, _D, _D]
        L.shim_substeps.restype = ctypes.c_long
        L.shim_substeps.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_double]
        L.shim_outputs.argtypes = [ctypes.c_void_p, _D, _D, ctypes.c_double, ctypes.c_double, _D, _D, _D, _D]
        _LIB = L
    return _LIB


def _p(a: np.ndarray):
    return a.ctypes.data_as(_D)


class CoreError(RuntimeError):
    pass


class NativeVehicle:
    """One vehicle of the C core: configure, initial state, step, outputs (numpy in, numpy out)."""

    def __init__(self, blob: bytes):
        self.L = lib()
        err = ctypes.create_string_buffer(1024)
        self._blob = blob
        self.h = self.L.shim_create(blob, len(blob), err, 1024)
        if not self.h:
            raise CoreError(err.value.decode())
        sizes = (ctypes.c_int * 3)()
        self.L.shim_sizes(self.h, sizes)
        self.n, self.nc, self.ns = sizes

    def __del__(self):
        if getattr(self, "h", None):
            self.L.shim_free(self.h)
            self.h = None

    def _check(self, status):
        if status != 0:
            raise CoreError(self.L.shim_error(self.h).decode())

    def configure(self, seed: int, speed: float, start: float, acceleration: float = 0.0):
        self._check(self.L.shim_configure(self.h, seed, speed, start, acceleration))

    def profile(self, s):
        s = np.ascontiguousarray(s, dtype=float)
        r, d, c = np.empty_like(s), np.empty_like(s), np.empty_like(s)
        self.L.shim_profile(self.h, _p(s), s.size, _p(r), _p(d), _p(c))
        return r, d, c

    def initial_state(self, uz=None):
        uz = np.zeros(self.nc) if uz is None else np.ascontiguousarray(uz, dtype=float)
        x, xd = np.empty(self.n), np.empty(self.n)
        self._check(self.L.shim_initial(self.h, _p(uz), _p(x), _p(xd)))
        return x, xd

    def substeps(self, t: float, h: float) -> int:
        return self.L.shim_substeps(self.h, t, h)

    def step(self, x, xd, t, h, uz, duz, dduz):
        x, xd = np.array(x, dtype=float), np.array(xd, dtype=float)
        uz, duz, dduz = (np.ascontiguousarray(a, dtype=float) for a in (uz, duz, dduz))
        self._check(self.L.shim_step(self.h, _p(x), _p(xd), t, h, _p(uz), _p(duz), _p(dduz)))
        return x, xd

    def outputs(self, x, xd, t, tau, uz, duz, dduz):
        n, nc, ns = self.n, self.nc, self.ns
        out = np.empty(4 * nc + 1 + 3 * n + ns)
        x, xd = np.ascontiguousarray(x, dtype=float), np.ascontiguousarray(xd, dtype=float)
        uz, duz, dduz = (np.ascontiguousarray(a, dtype=float) for a in (uz, duz, dduz))
        self._check(self.L.shim_outputs(self.h, _p(x), _p(xd), t, tau, _p(uz), _p(duz), _p(dduz), _p(out)))
        return dict(s=out[:nc], F=out[nc:2 * nc], load=out[2 * nc:3 * nc], r=out[3 * nc:4 * nc],
                    v=np.full(nc, out[4 * nc]), dof=out[4 * nc + 1:4 * nc + 1 + n],
                    dof_rate=out[4 * nc + 1 + n:4 * nc + 1 + 2 * n], dof_acc=out[4 * nc + 1 + 2 * n:4 * nc + 1 + 3 * n],
                    suspension=out[4 * nc + 1 + 3 * n:])
