"""Growth with FE size: the moving force of case 1 on viaducts of 10^3, 10^4 and 10^5 DOF.

Beam specs are limited to 2000 elements per span (finer Hermite meshes are
ill-conditioned), so the FE model grows by spans, not by refinement: continuous
viaducts of 25 m spans with 40 elements each (12, 125 and 1250 spans), supports at
every span end. The force crosses the first span only (the same 0.41 s as case 1),
the midspan of span 1 is monitored. vbi keeps 10 modes whatever the size: for the
long viaducts those are 10 modes of a dense cluster near the first span frequency,
so the DAF is *not* case 1's and is not compared with R1 here; OpenSees, the full FE
model, gives the reference response of each viaduct.

Per size: vbi build time (FE assembly, modal reduction, packaging) and reduction time
alone, vbi run time (median), OpenSees run time (median, sizes up to
``opensees_max_dofs``; a size whose first OpenSees run exceeds ``opensees_budget_s``
is run once and larger ones are skipped).

    python -m bench.growth [--repeats R] [--record]
"""

from __future__ import annotations

import argparse
import statistics
import tempfile
import time
from pathlib import Path

from bench import opensees_beam
from bench.common import machine, record, table
from bench.moving_force import L, OpenSees, VbiMovingForce

SPANS = (12, 125, 1250)
ELEMENTS_PER_SPAN = 40


def free_dofs(n_spans: int, n_el: int = ELEMENTS_PER_SPAN) -> int:
    """Free DOFs of the vbi FE model: (w, theta) per node, w fixed at the n_spans + 1 supports."""
    nodes = n_spans * n_el + 1
    return 2 * nodes - (n_spans + 1)


def _build(n_el: int, step: float, cache: str, n_sp: int, queue) -> None:
    """Child process: build the FMUs into ``cache``, report (build s, reduction s)."""
    vbi = VbiMovingForce(n_el, step, Path(cache), spans=(L,) * n_sp)
    queue.put((vbi.build_s, vbi.reduction_s))


def build_with_budget(n_el: int, step: float, cache: str, n_sp: int, budget_s: float):
    """(build s, reduction s) of a build in a child process, or None if it exceeds ``budget_s``."""
    import multiprocessing as mp
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_build, args=(n_el, step, cache, n_sp, queue))
    proc.start()
    try:
        return queue.get(timeout=budget_s)
    except Exception:   # queue.Empty: over budget (or the child failed)
        return None
    finally:
        if proc.is_alive():
            proc.terminate()
        proc.join()


def run(spans=SPANS, step: float = 1e-3, repeats: int = 5, opensees: bool | None = None,
        opensees_budget_s: float = 60.0, n_el: int = ELEMENTS_PER_SPAN, build_budget_s: float = 600.0,
        isolate: bool = True) -> list[dict]:
    """One row per size. A build (modal reduction) over ``build_budget_s`` is stopped and reported
    (``isolate``: builds run in a child process, which makes the budget possible)."""
    if opensees is None:
        opensees = opensees_beam.available()
    rows = []
    with tempfile.TemporaryDirectory() as cache:
        os_skip = not opensees
        for n_sp in spans:
            vbi = None
            if isolate:
                built = build_with_budget(n_el, step, cache, n_sp, build_budget_s)
                if built is not None:
                    vbi = VbiMovingForce(n_el, step, Path(cache), spans=(L,) * n_sp)    # from the cache just built
                    vbi.build_s, vbi.reduction_s = built
            else:
                vbi = VbiMovingForce(n_el, step, Path(cache), spans=(L,) * n_sp)
                built = (vbi.build_s, vbi.reduction_s)
            os_tool = None if os_skip else OpenSees(n_el, step, spans=(L,) * n_sp)
            times: dict[str, list[float]] = {"vbi": [], "opensees": []}
            daf: dict[str, float] = {}
            for k in range(repeats):                                 # interleaved
                if vbi is not None:
                    t = time.perf_counter()
                    daf["vbi"] = vbi.run()
                    times["vbi"].append(time.perf_counter() - t)
                if os_tool is not None and (k == 0 or times["opensees"][0] <= opensees_budget_s):
                    t = time.perf_counter()
                    daf["opensees"] = os_tool.run()
                    times["opensees"].append(time.perf_counter() - t)
            if os_tool is not None and times["opensees"][0] > opensees_budget_s:
                os_skip = True
            rows.append({"spans": n_sp, "dofs": free_dofs(n_sp, n_el), "budget_s": build_budget_s,
                         "build_s": built[0] if built else None, "reduction_s": built[1] if built else None,
                         "vbi_s": statistics.median(times["vbi"]) if times["vbi"] else None,
                         "vbi_daf": daf.get("vbi"),
                         "opensees_s": statistics.median(times["opensees"]) if times["opensees"] else None,
                         "opensees_runs": len(times["opensees"]), "opensees_daf": daf.get("opensees")})
            del vbi
    base = rows[0]["vbi_s"]
    for r in rows:
        r["vbi_growth"] = r["vbi_s"] / base if r["vbi_s"] is not None and base else None
    return rows


def markdown(rows: list[dict], repeats: int) -> str:
    body = table(["spans x 40 elements", "free DOFs", "vbi build (s)", "of which modal reduction (s)",
                  "vbi run (median, s)", "vbi run / smallest", "vbi u_mid / u_static", "OpenSees run (s)",
                  "OpenSees u_mid / u_static", "OpenSees / vbi"],
                 [[r["spans"], r["dofs"],
                   f"{r['build_s']:.2f}" if r["build_s"] is not None else f"stopped after {r['budget_s']:.0f} s",
                   f"{r['reduction_s']:.2f}" if r["reduction_s"] is not None else f"> {r['budget_s']:.0f}",
                   f"{r['vbi_s']:.4f}" if r["vbi_s"] is not None else "-",
                   f"{r['vbi_growth']:.2f}" if r["vbi_growth"] is not None else "-",
                   f"{r['vbi_daf']:.4f}" if r["vbi_daf"] is not None else "-",
                   (f"{r['opensees_s']:.3f}"
                    + ("" if r["opensees_runs"] >= repeats else f" ({r['opensees_runs']} run)"))
                   if r["opensees_s"] is not None else "not run",
                   f"{r['opensees_daf']:.4f}" if r["opensees_daf"] is not None else "-",
                   f"{r['opensees_s'] / r['vbi_s']:.2f}" if r["opensees_s"] is not None and r["vbi_s"] else "-"]
                  for r in rows])
    return ("The moving force of case 1 (first span only, 408 steps of 1 ms) on continuous viaducts of 25 m "
            "spans, 40 elements per span (the growth is in spans: beam specs stop at 2000 elements per span). "
            f"vbi keeps 10 modes at every size; its run time is a whole `Orchestrator.run()`. Medians of {repeats} "
            "interleaved runs. \"u_mid / u_static\" is the peak midspan deflection of span 1 over the static "
            "deflection of a simply supported 25 m span; on the viaducts 10 modes of a dense cluster are not a "
            "converged response (vbi and OpenSees differ there, the comparison is one of cost only).\n\n" + body)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--record", action="store_true")
    args = ap.parse_args(argv)
    rows = run(repeats=args.repeats)
    text = f"Machine: {machine()}\n\n" + markdown(rows, args.repeats)
    print(text)
    if args.record:
        record("Growth with FE size", text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
