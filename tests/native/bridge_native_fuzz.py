"""Fuzz driver of a native FMU's shared library through ctypes (run in a subprocess by
test_bridge_native_fuzz.py, so that a crash fails the test instead of killing pytest).

    python bridge_native_fuzz.py FMU_DIR SEED N_CALLS MODE

MODE ``chaos``: random FMI calls in random order on up to three instances, with random
values (NaN, +-Inf, huge, negative, zero, out-of-range value references, corrupted FMU
state bytes, calls in the wrong state). Checked after every call: the status is one of
OK, Warning, Discard, Error; an Error or a failed instantiation came with a message
through the logger; a GetReal that returned OK returned finite numbers.

MODE ``valid``: random but valid inputs (contacts anywhere, on or far off every path,
moderate speeds and forces, step sizes 1e-6 .. 0.1 s) on initialised instances: every
call must return OK and every output be finite.

Exit status 0 when every check held; 1 with the failing call on stderr.
"""

from __future__ import annotations

import ctypes as C
import math
import random
import sys
from pathlib import Path

LOGGER = C.CFUNCTYPE(None, C.c_void_p, C.c_char_p, C.c_int, C.c_char_p, C.c_char_p)
ALLOC = C.CFUNCTYPE(C.c_void_p, C.c_size_t, C.c_size_t)
FREE = C.CFUNCTYPE(None, C.c_void_p)
STEP_FINISHED = C.CFUNCTYPE(None, C.c_void_p, C.c_int)


class Callbacks(C.Structure):
    _fields_ = [("logger", LOGGER), ("allocateMemory", ALLOC), ("freeMemory", FREE),
                ("stepFinished", STEP_FINISHED), ("componentEnvironment", C.c_void_p)]


