"""Fixed costs, side by side in one run: a cold ``vbi run``, a warm run in process, ``vbi run --default``,
growth with FE size (instantiation included), the native bridge step at (200 modes, 50 contacts).

The case: a 25 m simply supported beam (the R2 beam), 100 elements, 20 modes, one moving force of
100 kN at 14.03 m/s, 1 ms steps, 1782 steps (the force crosses the span).

* cold: ``vbi run FILE --no-plot`` in a new process, FMUs in the cache and unpacked (a first run
  before timing); its ``summary.json`` ``wall_time_s`` (``Orchestrator.run``: instantiation,
  initialisation, the steps, recording) and the process's wall time;
* warm: ``Orchestrator.run`` again in one process with the instances kept and reset, as a sweep
  worker runs them: each round ``SWEEP_RUNS`` runs back to back, their median (the target's
  figure); also the round's first such run, right after the other cases of the round (a ``vbi``
  process and OpenSees: caches cold), and a run with fresh instances;
* OpenSeesPy, its fastest configuration (bench/opensees_beam.py: ``Linear -factorOnce``, BandSPD,
  RCM): model build + ``analyze()``;
* accuracy: the peak midspan deflection of each against the closed form (Fryba's series, R1 of
  ../shared/REFERENCES.md, 200 modes, sampled every 0.1 ms, here computed);
* ``vbi run --default`` (plot included, cached FMUs): wall time from before the process starts
  to its end, with the split it prints, and its CPU time (the process and gnuplot); the ``vbi``
  processes run this tree's code with bytecode cached as a user's Python does (:func:`cli_env`);
* the floor of ``vbi run --default`` (:func:`floor`): the same interpreter started with nothing to
  do, importing numpy, importing numpy and fmpy's FMI 2.0 module (what the run needs before its
  first step, whatever the orchestrator does), and gnuplot's drawing of the run's plot once it has
  its data (a gnuplot started and set up beforehand, as ``vbi run`` does): wall times, medians;
* growth (bench/growth.py) and the native bridge step (bench/native_bridge_step.py).

    python -m bench.fixed_costs [--repeats R] [--quick]
    python -m bench.fixed_costs --default-against OTHER_TREE [--repeats R]
    python -m bench.fixed_costs --warm-against OTHER_TREE [--repeats R]

The second form times only ``vbi run --default``, of this tree and of another checkout (natives
built) in interleaved rounds, side by side (:func:`default_against`); the third the warm run the
same way (:func:`warm_against`).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from bench import growth, native_bridge_step, opensees_beam
from bench.common import machine, table
from bench.moving_force import EI, FORCE, MU, L

SPEED = 14.03
STEP = 1e-3
ELEMENTS = 100
MODES = 20
N_STEPS = int(np.ceil(L / SPEED / STEP - 1e-9))
#: Warm runs back to back per round, as a sweep worker runs them.
SWEEP_RUNS = 5


def scenario_text() -> str:
    return f"""name = "fixed costs: moving force at {SPEED} m/s, {ELEMENTS} elements, {MODES} modes"
