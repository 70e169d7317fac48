"""Record, or compare against a record, the histories of every scenario in scenarios/.

A refactoring that moves code must not change a single bit of any result. Run this
before the change to write one ``.npz`` per scenario (every recorded series and the
time column), and after it with ``--compare`` to check them bit for bit::

    python scripts/record_histories.py record /tmp/before
    python scripts/record_histories.py compare /tmp/before     # exit 1 on any difference
    python scripts/record_histories.py compare /tmp/before --rtol 1e-12

``--cache DIR`` keeps the FMUs so that both sides run the same FMUs (a change of the
master alone); ``--rtol`` compares each series within a tolerance relative to its
largest magnitude instead of bit for bit; ``--backend`` and ``--scheme`` override every
scenario's FMU backend and coupling scheme. A run that fails is recorded up to the
failure, with its message, and compared the same way. A series or scenario the record
does not have (a new output, a new scenario) is reported, not counted as a difference;
a recorded series that is missing or changed is.

Only the public API (``orchestrator.load_scenario``, ``to_system``, ``run_options``,
``Orchestrator``) is used, so the same script runs on both sides of a move. Slow
scenarios (``e2_*``) are included only with ``--slow``. FMUs are built into a private
cache per call, so the FMUs themselves are rebuilt from the code under test.

``--golden`` runs the golden cases of ``tests/orchestrator/golden.py`` instead (the
compiled loop's reference data, committed in ``tests/orchestrator/data/golden/``; the
folder argument defaults to it) and compares them within that module's ``TOLERANCE``
(1e-10 of each series' largest magnitude) unless ``--rtol`` is given::

    python scripts/record_histories.py record --golden
    python scripts/record_histories.py compare --golden
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
SLOW = {"e2_ice3_eight_coaches_slow"}


def scenario_files(slow: bool) -> list[Path]:
    return [p for p in sorted((ROOT / "scenarios").glob("*.toml")) if slow or p.stem not in SLOW]


def history(path: Path, cache: Path, backend: str | None = None, scheme: str | None = None) -> dict[str, np.ndarray]:
    import dataclasses

    import orchestrator as vbi

    scenario = vbi.load_scenario(path)
    if backend is not None and hasattr(scenario.run, "backend"):
        scenario = dataclasses.replace(scenario, run=dataclasses.replace(scenario.run, backend=backend))
    if scheme is not None:
        scenario = dataclasses.replace(scenario, coupling=dataclasses.replace(scenario.coupling, scheme=scheme))
    try:
        result = vbi.Orchestrator(vbi.to_system(scenario, cache), vbi.run_options(scenario)).run()
        error = ""
    except vbi.SimulationError as exc:   # a failed run: its partial history and the message are compared
        result, error = exc.result, str(exc)
    series = {"time": np.asarray(result.time), "error": np.array(error)}
    for name in result.columns:
        series[name] = np.asarray(result[name])
    return series


def relative_difference(a: np.ndarray, b: np.ndarray) -> float:
    """Largest |a - b| over the series, relative to its largest |a| (inf if not finite)."""
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        return 0.0 if a.tobytes() == b.tobytes() else float("inf")
    scale = float(np.max(np.abs(a))) if a.size else 0.0
    diff = float(np.max(np.abs(a - b))) if a.size else 0.0
    return diff / scale if scale > 0.0 else diff


def golden_main(args: argparse.Namespace) -> int:
    """record/compare the golden cases (tests/orchestrator/golden.py); the number of cases that differ."""
    sys.path.insert(0, str(ROOT))
    from tests.orchestrator import golden

    folder = args.folder if args.folder is not None else golden.FOLDER
    rtol = golden.TOLERANCE if args.rtol is None else args.rtol
    failures = 0
    with tempfile.TemporaryDirectory(prefix="vbi_golden_") as tmp:
        fmus = golden.fmu_builder(Path(tmp) / "test_fmus")
        for name, case in golden.CASES.items():
            if args.only and name not in args.only:
                continue
            got = golden.record(case, fmus, Path(tmp))
            target = folder / f"{name}.npz"
            if args.mode == "record":
                folder.mkdir(parents=True, exist_ok=True)
                np.savez_compressed(target, **got)
                failed = f" ({got['error']})" if got["error"].item() else ""
                print(f"{name}: {len(got)} arrays x {got['time'].size} rows, {target.stat().st_size} bytes{failed}")
                continue
            if not target.exists():
                print(f"{name}: new (no golden to compare with)")
                continue
            with np.load(target) as f:
                bad = golden.differences({k: f[k] for k in f.files}, got, rtol)
            failures += bool(bad)
            print(f"{name}: DIFFERS: {'; '.join(bad[:5])}" if bad else f"{name}: within rtol {rtol:g}")
    return failures


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("record", "compare"))
    ap.add_argument("folder", type=Path, nargs="?", default=None,
                    help="where the records are (with --golden: default tests/orchestrator/data/golden)")
    ap.add_argument("--golden", action="store_true",
                    help="the golden cases of tests/orchestrator/golden.py instead of the scenarios")
    ap.add_argument("--slow", action="store_true", help="include the slow scenarios")
    ap.add_argument("--only", nargs="*", default=None, help="scenario stems to run (default: all)")
    ap.add_argument("--cache", type=Path, default=None,
                    help="FMU cache to use and keep (default: a private one per call, FMUs rebuilt)")
    ap.add_argument("--backend", choices=("native", "python"), default=None,
                    help="build the scenarios' FMUs with this backend (default: each scenario's own)")
    ap.add_argument("--scheme", choices=("jacobi", "gauss-seidel", "iterative"), default=None,
                    help="run every scenario with this coupling scheme (default: each scenario's own)")
    ap.add_argument("--rtol", type=float, default=None,
                    help="compare: relative tolerance (of each series' max |value|); 0 = bit for bit (the "
                         "default; with --golden the golden TOLERANCE)")
    args = ap.parse_args(argv)
    if args.golden:
        failures = golden_main(args)
        sys.stdout.flush()
        os._exit(1 if failures else 0)   # pythonfmu 0.7.0 can abort at interpreter teardown
    if args.folder is None:
        ap.error("the folder of the records is required without --golden")
    if args.rtol is None:
        args.rtol = 0.0
    args.folder.mkdir(parents=True, exist_ok=True)
    failures = 0
    with tempfile.TemporaryDirectory(prefix="vbi_hist_") as tmp:
        cache = args.cache if args.cache is not None else Path(tmp)
        for path in scenario_files(args.slow):
            if args.only and path.stem not in args.only:
                continue
            got = history(path, cache, args.backend, args.scheme)
            target = args.folder / f"{path.stem}.npz"
            if args.mode == "record":
                np.savez(target, **got)
                failed = f" ({got['error']})" if got["error"].item() else ""
                print(f"{path.stem}: {len(got) - 2} series x {got['time'].size} rows recorded{failed}")
                continue
            if not target.exists():
                print(f"{path.stem}: new (no record to compare with)")
                continue
            with np.load(target) as ref:
                ref_names, got_names = set(ref.files), set(got)
                added = sorted(got_names - ref_names)
                bad = sorted(ref_names - got_names)
                worst = 0.0
                for name in sorted(ref_names & got_names):
                    a, b = ref[name], got[name]
                    if a.shape != b.shape or a.dtype.kind == "U":
                        if a.shape != b.shape or str(a) != str(b):
                            bad.append(name)
                    elif args.rtol == 0.0:
                        if a.tobytes() != b.tobytes():
                            bad.append(name)
                    else:
                        rel = relative_difference(a, b)
                        worst = max(worst, rel)
                        if not rel <= args.rtol:
                            bad.append(name)
            failures += bool(bad)
            more = f"; new series {added[:5]}" if added else ""
            if bad:
                print(f"{path.stem}: DIFFERS in {bad[:5]}{more}")
            elif args.rtol == 0.0:
                print(f"{path.stem}: identical{more}")
            else:
                print(f"{path.stem}: within rtol {args.rtol:g} (largest {worst:.3g}){more}")
    sys.stdout.flush()
    # pythonfmu 0.7.0 can abort at interpreter teardown after several FMUs were loaded
    os._exit(1 if failures else 0)


if __name__ == "__main__":
    main()
