"""Record the monolithic references of the scenario suite, which tests/scenarios compares with.

A scenario's ``[[reference]]`` with ``method = "monolithic"`` compares the co-simulation
with :func:`orchestrator.references.monolithic.solve_monolithic`: the bridge modes and
the vehicle in one ODE system, solved with DOP853 at rtol 1e-10, no exchange. Those
solves take from ten seconds to two minutes each, most of the suite's time, and give
the same answer every time, so they are solved once here and stored beside the tests::

    python scripts/record_monolithic.py            # every scenario with a monolithic reference
    python scripts/record_monolithic.py b1_r2_smooth c_quarter_car_iso8608_B
    python scripts/record_monolithic.py --check    # solve again and compare with the stored files

Each ``tests/scenarios/data/monolithic/<stem>.npz`` holds the communication times of
the co-simulation run (the grid the solution is sampled on), every series a reference
of the scenario names, and the SHA-256 of the scenario file's data (keys and values; files it names are
not hashed). tests/scenarios fails,
naming this script, when the scenario file or the run's time grid no longer match the
record; ``pytest --run-slow tests/scenarios`` solves every one again and compares.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import sys
import tempfile
import time
import tomllib
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "tests" / "scenarios" / "data" / "monolithic"
#: Stored series against a fresh solve (--check): the solver's rtol is 1e-10, so a
#: difference of 1e-7 of the series' largest magnitude is another machine's rounding.
CHECK_RTOL = 1e-7
#: Scenarios tests/scenarios runs only with --run-slow (their reference is solved then).
SLOW = {"e2_ice3_eight_coaches_slow"}


def scenario_digest(path: Path) -> str:
    """SHA-256 of the scenario file's data (its keys and values, so not its comments)."""
    with path.open("rb") as f:
        data = tomllib.load(f)
    return hashlib.sha256(json.dumps(data, sort_keys=True, default=str).encode()).hexdigest()


def monolithic_quantities(scenario) -> list[str]:
    return sorted({r.quantity for r in scenario.reference if r.method == "monolithic"})


def solve(path: Path, times: np.ndarray | None = None) -> dict[str, np.ndarray]:
    """The stored form of ``path``'s monolithic references (times from a co-simulation run)."""
    import orchestrator as vbi
    from orchestrator.references.monolithic import solve_monolithic

    scenario = vbi.load_scenario(path)
    if times is None:
        with tempfile.TemporaryDirectory(prefix="vbi_mono_") as tmp:
            times = np.asarray(vbi.run_scenario(scenario, out_dir=Path(tmp) / "out",
                                                cache_dir=Path(tmp) / "fmus").time)
    mono = solve_monolithic(scenario, times)
    out = {"time": np.asarray(times, dtype=float), "scenario_sha256": np.array(scenario_digest(path))}
    for q in monolithic_quantities(scenario):
        out[q] = np.asarray(mono[q], dtype=float)
    return out


def stored(stem: str) -> Path:
    return DATA / f"{stem}.npz"


def with_monolithic_references() -> list[Path]:
    import orchestrator as vbi

    return [p for p in sorted((ROOT / "scenarios").glob("*.toml"))
            if monolithic_quantities(vbi.load_scenario(p))]


def largest_difference(a: np.ndarray, b: np.ndarray) -> float:
    scale = float(np.max(np.abs(a))) or 1.0
    return float(np.max(np.abs(a - b))) / scale


def main(argv: list[str] | None = None) -> int:
    sys.path.insert(0, str(ROOT))
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("stems", nargs="*", help="scenario stems (default: every scenario with a monolithic reference)")
    ap.add_argument("--check", action="store_true", help="solve again and compare with the stored files")
    args = ap.parse_args(argv)
    paths = with_monolithic_references()
    if args.stems:
        paths = [p for p in paths if p.stem in args.stems]
    else:   # the slow scenarios (--run-slow) solve their reference when they run
        paths = [p for p in paths if p.stem not in SLOW]
    DATA.mkdir(parents=True, exist_ok=True)
    bad = 0
    for path in paths:
        t0 = time.perf_counter()
        if args.check:
            with np.load(stored(path.stem)) as ref:
                got = solve(path, ref["time"])
                worst = max(largest_difference(ref[q], got[q]) for q in ref.files
                            if q not in ("time", "scenario_sha256"))
                same_file = str(ref["scenario_sha256"]) == str(got["scenario_sha256"])
            ok = worst <= CHECK_RTOL and same_file
            bad += not ok
            print(f"{path.stem}: {'ok' if ok else 'DIFFERS'} (largest {worst:.2e} of each series' max, "
                  f"scenario file {'unchanged' if same_file else 'CHANGED'}; {time.perf_counter() - t0:.0f} s)")
            continue
        got = solve(path)
        np.savez_compressed(stored(path.stem), **got)
        print(f"{path.stem}: {len(got) - 2} series x {got['time'].size} times "
              f"({time.perf_counter() - t0:.0f} s) -> {stored(path.stem).relative_to(ROOT)}", flush=True)
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