[bridge]
type = "beam"
spans = [{L}]
EI = {EI}
mass_per_length = {MU}
elements_per_span = {ELEMENTS}
modes = {MODES}
damping_ratio = 0.0
[[bridge.monitor]]
name = "mid"
s = {L / 2}
[vehicle]
type = "moving_force"
speed = {SPEED}
start = 0.0
loads = [{FORCE}]
offsets = [0.0]
[coupling]
step = {STEP}
scheme = "gauss-seidel"
extrapolation = 1
[run]
stop_time = {N_STEPS * STEP!r}
output_interval = {STEP}
"""


def fryba_peak(n_modes: int = 200, dt: float = 1e-4) -> float:
    """Peak midspan deflection (m, < 0) of the undamped simply supported beam under the force while it
    is on the span and in the free vibration after (Fryba's modal series)."""
    t_cross = L / SPEED
    t = np.arange(0.0, 2 * t_cross + dt, dt)
    u = np.zeros_like(t)
    for n in range(1, n_modes + 1):
        w = (n * np.pi / L) ** 2 * np.sqrt(EI / MU)
        om = n * np.pi * SPEED / L
        a = 2 * FORCE / (MU * L) / (w * w - om * om)
        on = t <= t_cross
        q = np.where(on, a * (np.sin(om * t) - om / w * np.sin(w * t)), 0.0)
        # free vibration from the state at t_cross
        tc = t_cross
        q0 = a * (np.sin(om * tc) - om / w * np.sin(w * tc))
        v0 = a * (om * np.cos(om * tc) - om * np.cos(w * tc))
        q = np.where(on, q, q0 * np.cos(w * (t - tc)) + v0 / w * np.sin(w * (t - tc)))
        u += q * np.sin(n * np.pi / 2)
    return float(u.min())


ROOT = Path(__file__).resolve().parents[1]


def cli_env(tmp: Path, root: Path = ROOT) -> dict:
    """The environment of the timed ``vbi`` processes: this tree's code first on the path (not
    whichever checkout an editable install points to), bytecode written and read as a user's Python
    does (``PYTHONDONTWRITEBYTECODE`` dropped; the cache under ``tmp``, filled by the warm-up runs,
    so the shared tree gets no ``__pycache__``), and the FMU, unpacked-FMU and key caches under ``tmp``."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONDONTWRITEBYTECODE"}
    env["PYTHONPATH"] = os.pathsep.join([str(root), *filter(None, [os.environ.get("PYTHONPATH")])])
    env.update(PYTHONPYCACHEPREFIX=str(tmp / "pycache"), VBI_FMU_CACHE=str(tmp / "fmus"),
               VBI_UNPACK_CACHE=str(tmp / "unpacked"), VBI_KEY_CACHE=str(tmp / "keys"))
    return env


def _cli(args: list[str], cwd: Path, env: dict) -> tuple[float, str, float]:
    """Wall time, standard output and CPU time (user + system, the process and what it waited for:
    gnuplot) of one ``vbi`` process."""
    import resource

    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t = time.perf_counter()
    out = subprocess.run([sys.executable, "-m", "orchestrator.cli", *args], cwd=cwd, env=env, capture_output=True,
                         text=True, check=True).stdout
    wall = time.perf_counter() - t
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, out, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


#: The floor's interpreter runs (:func:`floor`): what each imports.
FLOOR = {"python": "pass", "python + numpy": "import numpy", "python + numpy + fmpy.fmi2": "import numpy, fmpy.fmi2"}


def floor(result, tmp: Path, env: dict) -> dict[str, float]:
    """One round of the floor of ``vbi run --default``: wall times (s) of the interpreter runs of
    :data:`FLOOR` and of gnuplot drawing ``result``'s plot.png from the moment it gets the data."""
    from orchestrator.cosim import plot

    out = {}
    for name, code in FLOOR.items():
        t = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], cwd=tmp, env=env, check=True)
        out[name] = time.perf_counter() - t
    if plot.plotter() == "gnuplot":
        plot.prestart()
        time.sleep(0.5)        # its start-up and warm-up done, as beside a run
        t = time.perf_counter()
        plot.start_plot(result, tmp / "floor.png").finish()
        out["gnuplot's plot after its data"] = time.perf_counter() - t
    return out


