"""A local load on the long viaduct: the component basis per span against global modes (issue 15).

The viaduct of the growth benchmark (section 2b: 1250 continuous spans of 25 m, 40
elements each, 98751 DOFs, pinned at every support, no damping) under case 1's
moving force (100 kN at alpha = 0.3 of a 25 m span, 61.4 m/s, 1 ms exchange steps),
now crossing spans 1 and 2 (815 steps). Responses: the deflection under the load
(``contact[1].uz``), the midspans of spans 1 and 2 (monitors) and of span 3 (never
loaded). References: the full-order FE model integrated here (:func:`newmark_reference`:
Newmark average acceleration on the full sparse M, K of bridge_fmu's beam, the
consistent load vector at the force's position every step, the deflection under
the load through the same interpolation) and OpenSeesPy's full FE time history of
the same beam (elasticBeamColumn, consistent mass, Newmark; one run per monitor),
which checks it. (The full route, ``route = "full"``, is not used at this size: its
FMU build takes minutes tabulating its path operator over 50 000 elements.) Bases:
``basis = "component"`` with a window of spans around the load (3 to 20 spans) and
2, 4, 8 fixed-interface modes per span, against the same number of the lowest
global modes (spectrum slicing), and 200 global modes.

    python -m bench.local_load [--spans 1250]      (for the record: python -m bench --only a --record)
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

from bench import opensees_beam
from bench.common import machine, table
from bench.growth import free_dofs
from bench.moving_force import EI, FORCE, MU, SPEED, L, Vbi, force_tables, n_steps_for

SPANS = 1250
ELEMENTS_PER_SPAN = 40
STEP = 1e-3
LOADED_SPANS = 2
MONITORS = {"mid1": 0.5 * L, "mid2": 1.5 * L, "mid3": 2.5 * L}
RESPONSES = ("contact[1].uz",) + tuple(f"monitor.{m}.uz" for m in MONITORS)
#: (window last span, modes per span): the component cases.
COMPONENT_CASES = ((3, 4), (5, 4), (10, 2), (10, 4), (10, 8), (20, 4))
GLOBAL_EXTRA = (200,)


def scenario(n_spans: int, bridge: str) -> str:
    monitors = "".join(f'[[bridge.monitor]]\nname = "{k}"\ns = {s}\n' for k, s in MONITORS.items())
    return f"""
