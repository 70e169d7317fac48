"""Seeded fuzz of the commands that build and run: ``vbi run``, ``build``, ``modes``, ``sweep -j 1``,
``export-ssp`` on mutated tiny scenarios and system files (tests/fuzz_inputs.py).

The mutations are those of tests/test_fuzz_inputs.py without huge numbers and long
lists (the cases run), and a mutated file that would run longer than a few thousand
steps is drawn again. A run that exits 0 must have written finite results; one that
exits 1 says why; one that exits 2 names the file and the key. FMUs are built once
into a cache shared by the module (``VBI_FMU_CACHE``).
"""

from __future__ import annotations

import copy
import random
import tomllib

import pytest

from tests import fuzz_inputs as fz

#: cases per command (times VBI_FUZZ_SCALE)
N_RUN, N_SYSTEM_RUN, N_BUILD, N_MODES, N_SWEEP, N_SSP = 30, 10, 6, 8, 7, 6
#: the most exchange steps a mutated run may ask for (else the mutation is drawn again)
MAX_STEPS = 2000

#: ``--vary`` arguments, odd and ordinary.
VARY = ["vehicle.speed=300kmh", "vehicle.speed=3 furlongs", "vehicle.speed=", "vehicle.speed=1e400 m",
        "vehicle.speed=1e400", "vehicle.speed=0:1e400", "vehicle.speed=1:2:1e-320", "vehicle.speed=nan",
        "vehicle.speed=inf", "vehicle.speed=-5", "vehicle.speed=20:10", "vehicle.speed=0", "vehicle.mass=nan",
        "vehicle.mass=1e400", "=5", "vehicle..speed=1", "vehicle.speed", "bridge.modes=1:2", "bridge.modes=0",
        "vehicle.speed=A1..A3", "vehicle.train=A1..A99999999999", "vehicle.speed=1:1e9:1", "bridge.spans[2]=5",
        "vehicle.irregularity.seed=1:2", "run.stop_time=1e308", "coupling.step=1e-308", "sweep.vary=1",
        "vehicle.speed=25,25,25", "vehicle.speed=90kmh,100km/h", "vehicle.speed=,",
        "vehicle.speed=99999999999999999999", "vehicle.mass=-0", "bridge.damping_ratio=0:0.01:0.01",
        "vehicle.speed=0x10", "vehicle.speed=1_000"]


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    import os

    folder = tmp_path_factory.mktemp("fuzz_commands")
    cache = fz.shared_cache(tmp_path_factory)
    old = os.environ.get("VBI_FMU_CACHE")
    os.environ["VBI_FMU_CACHE"] = str(cache)       # the default cache of every command of this module
    try:
        yield fz.build_tiny(folder / "fmus", cache)
    finally:
        if old is None:
            os.environ.pop("VBI_FMU_CACHE", None)
        else:
            os.environ["VBI_FMU_CACHE"] = old


def cheap_mutation(rng: random.Random, table: dict, huge: bool = False,
                   physics: bool = False) -> tuple[dict, fz.Mutation]:
    """A mutated copy of ``table`` that runs at most MAX_STEPS steps (drawn again until it does)."""
    for _ in range(50):
        t = copy.deepcopy(table)
        m = fz.mutate_physics(rng, t) if physics else fz.mutate_table(rng, t, cheap=not huge)
        long = m.kind in ("long_list", "dup_table") or "long_list" in m.detail   # validate's: a 2000-span
        if fz.steps_estimate(t) <= MAX_STEPS and not long:                       # bridge takes its time
            return t, m
    raise AssertionError("no cheap mutation found")


def write(path, table: dict):
    path.write_text(fz.dumps(table), encoding="utf-8")
    return path


def test_commands_on_mutated_files(built, tmp_path, request):
    rng = random.Random(fz.seed() + 1)
    ledger = fz.Ledger("commands", roots=[str(tmp_path), str(built.folder)])
    domain = {name: tomllib.loads(text) for name, text in fz.TINY.items()}
    system = tomllib.loads(built.system.read_text(encoding="utf-8"))
    cache = built.cache
    case = iter(range(10 ** 6))

    def one(command: str, name: str, table: dict, argv_tail, huge: bool = False, physics: bool = False, **check):
        i = next(case)
        t, m = cheap_mutation(rng, table, huge, physics)
        path = write(tmp_path / f"{command}{i:03d}_{name}.toml", t)
        out = tmp_path / f"out{i:03d}"
        argv = [command, *argv_tail(path, out)]
        o = fz.call_cli(argv, fz.TIME_LIMIT[command])
        ledger.check(o, file=path, mutation=m, out_dir=out, **check)

    names = sorted(domain)
    for k in range(fz.scaled(N_RUN)):
        name = names[k % len(names)]
        one("run", name, domain[name], lambda p, o: [p, "--out", o, "--no-plot", "--cache", cache],
            physics=k % 2 == 0)
    for k in range(fz.scaled(N_SYSTEM_RUN)):
        one("run", "system", system, lambda p, o: [p, "--out", o, "--no-plot"], physics=k % 2 == 0)
    for k in range(fz.scaled(N_BUILD)):
        name = names[k % len(names)]
        what = [[], ["bridge"], ["vehicle"]][k % 3]
        one("build", name, domain[name],
            lambda p, o, what=what: [*what, p, *(["-o", o] if what else []), "--cache", cache])
    for k in range(fz.scaled(N_MODES)):
        name = names[k % len(names)]
        one("modes", name, domain[name], lambda p, o: [p], huge=k % 2 == 1)
    for k in range(fz.scaled(N_SSP)):
        name, table = (names[k % len(names)], domain[names[k % len(names)]]) if k % 3 else ("system", system)
        one("export-ssp", name, table, lambda p, o: [p, "-o", o / "package.ssp", "--cache", cache])
    for k in range(fz.scaled(N_SWEEP)):
        i = next(case)
        if k % 4 == 3:      # a mutated scenario with its [sweep] table
            one("sweep", "tiny_beam", domain["tiny_beam"],
                lambda p, o: [p, "-j", "1", "--out", o, "--no-plot", "--cache", cache])
            continue
        path = write(tmp_path / f"sweep{i:03d}.toml", domain["tiny_beam"])
        vary = rng.sample(VARY, rng.choice([1, 1, 2]))
        out = tmp_path / f"out{i:03d}"
        argv = ["sweep", path, "-j", "1", "--out", out, "--no-plot", "--cache", cache]
        for v in vary:
            argv += ["--vary", v]
        o = fz.call_cli(argv, fz.TIME_LIMIT["sweep"])
        ledger.check(o, file=None, mutation=fz.Mutation("vary", "", " ".join(vary)), out_dir=out)
    ledger.finish(verbose=request.config.getoption("capture") == "no")
