"""Master overhead per exchange step: the compiled loop against its floor.

The floor is a C loop making the same FMI calls on the same FMUs with no coupling
logic (bench/floor_loop.py: the compiled loop's calls of a traced run, replayed with
their arguments by bench/floor/floor.c). The ratio loop / floor is what the master's
logic (stencils, settle sweep, checks, history, recording, Aitken) costs on top of the
FMI traffic a scheme needs.

Systems: two trivial pythonfmu FMUs (y = k u, plus a clock t) coupled as ``a.t -> b.u``
and ``b.y -> a.u`` (b.y feeds through from b.u, so the master settles in two levels);
and, when the native FMUs build, scenario R2 (``b1_r2_smooth``: a sprung mass on a 25 m
beam, 20 modes) and HSLM-A1 (``d_hslm_a1``: 50 axles, 300 connections). Every output
recorded every step. Cases interleaved; medians of ``--repeats`` runs.

    python -m bench.master_overhead [--steps N] [--repeats R]
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT) not in sys.path:
    sys.path.insert(0, str(ROOT))

from orchestrator.cosim.runner import RunOptions  # noqa: E402
from orchestrator.cosim.system import Connection, FmuInstance, System  # noqa: E402
from vbi_common.fmu_ports import Port  # noqa: E402
from vbi_common.packaging.pythonfmu_build import build_fmu  # noqa: E402

GAIN_PORTS = [
    Port("u", "input", "1", "input", start=0.0),
    Port("k", "parameter", "1", "gain", variability="fixed", start=0.5),
    Port("y", "output", "1", "k u", depends_on=("u",)),
    Port("t", "output", "1", "clock"),
]
SCHEMES = (("jacobi", 0), ("jacobi", 1), ("gauss-seidel", 1), ("iterative", 1))
NATIVE_SCENARIOS = (("R2 native", "b1_r2_smooth"), ("HSLM-A1 native", "d_hslm_a1"))
#: target ratio loop / floor per scheme (issue 13)
TARGET = {"jacobi": 1.5, "gauss-seidel": 1.5, "iterative": 3.0}


def build_gains(dest: Path) -> Path:
    return build_fmu(ROOT / "tests" / "fmu_sources" / "gain_slave.py", dest, GAIN_PORTS)


def system(fmu: Path) -> System:
    return System(instances=(FmuInstance("a", fmu), FmuInstance("b", fmu)),
                  connections=(Connection("a.t", "b.u"), Connection("b.y", "a.u")))


def native_systems(cache: Path) -> list[tuple[str, System, RunOptions]]:
    """The native scenarios' systems, or none when the native FMUs cannot be built here."""
    import orchestrator as vbi

    out = []
    for label, stem in NATIVE_SCENARIOS:
        sc = vbi.load_scenario(ROOT / "scenarios" / f"{stem}.toml")
        if getattr(sc.run, "backend", "native") != "native":
            sc = dataclasses.replace(sc, run=dataclasses.replace(sc.run, backend="native"))
        try:
            out.append((label, vbi.to_system(sc, cache), vbi.run_options(sc)))
        except Exception as exc:  # no compiler, build failure: measure what can be measured
            print(f"master_overhead: {label} left out ({type(exc).__name__}: {exc})", file=sys.stderr)
    return out


def measure(steps: int, repeats: int, fmu: Path, native: bool = False, cache: Path | None = None) -> list[tuple]:
    """Rows (case, floor µs, loop µs, loop / floor, FMI calls per step), medians over ``repeats``."""
    from bench.floor_loop import per_step

    h = 1e-3
    cases = []
    for scheme, order in SCHEMES:
        opts = RunOptions(step=h, stop_time=steps * h, scheme=scheme, extrapolation=order)
        cases.append((f"gains (pythonfmu): {scheme}, extrapolation {order}", system(fmu), opts, steps))
    if native:
        for label, sys_, base in native_systems(cache or ROOT / "fmus"):
            for scheme, order in SCHEMES:
                opts = dataclasses.replace(base, scheme=scheme, extrapolation=order)
                cases.append((f"{label}: {scheme}, extrapolation {order}", sys_, opts, min(steps, opts.n_steps)))
    got: dict[str, list[tuple[float, float, int]]] = {name: [] for name, *_ in cases}
    for _ in range(repeats):
        for name, sys_, opts, n in cases:
            got[name].append(per_step(sys_, opts, n) + (n,))
    rows = []
    for name, runs in got.items():
        floor = statistics.median(r[0] for r in runs)
        loop = statistics.median(r[1] for r in runs)
        ratio = statistics.median(r[1] / r[0] for r in runs)
        rows.append((name, floor, loop, ratio, runs[0][2] / runs[0][3]))
    return rows


def format_rows(rows: list[tuple]) -> tuple[list[str], list[list[str]]]:
    header = ["case", "floor µs/step (same FMI calls, no logic)", "compiled loop µs/step", "over the floor, µs",
              "× floor", "FMI calls/step"]
    body = [[name, f"{floor:.2f}", f"{loop:.2f}", f"{loop - floor:.2f}", f"{ratio:.2f}", f"{calls:.1f}"]
            for name, floor, loop, ratio, calls in rows]
    return header, body


def target_rows(rows: list[tuple]) -> list[tuple[str, str, str]]:
    """(target, measured, met?) per case: Jacobi and Gauss-Seidel within 1.5x, iterative within 3x."""
    out = []
    for name, floor, loop, ratio, _ in rows:
        scheme = name.split(": ", 1)[1].split(",")[0]
        want = TARGET[scheme]
        out.append((f"master overhead <= {want:g}x the floor: {name}", f"{ratio:.2f}x ({loop:.2f} vs {floor:.2f} µs)",
                    "met" if ratio <= want else "**missed**"))
    return out


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--steps", type=int, default=4000, help="exchange steps per run (native scenarios: at most theirs)")
    p.add_argument("--repeats", type=int, default=5, help="runs per case (median), at least 5 for the record")
    p.add_argument("--no-native", action="store_true", help="only the pythonfmu pair")
    args = p.parse_args(argv)
    from bench.common import machine, table

    with tempfile.TemporaryDirectory(prefix="vbi_bench_") as tmp:
        fmu = build_gains(Path(tmp))
        rows = measure(args.steps, args.repeats, fmu, native=not args.no_native, cache=Path(tmp) / "fmus")
    header, body = format_rows(rows)
    print(f"Machine: {machine()}; load average {os.getloadavg()[0]:.1f}\n")
    print(table(header, body))
    print()
    print(table(["target (issue 13)", "measured", ""], target_rows(rows)))
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)  # pythonfmu's wrapper may crash the interpreter's teardown