[bridge]
type = "beam"
spans = [{", ".join([repr(L)] * n_spans)}]
EI = {EI}
mass_per_length = {MU}
elements_per_span = {ELEMENTS_PER_SPAN}
supports = [{", ".join(['"pinned"'] * (n_spans + 1))}]
damping_ratio = 0.0
{bridge}
{monitors}
{force_tables(LOADED_SPANS * L, STEP)}"""


def component_table(last: int, per_span: int) -> str:
    return f'basis = "component"\n[bridge.component]\nmodes_per_span = {per_span}\nspans = [1, {last}]'


def run_vbi(n_spans: int, bridge: str, cache: Path) -> dict:
    t = time.perf_counter()
    v = Vbi(scenario(n_spans, bridge), cache)
    build = time.perf_counter() - t
    t = time.perf_counter()
    res = v.run()
    out = {k: np.asarray(res[k]) for k in RESPONSES}
    out.update(build_s=build, reduction_s=v.reduction_s, run_s=time.perf_counter() - t)
    return out


def newmark_reference(n_spans: int) -> dict:
    """The full-order response: Newmark average acceleration on the whole FE model, from rest."""
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam

    t0 = time.perf_counter()
    fe = assemble_beam(Beam([L] * n_spans, [BeamSection(EI, MU)] * n_spans, [SUPPORTS["pinned"]] * (n_spans + 1),
                            ELEMENTS_PER_SPAN))
    K, M = sp.csc_matrix(fe.K), sp.csc_matrix(fe.M)
    h = STEP
    lu = spla.splu(sp.csc_matrix(K + (4 / h**2) * M))
    path, n = fe.paths[0], fe.n_dofs
    mon = path.load_vectors(np.array(list(MONITORS.values())), n)         # (n, monitors): w(s) = g(s)^T u
    steps = n_steps_for(LOADED_SPANS * L, SPEED, STEP)
    u, v, a = np.zeros(n), np.zeros(n), np.zeros(n)
    out = np.zeros((steps + 1, 1 + len(MONITORS)))
    for k in range(1, steps + 1):
        s = min(SPEED * k * h, path.length)
        g = path.load_vectors(np.array([s]), n)[:, 0]
        u1 = lu.solve(FORCE * g + M @ ((4 / h**2) * u + (4 / h) * v + a))
        v1 = (2 / h) * (u1 - u) - v
        a = (4 / h**2) * (u1 - u) - (4 / h) * v - a
        u, v = u1, v1
        out[k, 0] = g @ u
        out[k, 1:] = mon.T @ u
    res = {k: out[:, i] for i, k in enumerate(RESPONSES)}
    res["run_s"] = time.perf_counter() - t0
    return res


def run_opensees(n_spans: int) -> dict:
    out = {}
    n = n_steps_for(LOADED_SPANS * L, SPEED, STEP)
    t = time.perf_counter()
    for name, s in MONITORS.items():
        _, u, _ = opensees_beam.moving_forces([L] * n_spans, EI, MU, ELEMENTS_PER_SPAN, SPEED, [FORCE], [0.0],
                                              STEP, n, s)
        out[f"monitor.{name}.uz"] = u
    out["run_s"] = time.perf_counter() - t
    return out


def peak(u: np.ndarray) -> float:
    """The largest deflection in magnitude, with its sign."""
    return float(u[np.argmax(np.abs(u))])


def run(n_spans: int = SPANS, opensees: bool | None = None, component_cases=COMPONENT_CASES,
        global_extra=GLOBAL_EXTRA) -> dict:
    """Every case once (no repeats: the figures are accuracies; times are single runs)."""
    if opensees is None:
        opensees = opensees_beam.available()
    cases = {}
    with tempfile.TemporaryDirectory(prefix="vbi_local_") as tmp:
        cache = Path(tmp)
        cases["full"] = newmark_reference(n_spans)
        counts = []
        for last, per in component_cases:
            c = run_vbi(n_spans, component_table(last, per), cache)
            c.update(kind="component", window=last, per_span=per, modes=last * per + last)
            cases[f"component {last} {per}"] = c
            counts.append(c["modes"])
            print(f"component window 1..{last}, {per}/span: {c['modes']} modes, reduction {c['reduction_s']:.2f} s",
                  flush=True)
        for m in sorted(set(counts)) + list(global_extra):
            c = run_vbi(n_spans, f"modes = {m}", cache)
            c.update(kind="global", modes=m)
            cases[f"global {m}"] = c
            print(f"global {m} modes: reduction {c['reduction_s']:.2f} s", flush=True)
        if opensees:
            cases["opensees"] = run_opensees(n_spans)
    full = cases["full"]
    rows = []
    for name, c in cases.items():
        row = {"case": name, "kind": c.get("kind", name), "modes": c.get("modes"), "window": c.get("window"),
               "per_span": c.get("per_span"), "reduction_s": c.get("reduction_s"), "run_s": c["run_s"],
               "peaks": {k: peak(c[k]) for k in RESPONSES if k in c}}
        if name not in ("full", "opensees"):
            row["err_full"] = {k: peak(c[k]) / peak(full[k]) - 1 for k in RESPONSES}
            row["l2_full"] = float(np.linalg.norm(c["monitor.mid1.uz"] - full["monitor.mid1.uz"])
                                   / np.linalg.norm(full["monitor.mid1.uz"]))
            if "opensees" in cases:
                o = cases["opensees"]
                row["err_opensees"] = {k: peak(c[k]) / peak(o[k]) - 1 for k in RESPONSES if k in o}
        rows.append(row)
    return {"spans": n_spans, "dofs": free_dofs(n_spans, ELEMENTS_PER_SPAN), "rows": rows}


def _pct(x) -> str:
    return "-" if x is None else f"{100 * x:+.2f} %"


def markdown(result: dict) -> str:
    rows = result["rows"]
    by = {r["case"]: r for r in rows}
    full, ops = by["full"], by.get("opensees")
    ref = [["full-order FE (bridge_fmu's M, K; Newmark average acceleration, 1 ms)", f"{full['run_s']:.1f}"] +
           [f"{1e3 * full['peaks'][k]:.4f}" for k in RESPONSES]]
    if ops:
        ref.append(["OpenSeesPy full FE (one run per monitor)", f"{ops['run_s']:.1f}", "-"] +
                   [f"{1e3 * ops['peaks'][k]:.4f}" for k in RESPONSES[1:]])
    ref_md = table(["full-order reference", "run (s)", "peak u under the load (mm)"] +
                   [f"peak u {m} (mm)" for m in MONITORS], ref)
    body = []
    for r in rows:
        if r["case"] in ("full", "opensees"):
            continue
        name = (f"component, spans 1..{r['window']}, {r['per_span']} per span" if r["kind"] == "component"
                else "global (lowest eigenmodes)")
        e, eo = r["err_full"], r.get("err_opensees", {})
        body.append([name, r["modes"], f"{r['reduction_s']:.2f}", f"{r['run_s']:.2f}"] +
                    [_pct(e[k]) for k in RESPONSES] + [f"{100 * r['l2_full']:.2f} %"] +
                    [_pct(eo.get(k)) for k in RESPONSES[1:]])
    cmp_md = table(["basis", "modes", "reduction (s)", "run (s)", "under the load vs full"] +
                   [f"{m} vs full" for m in MONITORS] + ["mid1 history, rel. L2 vs full"] +
                   [f"{m} vs OpenSees" for m in MONITORS], body)
    return (f"The growth viaduct of section 2b ({result['spans']} spans of 25 m, 40 elements each, {result['dofs']} "
            f"DOFs, pinned supports, undamped) under case 1's force (100 kN, alpha = 0.3, {SPEED:.2f} m/s) crossing "
            f"spans 1 and 2 ({n_steps_for(LOADED_SPANS * L, SPEED, STEP)} steps of 1 ms): the peak deflection (largest "
            "magnitude) under the load (`contact[1].uz`) and at the midspans of spans 1, 2 and 3 (span 3 is never "
            "loaded), each basis against the full-order references (relative errors), and the relative L2 error of "
            "the whole mid1 history. `basis = \"component\"`: fixed-interface modes per span of the window plus the "
            "constraint modes of its support rotations (the rest of the viaduct statically condensed); global: the "
            "same number of the lowest eigenmodes. Single runs (times indicative; the reduction is the build's "
            "modal reduction).\n\n" + ref_md + "\n\n" + cmp_md)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--spans", type=int, default=SPANS)
    ap.add_argument("--no-opensees", action="store_true")
    args = ap.parse_args(argv)
    res = run(args.spans, opensees=False if args.no_opensees else None)
    print(f"{machine()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n\n" + markdown(res))


if __name__ == "__main__":
    main()