class Fuzz:
    def __init__(self, fmu_dir: Path, seed: int):
        self.dir = Path(fmu_dir).resolve()
        xml = (self.dir / "modelDescription.xml").read_text()
        self.guid = xml.split('guid="', 1)[1].split('"', 1)[0].encode()
        self.mid = xml.split('modelIdentifier="', 1)[1].split('"', 1)[0]
        self.names = [part.split('"', 1)[0] for part in xml.split('<ScalarVariable name="')[1:]]
        self.causality = [part.split('causality="', 1)[1].split('"', 1)[0]
                          for part in xml.split('<ScalarVariable name="')[1:]]
        self.inputs = [i for i, c in enumerate(self.causality) if c == "input"]
        self.outputs = [i for i, c in enumerate(self.causality) if c == "output"]
        self.lib = C.CDLL(str(self.dir / "binaries" / "linux64" / f"{self.mid}.so"))
        self.rng = random.Random(seed)
        self.messages: list[tuple[int, str]] = []
        libc = C.CDLL(None)
        self._logger = LOGGER(self._log)
        self.callbacks = Callbacks(self._logger, ALLOC(("calloc", libc)), FREE(("free", libc)),
                                   STEP_FINISHED(), None)
        self._declare()
        self.calls = 0
        self.statuses = {}

    def _log(self, env, name, status, category, message):
        self.messages.append((status, message.decode(errors="replace") if message else ""))

    def _declare(self):
        L, vp, sz, d = self.lib, C.c_void_p, C.c_size_t, C.c_double
        L.fmi2Instantiate.restype = vp
        L.fmi2Instantiate.argtypes = [C.c_char_p, C.c_int, C.c_char_p, C.c_char_p, C.POINTER(Callbacks), C.c_int,
                                      C.c_int]
        L.fmi2FreeInstance.argtypes = [vp]
        L.fmi2FreeInstance.restype = None
        for name in ("fmi2EnterInitializationMode", "fmi2ExitInitializationMode", "fmi2Terminate", "fmi2Reset",
                     "fmi2CancelStep"):
            getattr(L, name).argtypes = [vp]
        L.fmi2SetupExperiment.argtypes = [vp, C.c_int, d, d, C.c_int, d]
        L.fmi2GetReal.argtypes = L.fmi2SetReal.argtypes = [vp, C.POINTER(C.c_uint), sz, C.POINTER(d)]
        L.fmi2GetInteger.argtypes = L.fmi2SetInteger.argtypes = [vp, C.POINTER(C.c_uint), sz, C.POINTER(C.c_int)]
        L.fmi2SetRealInputDerivatives.argtypes = [vp, C.POINTER(C.c_uint), sz, C.POINTER(C.c_int), C.POINTER(d)]
        L.fmi2GetRealOutputDerivatives.argtypes = [vp, C.POINTER(C.c_uint), sz, C.POINTER(C.c_int), C.POINTER(d)]
        L.fmi2DoStep.argtypes = [vp, d, d, C.c_int]
        L.fmi2GetFMUstate.argtypes = [vp, C.POINTER(vp)]
        L.fmi2SetFMUstate.argtypes = [vp, vp]
        L.fmi2FreeFMUstate.argtypes = [vp, C.POINTER(vp)]
        L.fmi2SerializedFMUstateSize.argtypes = [vp, vp, C.POINTER(sz)]
        L.fmi2SerializeFMUstate.argtypes = [vp, vp, C.c_char_p, sz]
        L.fmi2DeSerializeFMUstate.argtypes = [vp, C.c_char_p, sz, C.POINTER(vp)]
        L.fmi2SetDebugLogging.argtypes = [vp, C.c_int, sz, C.POINTER(C.c_char_p)]
        L.fmi2GetRealStatus.argtypes = [vp, C.c_int, C.POINTER(d)]
        L.fmi2GetStatus.argtypes = [vp, C.c_int, C.POINTER(C.c_int)]
        L.fmi2GetDirectionalDerivative.argtypes = [vp, C.POINTER(C.c_uint), sz, C.POINTER(C.c_uint), sz,
                                                   C.POINTER(d), C.POINTER(d)]

    # -- checks ---------------------------------------------------------------------
    def fail(self, what: str):
        print(f"call {self.calls}: {what}", file=sys.stderr)
        for status, text in self.messages[-5:]:
            print(f"  last message (status {status}): {text}", file=sys.stderr)
        sys.exit(1)

    def call(self, name: str, *args, strict_ok: bool = False):
        self.calls += 1
        before = len(self.messages)
        st = getattr(self.lib, name)(*args)
        self.statuses[(name, st)] = self.statuses.get((name, st), 0) + 1
        if st not in (0, 1, 2, 3):
            self.fail(f"{name} returned status {st}")
        if st == 3 and len(self.messages) == before:
            self.fail(f"{name} returned fmi2Error without a message")
        if strict_ok and st != 0:
            self.fail(f"{name} returned {st} for valid input")
        return st

    # -- values ---------------------------------------------------------------------
    def value(self) -> float:
        r = self.rng.random()
        if r < 0.08:
            return math.nan
        if r < 0.14:
            return self.rng.choice([math.inf, -math.inf])
        if r < 0.22:
            return self.rng.choice([1e300, -1e300, 1.7e308, -1.7e308, 1e154, 5e-324])
        if r < 0.3:
            return self.rng.choice([0.0, -0.0])
        return self.rng.uniform(-1, 1) * 10 ** self.rng.uniform(-3, 7)

    def step_size(self) -> float:
        return self.rng.choice([1e-3, 1e-3, 2e-4, 0.05, 0.0, -1e-3, math.nan, math.inf, 1e300, 5e-324,
                                self.rng.uniform(1e-6, 1.0)])

    def vrs(self, pool) -> list[int]:
        n = self.rng.randint(0, 6)
        return [self.rng.choice(pool) if self.rng.random() > 0.05 else self.rng.randint(0, 100000)
                for _ in range(n)]

    def instantiate(self, name=b"fuzz", guid=None, resources=None, kind=1):
        resources = resources or (self.dir / "resources").as_uri().encode()
        self.calls += 1
        before = len(self.messages)
        c = self.lib.fmi2Instantiate(name, kind, guid or self.guid, resources, C.byref(self.callbacks), 0, 0)
        if not c and len(self.messages) == before:
            self.fail("fmi2Instantiate failed without a message")
        return c

    def get_outputs(self, c, strict_ok=False):
        vr = (C.c_uint * len(self.outputs))(*self.outputs)
        out = (C.c_double * len(self.outputs))()
        st = self.call("fmi2GetReal", c, vr, len(self.outputs), out, strict_ok=strict_ok)
        if st <= 1 and not all(math.isfinite(x) for x in out):
            self.fail(f"fmi2GetReal returned {st} with a non-finite output: {list(out)}")
        return st

    # -- modes ----------------------------------------------------------------------
    def chaos(self, n_calls: int):
        pool: list = []
        states: list = []    # (instance, fmi2FMUstate)
        blobs: list = []
        d = C.c_double
        while self.calls < n_calls:
            r = self.rng.random()
            if not pool or r < 0.04:
                if len(pool) < 3:
                    bad = self.rng.random()
                    if bad < 0.1:
                        c = self.instantiate(guid=b"{not-the-guid}")
                    elif bad < 0.15:
                        c = self.instantiate(resources=b"file:///nowhere/resources")
                    elif bad < 0.18:
                        c = self.instantiate(kind=0)
                    elif bad < 0.2:
                        c = self.instantiate(name=b"")
                    else:
                        c = self.instantiate()
                    if c:
                        pool.append(c)
                continue
            c = self.rng.choice(pool)
            r = self.rng.random()
            if r < 0.05:
                self.call("fmi2SetupExperiment", c, 0, 0.0, self.rng.choice([0.0, math.nan, 1.0]),
                          self.rng.randint(0, 1), self.rng.choice([10.0, -1.0, math.inf, 0.5]))
            elif r < 0.12:
                self.call("fmi2EnterInitializationMode", c)
            elif r < 0.2:
                self.call("fmi2ExitInitializationMode", c)
            elif r < 0.38:
                vr = self.vrs(self.inputs + self.outputs[:2])
                vals = [self.value() for _ in vr]
                self.call("fmi2SetReal", c, (C.c_uint * len(vr))(*vr), len(vr), (d * len(vr))(*vals))
            elif r < 0.48:
                self.get_outputs(c)
            elif r < 0.6:
                self.call("fmi2DoStep", c, self.rng.choice([0.0, 1.0, -5.0, math.nan, 1e20]), self.step_size(),
                          1)
            elif r < 0.65:
                vr = self.vrs(self.inputs + self.outputs[:1])
                order = [self.rng.randint(-1, 3) for _ in vr]
                vals = [self.value() for _ in vr]
                self.call("fmi2SetRealInputDerivatives", c, (C.c_uint * len(vr))(*vr), len(vr),
                          (C.c_int * len(vr))(*order), (d * len(vr))(*vals))
            elif r < 0.7:
                s = C.c_void_p()
                if self.call("fmi2GetFMUstate", c, C.byref(s)) == 0:
                    states.append((c, s))
                    size = C.c_size_t()
                    if self.call("fmi2SerializedFMUstateSize", c, s, C.byref(size)) == 0:
                        buf = C.create_string_buffer(size.value)
                        if self.call("fmi2SerializeFMUstate", c, s, buf, size.value) == 0:
                            blobs.append(bytearray(buf.raw))
            elif r < 0.74 and states:
                owner, s = self.rng.choice(states)
                if owner in pool:
                    self.call("fmi2SetFMUstate", self.rng.choice(pool), s)
            elif r < 0.78 and blobs:
                blob = bytearray(self.rng.choice(blobs))
                k = self.rng.random()
                if k < 0.3:
                    blob[self.rng.randrange(len(blob))] ^= 1 << self.rng.randrange(8)
                elif k < 0.45:
                    blob = blob[: self.rng.randrange(len(blob))]
                elif k < 0.55:
                    at = self.rng.randrange(len(blob) - 8)
                    blob[at:at + 8] = (C.c_double(math.nan)).value.hex().encode()[:8].ljust(8, b"0")
                s = C.c_void_p()
                if self.call("fmi2DeSerializeFMUstate", c, bytes(blob), len(blob), C.byref(s)) == 0:
                    self.call("fmi2SetFMUstate", c, s)
                    self.call("fmi2FreeFMUstate", c, C.byref(s))
            elif r < 0.8:
                self.call("fmi2Terminate", c)
            elif r < 0.83:
                self.call("fmi2Reset", c)
            elif r < 0.85:
                self.call("fmi2CancelStep", c)
            elif r < 0.87:
                t = d()
                self.call("fmi2GetRealStatus", c, self.rng.randint(0, 4), C.byref(t))
                st = C.c_int()
                self.call("fmi2GetStatus", c, self.rng.randint(0, 4), C.byref(st))
            elif r < 0.89:
                cats = [self.rng.choice([b"logAll", b"logStatusError", b"nonsense"])
                        for _ in range(self.rng.randint(0, 2))]
                self.call("fmi2SetDebugLogging", c, self.rng.randint(0, 1), len(cats),
                          (C.c_char_p * len(cats))(*cats) if cats else None)
            elif r < 0.9:
                vr = (C.c_uint * 1)(self.outputs[0])
                self.call("fmi2GetDirectionalDerivative", c, vr, 1, vr, 1, (d * 1)(1.0), (d * 1)())
            elif r < 0.92:
                vi = (C.c_uint * 1)(0)
                self.call("fmi2GetInteger", c, vi, 1, (C.c_int * 1)())
            elif r < 0.95:
                for _, s in [x for x in states if x[0] == c]:
                    self.call("fmi2FreeFMUstate", c, C.byref(s))
                states = [x for x in states if x[0] != c]
                self.lib.fmi2FreeInstance(c)
                pool.remove(c)
        for c in pool:
            for _, s in [x for x in states if x[0] == c]:
                self.lib.fmi2FreeFMUstate(c, C.byref(s))
            self.lib.fmi2FreeInstance(c)

    def valid(self, n_calls: int):
        d = C.c_double
        while self.calls < n_calls:
            c = self.instantiate()
            if not c:
                self.fail("fmi2Instantiate failed for a valid FMU")
            self.call("fmi2SetupExperiment", c, 0, 0.0, 0.0, 0, 0.0, strict_ok=True)
            self.call("fmi2EnterInitializationMode", c, strict_ok=True)
            self.call("fmi2ExitInitializationMode", c, strict_ok=True)
            t = 0.0
            for _ in range(self.rng.randint(5, 60)):
                vals = {}
                for i in self.inputs:
                    name = self.names[i]
                    if name.endswith(".s"):
                        vals[i] = self.rng.choice([self.rng.uniform(-5, 60), -1e5, 1e5, 0.0])
                    elif name.endswith(".v"):
                        vals[i] = self.rng.uniform(-100, 100)
                    elif name.endswith(".dFz"):
                        vals[i] = self.rng.uniform(-1e7, 1e7)
                    else:
                        vals[i] = self.rng.uniform(-1e6, 1e6)
                vr = list(vals)
                self.call("fmi2SetReal", c, (C.c_uint * len(vr))(*vr), len(vr), (d * len(vr))(*vals.values()),
                          strict_ok=True)
                self.get_outputs(c, strict_ok=True)
                h = 10 ** self.rng.uniform(-6, -1)
                self.call("fmi2DoStep", c, t, h, 1, strict_ok=True)
                t += h
                self.get_outputs(c, strict_ok=True)
            self.call("fmi2Terminate", c, strict_ok=True)
            self.lib.fmi2FreeInstance(c)


def main(argv) -> int:
    fmu_dir, seed, n_calls, mode = Path(argv[1]), int(argv[2]), int(argv[3]), argv[4]
    f = Fuzz(fmu_dir, seed)
    getattr(f, mode)(n_calls)
    summary = {}
    for (name, st), count in f.statuses.items():
        summary.setdefault(name, {})[st] = count
    print(f"{f.calls} calls, {len(f.messages)} messages; statuses per function: {summary}")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
