"""Throw random FMI calls and values at FMUs (run in a subprocess by the fuzz test).

    python vehicle_fuzz_driver.py N_CALLS FMU SEED [FMU SEED ...]

Each FMU is fuzzed in a process of its own, forked from this one once fmpy is imported (the
interpreter starts once for all of them): the child prints one JSON line, ``{"case": i, "stats":
..., "violations": [...], "messages": n}`` (counts of statuses and every violation found), and this
process then one, ``{"case": i, "status": s}``, the child's exit status (a signal: its negative). A
violation is a non-finite Real returned with an OK status, or a call that returned fmi2Error without
a message through the logger. A crash shows as a status other than 0 and no report of that case.
"""

from __future__ import annotations

import json
import math
import os
import random
import sys
from ctypes import byref

from fmpy import extract, read_model_description
from fmpy.fmi1 import FMICallException
from fmpy.fmi2 import (
    FMU2Slave,
    calloc,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
    free,
)

VALUES = [0.0, -0.0, 1e-3, -1e-3, 1.0, -1.0, 1e3, -1e3, 1e300, -1e300, 1e-300, math.nan, math.inf, -math.inf,
          0.05, -0.02, 2.5e-4]
PLAUSIBLE = [0.0, 1e-3, -1e-3, -2e-3, 5e-4, 0.01, -0.01, 0.1, 20.0]
STEPS = [1e-3, 2e-3, 5e-3, 1e-4, 0.0, -1e-3, math.nan, math.inf, 1e-12, 0.3, 1e6, 1e300]
messages: list[tuple[int, str]] = []


def logger(component, instance, status, category, message):
    messages.append((status, message.decode("utf-8", "replace")))