def run(repeats: int = 5, quick: bool = False) -> dict:
    """Every measurement of the section, interleaved where they compare."""
    import orchestrator as vbi
    from orchestrator.cosim.fmi.instances import InstancePool

    out: dict = {"load_start": os.getloadavg()}
    ref = fryba_peak()
    with tempfile.TemporaryDirectory(prefix="vbi_fixed_") as tmp:
        tmp = Path(tmp)
        case = tmp / "case.toml"
        case.write_text(scenario_text())
        env = cli_env(tmp)
        _cli(["run", str(case), "--no-plot", "-q", "--out", str(tmp / "o")], tmp, env)          # build + unpack
        for _ in range(2):    # build, then the caches filled (the key stamps are written for files > 2 s old)
            _cli(["run", "--default", "-q", "--out", str(tmp / "d")], tmp, env)
            time.sleep(2.0)
        scenario = vbi.load_scenario(case)
        system = vbi.to_system(scenario, tmp / "fmus")
        opts = vbi.run_options(scenario)
        pool = InstancePool(keep=True)
        vbi.Orchestrator(system, opts).run(instances=pool)
        from orchestrator.scenarios.builtin import DEFAULT

        default = vbi.parse_scenario_text(DEFAULT, source=None, base_dir=tmp)   # its result: the floor's plot
        default_result = vbi.Orchestrator(vbi.to_system(default, tmp / "fmus"), vbi.run_options(default)).run()
        cold, cold_wall, warm, first, fresh, ops, dflt, dflt_split, dflt_cpu = [], [], [], [], [], [], [], [], []
        floors: list[dict[str, float]] = []
        peak = {}
        for _ in range(repeats):                                             # interleaved
            w, _, _ = _cli(["run", str(case), "--no-plot", "-q", "--out", str(tmp / "o")], tmp, env)
            cold.append(json.loads((tmp / "o" / "summary.json").read_text())["wall_time_s"])
            cold_wall.append(w)
            r = vbi.Orchestrator(system, opts).run(instances=pool)
            first.append(r.wall_time_s)
            peak["vbi"] = float(r["monitor.mid.uz"].min())
            warm.append(statistics.median(vbi.Orchestrator(system, opts).run(instances=pool).wall_time_s
                                          for _ in range(SWEEP_RUNS)))
            fresh.append(vbi.Orchestrator(system, opts).run().wall_time_s)
            if opensees_beam.available():
                t = time.perf_counter()
                _, u, _ = opensees_beam.moving_forces([L], EI, MU, ELEMENTS, SPEED, [FORCE], [0.0], STEP, N_STEPS,
                                                      L / 2)
                ops.append(time.perf_counter() - t)
                peak["opensees"] = float(u.min())
            w, text, cpu = _cli(["run", "--default", "--out", str(tmp / "d")], tmp, env)
            dflt.append(w)
            dflt_cpu.append(cpu)
            dflt_split.append(_split(text))
            floors.append(floor(default_result, tmp, env))
        pool.close()
    med = statistics.median
    out.update(reference_peak=ref, peaks=peak, cold_s=med(cold), cold_wall_s=med(cold_wall), warm_s=med(warm),
               warm_first_s=med(first), warm_first_all=first,
               fresh_s=med(fresh), opensees_s=med(ops) if ops else None, default_s=med(dflt),
               default_split=dflt_split[sorted(range(len(dflt)), key=dflt.__getitem__)[len(dflt) // 2]],
               default_all=dflt, default_cpu_s=med(dflt_cpu), default_cpu_all=dflt_cpu,
               cold_all=cold, warm_all=warm, opensees_all=ops, repeats=repeats,
               default_floor={k: med(f[k] for f in floors) for k in floors[0]})
    out["growth"] = growth.run(spans=(12, 125) if quick else growth.SPANS, repeats=repeats, opensees=False,
                               build_budget_s=900.0)
    out["bridge_step"] = native_bridge_step.run(2000 if quick else 20000, max(3, repeats), ((10, 1), (200, 50)))
    out["load_end"] = os.getloadavg()
    return out


def targets(r: dict) -> list[tuple[str, str, str]]:
    rows = []
    err = {k: v / r["reference_peak"] - 1 for k, v in r["peaks"].items()}
    acc = "opensees" not in err or abs(err["vbi"]) <= abs(err["opensees"]) + 5e-4
    acc_text = ", ".join(f"{k} {100 * e:+.3f} %" for k, e in err.items())
    if r.get("opensees_s"):
        for what, key, want in (("single cold `vbi run` (summary wall_time_s)", "cold_s", 30.0),
                                ("warm run in process (instances kept, back to back as in a sweep)", "warm_s", 200.0)):
            ratio = r["opensees_s"] / r[key]
            also = (f"; the round's first warm run {1e3 * r['warm_first_s']:.2f} ms, "
                    f"{r['opensees_s'] / r['warm_first_s']:.1f}x") if key == "warm_s" and r.get("warm_first_s") else ""
            rows.append((f"{what} >= {want:.0f}x faster than OpenSeesPy's fastest, 100 elements, 1782 steps, equal "
                         "accuracy", f"{ratio:.1f}x ({1e3 * r[key]:.2f} vs {1e3 * r['opensees_s']:.1f} ms; peak error "
                         f"{acc_text}{also})", "met" if ratio >= want and acc else "**missed**"))
    rows.append(("`vbi run --default` under 0.5 s from process start, cached FMUs, plot included",
                 f"{r['default_s']:.2f} s ({r['default_split']})", "met" if r["default_s"] < 0.5 else "**missed**"))
    done = [g for g in r["growth"] if g["vbi_s"] is not None]
    if len(done) >= 2:
        g = done[-1]["vbi_s"] / done[0]["vbi_s"]
        rows.append((f"run time within 2x from {done[0]['dofs']} to {done[-1]['dofs']} DOF once reduced, "
                     "instantiation included",
                     f"{g:.2f}x ({1e3 * done[0]['vbi_s']:.2f} to {1e3 * done[-1]['vbi_s']:.2f} ms)",
                     "met" if g <= 2 else "**missed**"))
    for b in r["bridge_step"]:
        if (b["modes"], b["contacts"]) == (200, 50):
            rows.append(("native bridge step at (200 modes, 50 contacts) <= 20 µs from C",
                         f"{b['native_from_c_us']:.1f} µs", "met" if b["native_from_c_us"] <= 20 else "**missed**"))
    return rows


def markdown(r: dict) -> str:
    ms = 1e3
    vbi_err = f"{100 * (r['peaks']['vbi'] / r['reference_peak'] - 1):+.3f} %"
    rows = [[f"vbi, cold `vbi run` (summary wall_time_s; the process: {r['cold_wall_s']:.2f} s)",
             f"{ms * r['cold_s']:.2f}", vbi_err],
            [f"vbi, warm in process, instances kept and reset, {SWEEP_RUNS} back to back (a sweep)",
             f"{ms * r['warm_s']:.2f}", "same run"],
            ["vbi, warm in process, instances kept and reset, the round's first (after the cold run and OpenSees)",
             f"{ms * r['warm_first_s']:.2f}" if r.get("warm_first_s") else "-", "same run"],
            ["vbi, warm in process, fresh instances", f"{ms * r['fresh_s']:.2f}", "same run"]]
    if r.get("opensees_s"):
        rows.append(["OpenSeesPy full FE, Linear -factorOnce, BandSPD (build + analyze)", f"{ms * r['opensees_s']:.1f}",
                     f"{100 * (r['peaks']['opensees'] / r['reference_peak'] - 1):+.3f} %"])
    body = table(["run", "time (median, ms)", "peak midspan deflection vs Fryba (200 modes)"], rows)
    g = table(["spans x 40 elements", "free DOFs", "vbi run incl. instantiation (median, ms)", "/ smallest"],
              [[x["spans"], x["dofs"], f"{ms * x['vbi_s']:.2f}" if x["vbi_s"] else "-",
                f"{x['vbi_growth']:.2f}" if x.get("vbi_growth") else "-"] for x in r["growth"]])
    b = table(["modes", "contacts", "native from C (µs)", "native from Python (µs)"],
              [[x["modes"], x["contacts"], f"{x['native_from_c_us']:.2f}", f"{x['native_from_python_us']:.2f}"]
               for x in r["bridge_step"]])
    return (f"The case: 25 m simply supported beam, {ELEMENTS} elements, {MODES} modes, one force of 100 kN at {SPEED} "
            f"m/s (alpha = {SPEED / (2 * L * np.pi / (2 * L ** 2) * np.sqrt(EI / MU)):.3f} on this beam, f1 = "
            f"{np.pi / (2 * L ** 2) * np.sqrt(EI / MU):.3f} Hz), {STEP * 1e3:g} ms steps, {N_STEPS} steps; medians of "
            f"{r['repeats']} interleaved rounds (each: a cold `vbi run` process, the warm runs, OpenSees, `vbi run "
            f"--default`). Load average {' / '.join(f'{x:.2f}' for x in r['load_start'])} at the start, "
            f"{' / '.join(f'{x:.2f}' for x in r['load_end'])} at the end.\n\n{body}\n\n"
            f"`vbi run --default` from process start (plot included): median {r['default_s']:.2f} s of "
            f"{', '.join(f'{x:.2f}' for x in r['default_all'])}" +
            (f" (CPU, the process and gnuplot: median {r['default_cpu_s']:.2f} s of "
             f"{', '.join(f'{x:.2f}' for x in r['default_cpu_all'])})" if r.get("default_cpu_all") else "") +
            f"; the split it printed (median run): {r['default_split']}" +
            ("; its floor (medians): " + ", ".join(f"{k} {v:.3f} s" for k, v in r["default_floor"].items())
             if r.get("default_floor") else "") +
            f"\n\nGrowth (bench/growth.py, 408 steps, 10 modes, a whole `Orchestrator.run()` "
            f"with fresh instances):\n\n{g}\n\nNative bridge step (bench/native_bridge_step.py):\n\n{b}")


def _split(text: str) -> str:
    return next(line.strip() for line in text.splitlines() if line.strip().startswith("time:"))


def default_against(other: Path, repeats: int = 5) -> dict[str, dict]:
    """``vbi run --default`` of this tree and of ``other`` in interleaved rounds, each tree with its own
    caches (filled first): per tree the median wall and CPU time (s) and the median run's split."""
    trees = {"this tree": ROOT, str(other): Path(other).resolve()}
    runs: dict[str, list] = {name: [] for name in trees}
    with tempfile.TemporaryDirectory(prefix="vbi_default_") as tmp:
        homes = {name: Path(tmp) / f"tree{k}" for k, name in enumerate(trees)}
        envs = {name: cli_env(homes[name], root) for name, root in trees.items()}
        for name in trees:
            homes[name].mkdir()
            for _ in range(2):    # build, then the caches filled (key stamps: files > 2 s old)
                _cli(["run", "--default", "-q", "--out", str(homes[name] / "d")], homes[name], envs[name])
                time.sleep(2.0)
        for _ in range(repeats):
            for name in trees:
                runs[name].append(_cli(["run", "--default", "--out", str(homes[name] / "d")], homes[name], envs[name]))
    med = statistics.median
    return {name: dict(wall_s=med(w for w, _, _ in rs), cpu_s=med(c for _, _, c in rs), walls=[w for w, _, _ in rs],
                       split=_split(sorted(rs, key=lambda x: x[0])[len(rs) // 2][1])) for name, rs in runs.items()}


#: A warm-run child (:func:`warm_against`): section 11's case run back to back in one process on the tree first
#: on its path; prints each run's wall_time_s and the process's CPU time per run (s) as JSON.
_WARM_CHILD = """
import json, sys, time
import orchestrator as vbi
from orchestrator.cosim.fmi.instances import InstancePool
case, fmus, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
s = vbi.load_scenario(case)
system, opts, pool = vbi.to_system(s, fmus), vbi.run_options(s), InstancePool(keep=True)
vbi.Orchestrator(system, opts).run(instances=pool)
walls, cpus = [], []
for _ in range(n):
    c = time.process_time()
    walls.append(vbi.Orchestrator(system, opts).run(instances=pool).wall_time_s)
    cpus.append(time.process_time() - c)
print(json.dumps({"wall": walls, "cpu": cpus}))
"""


def warm_against(other: Path, repeats: int = 5, runs: int = 200) -> dict[str, dict]:
    """Warm runs (section 11's case, ``runs`` back to back in a process, instances kept) of this tree and of
    ``other`` in interleaved rounds, each tree in its own processes and caches: per tree the median over the
    rounds of each round's median and minimum ``wall_time_s`` and of the CPU time per run (its
    ``Orchestrator(...)`` included), s."""
    trees = {"this tree": ROOT, str(other): Path(other).resolve()}
    got: dict[str, list[dict]] = {name: [] for name in trees}
    with tempfile.TemporaryDirectory(prefix="vbi_warm_") as tmp:
        case = Path(tmp) / "case.toml"
        case.write_text(scenario_text())
        homes = {name: Path(tmp) / f"tree{k}" for k, name in enumerate(trees)}
        for home in homes.values():
            home.mkdir()
        for r in range(repeats + 1):           # round 0 builds the FMUs and fills the caches: not counted
            for name, root in trees.items():
                out = subprocess.run([sys.executable, "-c", _WARM_CHILD, str(case), str(homes[name] / "fmus"),
                                      str(runs if r else 1)], cwd=homes[name], env=cli_env(homes[name], root),
                                     capture_output=True, text=True, check=True).stdout
                if r:
                    got[name].append(json.loads(out.splitlines()[-1]))
    med = statistics.median
    return {name: dict(wall_s=med(med(g["wall"]) for g in gs), min_s=med(min(g["wall"]) for g in gs),
                       cpu_s=med(med(g["cpu"]) for g in gs)) for name, gs in got.items()}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--json", type=Path, default=None)
    ap.add_argument("--default-against", type=Path, default=None, metavar="OTHER_TREE")
    ap.add_argument("--warm-against", type=Path, default=None, metavar="OTHER_TREE")
    args = ap.parse_args(argv)
    for opt in ("default_against", "warm_against"):
        tree = getattr(args, opt)
        if tree is not None and not (tree / "orchestrator").is_dir():
            ap.error(f"--{opt.replace('_', '-')} {tree}: not a vbi-cosim checkout (expected a folder with "
                     "orchestrator/ in it)")
    if args.warm_against is not None:
        load = os.getloadavg()
        w = warm_against(args.warm_against, args.repeats)
        print(f"Machine: {machine()}; load {load[0]:.2f} -> {os.getloadavg()[0]:.2f}\n\n" + table(
            ["warm run of", "wall_time_s (median of round medians, ms)", "(median of round minima, ms)",
             "CPU per run incl. Orchestrator() (ms)"],
            [[k, f"{1e3 * v['wall_s']:.3f}", f"{1e3 * v['min_s']:.3f}", f"{1e3 * v['cpu_s']:.3f}"]
             for k, v in w.items()]))
        return 0
    if args.default_against is not None:
        load = os.getloadavg()
        d = default_against(args.default_against, args.repeats)
        print(f"Machine: {machine()}; load {load[0]:.2f} -> {os.getloadavg()[0]:.2f}\n\n" + table(
            ["`vbi run --default` of", "wall (median, s)", "CPU (median, s)", "walls (s)", "split (median run)"],
            [[k, f"{v['wall_s']:.3f}", f"{v['cpu_s']:.3f}", ", ".join(f"{w:.2f}" for w in v["walls"]), v["split"]]
             for k, v in d.items()]))
        return 0
    r = run(args.repeats, args.quick)
    print(f"Machine: {machine()}\n\n{markdown(r)}\n\n" + table(["target", "measured", ""], targets(r)))
    if args.json:
        args.json.write_text(json.dumps(r, indent=1, default=float))
    return 0


if __name__ == "__main__":
    code = main()
    sys.stdout.flush()
    os._exit(code)
