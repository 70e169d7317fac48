"""Modal reduction time against FE size: viaducts of 25 m spans, 10^3 .. 10^6 DOF.

Continuous viaducts of equal 25 m spans (40 Hermite elements each, pinned at every
support) have the clustered spectra that make shift-invert Lanczos at shift 0 slow:
the first n_spans modes lie within a few percent of one frequency. Per size: the
reduction time of bridge_fmu's solver (what ``modal.solve_eigenmodes`` runs: algebraic
substructuring refined by subspace iteration, ``bridge_fmu/reduction/eigen_substructure.py``,
where it applies, else spectrum slicing with Sturm counts, ``bridge_fmu/reduction/eigen.py``)
for ``modes`` modes, its peak memory (resident set of the child process), the Sturm
check (modes below the last kept one = kept), and, up to ``baseline_max_dofs``,
slicing alone and the first method (one ``eigsh`` at shift 0 for all modes) side by
side in the same run. Each case runs in its own child process.

    python -m bench.reduction [--sizes 12 125 1250 12500]      (for the record: python -m bench --only 8 --record)
"""

from __future__ import annotations

import argparse
import multiprocessing as mp
import resource
import time

from bench.common import machine, table

SECTION = "Reduction time against FE size"
ELEMENTS_PER_SPAN = 40


def _case(n_spans: int, modes: int, method: str, queue) -> None:
    import numpy as np
    import scipy.sparse as sp
    import scipy.sparse.linalg as spla

    from bridge_fmu.model.fe import SUPPORTS, Beam, BeamSection, assemble_beam
    from bridge_fmu.reduction import eigen, eigen_substructure

    fe = assemble_beam(Beam([25.0] * n_spans, [BeamSection(4.8654e10, 18358.0)] * n_spans,
                            [SUPPORTS["pinned"]] * (n_spans + 1), ELEMENTS_PER_SPAN))
    extra = {}
    t0 = time.perf_counter()
    if method == "auto":      # what modal.solve_eigenmodes does: substructuring where it applies, else slicing
        found = eigen_substructure.substructured_eigenpairs(fe.K, fe.M, modes)
        w2, _, info = found if found is not None else eigen.lowest_eigenpairs(fe.K, fe.M, modes, None)
        check = info["sturm_check"]
        extra = {"method": info.get("method", "slicing"), "residual": info.get("residual")}
    elif method == "slicing":
        w2, _, info = eigen.lowest_eigenpairs(fe.K, fe.M, modes, None)
        check = info["sturm_check"]
    else:     # the previous method: eigsh at shift 0, diagonally scaled
        D = sp.diags(1.0 / np.sqrt(fe.K.diagonal()))
        Ks, Ms = sp.csc_matrix(D @ fe.K @ D), sp.csr_matrix(D @ fe.M @ D)
        lu = spla.splu(Ks)
        op = spla.LinearOperator(Ks.shape, matvec=lu.solve, dtype=float)
        w2, _ = spla.eigsh(Ks, k=modes, M=Ms, sigma=0.0, OPinv=op, which="LM")
        check = None
    seconds = time.perf_counter() - t0
    f = np.sqrt(np.sort(w2)) / (2 * np.pi)
    queue.put({"dofs": fe.K.shape[0], "seconds": seconds, "f_lo": float(f[0]), "f_hi": float(f[-1]),
               "sturm_check": check, "rss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024, **extra})


def run_case(n_spans: int, modes: int, method: str, budget_s: float) -> dict | None:
    ctx = mp.get_context("spawn")
    queue = ctx.Queue()
    proc = ctx.Process(target=_case, args=(n_spans, modes, method, queue))
    proc.start()
    try:
        return queue.get(timeout=budget_s)
    except Exception:       # over budget, or the child failed
        return None
    finally:
        proc.terminate()
        proc.join()


def run(sizes=(12, 125, 1250, 12500), modes: int = 200, modes_largest: int = 100,
        baseline_max_dofs: int = 120_000, budget_s: float = 900.0) -> list[list]:
    """One row per size: spans, DOFs, modes, bridge_fmu's solver s, peak RSS, Sturm count, kept band, method,
    slicing s, shift-0 eigsh s (the last two up to ``baseline_max_dofs``)."""
    rows = []
    for i, n in enumerate(sizes):
        m = modes_largest if i == len(sizes) - 1 and n >= 10_000 else modes
        new = run_case(n, m, "auto", budget_s)
        dofs = new["dofs"] if new else "?"
        baseline = bool(new) and new["dofs"] <= baseline_max_dofs
        sliced = run_case(n, m, "slicing", budget_s) if baseline and new["method"] != "slicing" else None
        old = run_case(n, m, "shift0", budget_s) if baseline else None
        method = "-" if not new else new["method"] + (f" (residual {new['residual']:.1e})" if new["residual"] else "")
        rows.append([n, dofs, m,
                     f"{new['seconds']:.2f}" if new else f"> {budget_s:g} (or failed)",
                     f"{new['rss_mb']:.0f}" if new else "-",
                     f"{new['sturm_check']}" if new else "-",
                     f"{new['f_lo']:.4f} .. {new['f_hi']:.4f}" if new else "-", method,
                     (f"{sliced['seconds']:.2f}" if sliced else "= left" if new and new["method"] == "slicing"
                      else f"> {budget_s:g}") if baseline else "not run",
                     (f"{old['seconds']:.2f}" if old else f"> {budget_s:g}") if baseline else "not run"])
        print(rows[-1], flush=True)
    return rows


def markdown(rows: list[list]) -> str:
    return (f"Viaducts of 25 m spans, {ELEMENTS_PER_SPAN} Hermite elements each, pinned at every support (the first "
            "n_spans modes lie within a few percent of one frequency); each case in its own process, run once (the "
            "times are single runs, not medians; further runs are in bench/notes.md). bridge_fmu's "
            "solver: algebraic substructuring (blocks of 120 DOFs, 4 fixed-interface modes each, the reduced problem "
            "sliced, then shift-invert subspace iteration to a relative residual <= 1e-5, Sturm-checked) where the "
            "model is banded, else spectrum slicing; slicing alone and the first method (one `eigsh` at shift 0) "
            "beside it up to 10^5 DOF. Target (issue 15): 200 modes of the 10^5-DOF "
            "viaduct in <= 20 s; 10^6 DOF to 100 modes within 24 GB.\n\n" +
            table(["spans", "DOFs", "modes", "bridge_fmu (s)", "peak RSS (MB)", "modes below the last kept (Sturm)",
                   "kept f (Hz)", "method", "slicing alone (s)", "eigsh shift 0 (s)"], rows))


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[12, 125, 1250, 12500], help="spans per viaduct")
    ap.add_argument("--modes", type=int, default=200)
    ap.add_argument("--modes-largest", type=int, default=100, help="modes for the largest size")
    ap.add_argument("--baseline-max-dofs", type=int, default=120_000)
    ap.add_argument("--budget", type=float, default=900.0, help="s per case")
    args = ap.parse_args(argv)
    rows = run(args.sizes, args.modes, args.modes_largest, args.baseline_max_dofs, args.budget)
    print(f"{machine()}, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}\n\n" + markdown(rows))


if __name__ == "__main__":
    main()
