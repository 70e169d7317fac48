"""Seeded fuzz of the scenario and system files through ``vbi validate`` (tests/fuzz_inputs.py).

Hundreds of mutated copies of the real scenario files (scenarios/), the tiny fuzz
scenarios, the scenarios written in the tests and a system file naming real FMUs:
deleted keys, swapped types, zero, negative, tiny, huge and non-finite numbers, unit
strings, unknown keys, very long lists, broken TOML, empty files, bad encodings. Each
must exit 0, or 2 with a message naming the file and the key; never a traceback, an
internal error or a hang. ``VBI_FUZZ_SEED`` changes the seed, ``VBI_FUZZ_SCALE`` the
number of cases.
"""

from __future__ import annotations

import copy
import random
import tomllib

import pytest

from tests import fuzz_inputs as fz

#: validate cases per run (times VBI_FUZZ_SCALE)
N_VALIDATE = 320
#: the largest mutated file, bytes
MAX_BYTES = 200_000


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    folder = tmp_path_factory.mktemp("fuzz_validate")
    return fz.build_tiny(folder / "fmus", fz.shared_cache(tmp_path_factory))


def _bases(built) -> list[tuple[str, str, dict | None]]:
    bases = []
    for name, text in fz.scenario_corpus() + [("tiny_system", built.system.read_text(encoding="utf-8"))]:
        try:
            table = tomllib.loads(text)
        except tomllib.TOMLDecodeError:
            table = None
        bases.append((name, text, table))
    return bases


def mutated_file(rng: random.Random, name: str, text: str, table: dict | None) -> tuple[str | bytes, fz.Mutation]:
    """One mutated file of a base: whole-file damage (a fifth), else one to three changes of its table."""
    if table is None or rng.random() < 0.2:
        base = text if table is None or rng.random() < 0.5 else fz.dumps(table)
        return fz.mutate_text(rng, base)
    for _ in range(20):
        t = copy.deepcopy(table)
        first = fz.mutate_table(rng, t)
        for _ in range(rng.choice([0, 0, 0, 1, 2])):
            first.more.append(fz.mutate_table(rng, t))
        first.nonfinite = fz.has_nonfinite(t) and not fz.has_nonfinite(table)
        out = fz.dumps(t)
        if len(out) <= MAX_BYTES:    # a long list in each of many tables is megabytes of TOML: slow to parse
            break
    return out, first


def test_validate_mutated_files(built, tmp_path, request):
    rng = random.Random(fz.seed())
    bases = _bases(built)
    ledger = fz.Ledger("validate", roots=[str(tmp_path), str(built.folder)])
    n = fz.scaled(N_VALIDATE)
    for i in range(n):
        name, text, table = bases[i % len(bases)] if i < len(bases) else rng.choice(bases)
        content, mutation = mutated_file(rng, name, text, table)
        path = tmp_path / f"case{i:04d}_{name.replace('/', '_').replace(':', '_')[-40:]}.toml"
        if isinstance(content, bytes):
            path.write_bytes(content)
        else:
            path.write_text(content, encoding="utf-8")
        outcome = fz.call_cli(["validate", path], fz.TIME_LIMIT["validate"])
        ledger.check(outcome, file=path, mutation=mutation)
        path.unlink()
    ledger.finish(verbose=request.config.getoption("capture") == "no")
