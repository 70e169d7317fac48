"""The sweep's output folder: manifest, one record per finished run, resume.

    DIR/sweep.json          what the sweep is (scenario hash, variations): --resume checks it
    DIR/runs/r000042.json   one record per finished run, written atomically (tmp + rename)
    DIR/runs/r000042/       with --keep-runs: the run's results.csv and summary.json
"""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import tempfile
from pathlib import Path

from orchestrator.sweeps.plan import SweepOptions, SweepPlan
from vbi_common.errors import ScenarioError

MANIFEST = "sweep.json"
RUNS = "runs"
SUMMARY = "sweep_summary.json"
def prepare_out_dir(plan: SweepPlan, opts: SweepOptions) -> set[int]:
    """Check the output folder against the plan; return the indices already done.

    Raises
    ------
    ScenarioError
        The folder holds another sweep, or a sweep and --resume was not given.
    """
    out = opts.out_dir
    manifest_path = out / MANIFEST
    manifest = plan.manifest()
    if manifest_path.exists():
        try:
            old = json.loads(manifest_path.read_text(encoding="utf-8"))
        except (OSError, ValueError) as exc:
            raise ScenarioError(f"{manifest_path}: unreadable sweep manifest ({exc})") from None
        if not opts.resume:
            raise ScenarioError(f"{out} already holds a sweep; --resume continues it, or choose another --out")
        if {k: v for k, v in old.items() if k != "scenario"} != {k: v for k, v in manifest.items() if k != "scenario"}:
            raise ScenarioError(f"{out} holds a different sweep (another scenario file, or other variations); "
                                f"--resume continues only the same sweep")
    return set(done_records(plan, out / RUNS))


def _record_name(index: int) -> str:
    return f"r{index:06d}"


def done_records(plan: SweepPlan, runs: Path) -> dict[int, dict]:
    expected = {i: v for i, v in plan.assignments()}
    done: dict[int, dict] = {}
    if not runs.is_dir():
        return done
    for p in runs.glob("r*.json"):
        try:
            rec = json.loads(p.read_text(encoding="utf-8"))
        except (OSError, ValueError):
            continue     # cannot happen with atomic writes; a foreign file is not a run
        i = rec.get("index")
        if isinstance(i, int) and p.stem == _record_name(i) and expected.get(i) == rec.get("values"):
            done[i] = rec
    return done


def write_atomic(path: Path, text: str) -> None:
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def store_record(record: dict, runs: Path, keep_runs: bool) -> None:
    """Write a run's own results (--keep-runs) and then its record, each atomically."""
    result = record.pop("_result", None)
    name = _record_name(record["index"])
    if keep_runs and result is not None:
        from orchestrator.cosim.results import write_results

        final = runs / name
        tmp = Path(tempfile.mkdtemp(dir=runs, prefix=f".{name}."))
        write_results(result, tmp, plot=False)
        if final.exists():
            shutil.rmtree(final)
        os.replace(tmp, final)
    write_atomic(runs / f"{name}.json", json.dumps(record, indent=1) + "\n")