def main(path: str, seed: int, n_calls: int, case: int = 0) -> None:
    messages.clear()
    rng = random.Random(seed)
    md = read_model_description(path)
    unzipped = extract(path)
    variables = md.modelVariables
    reals = [v for v in variables if v.type == "Real"]
    outputs = [v.valueReference for v in reals if v.causality == "output"]
    inputs = [v.valueReference for v in reals if v.causality == "input"]
    ints = [v.valueReference for v in variables if v.type == "Integer"]
    bools = [v.valueReference for v in variables if v.type == "Boolean"]
    all_vr = [v.valueReference for v in variables]
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(logger)
    cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
    cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
    from fmpy.logging import addLoggerProxy
    addLoggerProxy(byref(cb))
    stats: dict[str, int] = {}
    violations: list[str] = []

    def new_instance():
        f = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                      instanceName="fuzz")
        f.instantiate(callbacks=cb)
        return f

    f = new_instance()
    states, blobs = [], []
    t = 0.0

    def call(name, fn, *args):
        before = len(messages)
        try:
            result = fn(*args)
            stats[name + ":ok"] = stats.get(name + ":ok", 0) + 1
            return True, result
        except FMICallException as e:
            stats[f"{name}:{e.status}"] = stats.get(f"{name}:{e.status}", 0) + 1
            if e.status >= 3 and len(messages) == before:
                violations.append(f"{name}{args!r} returned status {e.status} without a message")
            return False, None

    failed = False
    for i in range(n_calls):
        if failed and rng.random() < 0.8:   # mostly recover, so that stepping gets exercised
            op = 18
        elif rng.random() < 0.35:
            op = rng.choice([3, 12, 13, 7])  # the common loop: set inputs, step, read
        else:
            op = rng.randrange(20)
        before_fail = sum(v for k, v in stats.items() if k.endswith(":3"))
        if op == 0:
            call("setupExperiment", f.setupExperiment, None, rng.choice([0.0, 1.0, math.nan, -5.0]))
        elif op == 1:
            call("enterInitializationMode", f.enterInitializationMode)
        elif op == 2:
            call("exitInitializationMode", f.exitInitializationMode)
        elif op in (3, 4):
            among = inputs if rng.random() < 0.8 else all_vr
            vrs = rng.sample(among, k=rng.randint(1, min(4, len(among)))) + ([10 ** 6] if rng.random() < 0.05 else [])
            pool = VALUES if rng.random() < 0.3 else PLAUSIBLE
            call("setReal", f.setReal, vrs, [rng.choice(pool) for _ in vrs])
        elif op == 5 and ints:
            call("setInteger", f.setInteger, ints, [rng.choice([0, 7, -1, 2 ** 31 - 1, -2 ** 31, 12345])])
        elif op == 6 and bools:
            call("setBoolean", f.setBoolean, [rng.choice(bools)], [True])
        elif op in (7, 8, 9):
            ok, values = call("getReal", f.getReal, outputs)
            if ok and not all(math.isfinite(x) for x in values):
                violations.append(f"getReal returned OK with non-finite outputs at call {i}")
        elif op == 10 and ints:
            call("getInteger", f.getInteger, ints)
        elif op == 11 and bools:
            call("getBoolean", f.getBoolean, bools)
        elif op in (12, 13, 14):
            h = rng.choice(STEPS) if rng.random() < 0.3 else rng.choice([1e-3, 2e-3, 5e-3])
            tt = t if rng.random() < 0.9 else rng.choice([t + 1.0, -1.0, math.nan])
            ok, _ = call("doStep", f.doStep, tt, h)
            if ok:
                t = tt + h
                ok, values = call("getReal", f.getReal, outputs)
                if ok and not all(math.isfinite(x) for x in values):
                    violations.append(f"outputs not finite after an OK step (t = {tt}, h = {h})")
        elif op == 15:
            ok, s = call("getFMUstate", f.getFMUstate)
            if ok:
                states.append((s, t))
                ok, b = call("serializeFMUstate", f.serializeFMUstate, s)
                if ok:
                    blobs.append((b, t))
        elif op == 16 and states:
            s, ts = rng.choice(states)
            if call("setFMUstate", f.setFMUstate, s)[0]:
                t = ts
        elif op == 17 and blobs:
            b, tb = rng.choice(blobs)
            b = bytearray(b)
            if rng.random() < 0.5:  # corrupt it
                k = rng.randrange(len(b))
                b[k] = rng.randrange(256)
            ok, s = call("deSerializeFMUstate", f.deSerializeFMUstate, bytes(b))
            if ok and call("setFMUstate", f.setFMUstate, s)[0]:
                t = tb
        elif op == 18:
            if call("reset", f.reset)[0]:
                t = 0.0
                if rng.random() < 0.7:
                    call("setupExperiment", f.setupExperiment, None, 0.0)
                    call("enterInitializationMode", f.enterInitializationMode)
                    call("exitInitializationMode", f.exitInitializationMode)
        elif op == 19:
            r = rng.random()
            if r < 0.3:
                call("terminate", f.terminate)
            elif r < 0.5:
                call("setRealInputDerivatives", f.setRealInputDerivatives, outputs[:1], [1], [1.0])
            elif r < 0.6:
                f.freeInstance()
                states = []     # they belonged to the freed instance; the serialised ones stay valid
                f = new_instance()
                t = 0.0
            else:
                call("getFMUstate+free", lambda f=f: f.freeFMUstate(f.getFMUstate()))
        failed = sum(v for k, v in stats.items() if k.endswith(":3")) > before_fail
    f.freeInstance()
    print(json.dumps({"case": case, "stats": stats, "violations": violations, "messages": len(messages)}))


def fuzz_each(n_calls: int, cases: list[tuple[str, int]]) -> None:
    """Each (FMU, seed) in a forked process of its own, one after the other."""
    for i, (path, seed) in enumerate(cases):
        sys.stdout.flush()
        sys.stderr.flush()
        pid = os.fork()
        if pid == 0:
            status = 1
            try:
                main(path, seed, n_calls, i)
                status = 0
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(status)
        _, status = os.waitpid(pid, 0)
        code = os.waitstatus_to_exitcode(status)
        print(json.dumps({"case": i, "status": code}), flush=True)


if __name__ == "__main__":
    args = sys.argv[2:]
    fuzz_each(int(sys.argv[1]), [(args[j], int(args[j + 1])) for j in range(0, len(args), 2)])
