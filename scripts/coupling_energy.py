"""Plot the interface energy residual (issue 14) of every scenario of the suite: docs/coupling_energy.png.

Runs every scenario in scenarios/ (the slow ``e2_*`` only with ``--slow``) with the energy
check off ([coupling] energy_limit = 0), plus the issue's near-rigid case (1e13 N/m,
Jacobi 1 ms) and its soft twin (1e6 N/m), and plots ``coupling.energy_residual`` over
time; prints the final residual of each::

    python scripts/coupling_energy.py [--slow] [--out docs/coupling_energy.png]
"""

from __future__ import annotations

import argparse
import dataclasses
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
CASE = """name = "issue 14, {k} N/m"
[bridge]
type = "beam"
spans = [20.0]
EI = 1e10
mass_per_length = 8000.0
elements_per_span = 20
modes = 10
damping_ratio = 0.0
[[bridge.monitor]]
name = "mid"
s = 10.0
[vehicle]
type = "sprung_mass"
speed = 30.0
mass = 10000.0
stiffness = {k}
damping = 1e3
[coupling]
step = 1e-3
scheme = "jacobi"
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--slow", action="store_true")
    ap.add_argument("--out", type=Path, default=ROOT / "docs" / "coupling_energy.png")
    args = ap.parse_args()
    import numpy as np
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    import orchestrator as vbi
    from orchestrator.scenarios.parse import load_scenario

    files = [p for p in sorted((ROOT / "scenarios").glob("*.toml")) if args.slow or not p.stem.startswith("e2_")]
    tmp = Path(tempfile.mkdtemp())
    for k in ("1e6", "1e13"):
        (tmp / f"issue14_{k}.toml").write_text(CASE.format(k=k))
        files.append(tmp / f"issue14_{k}.toml")
    fig = Figure(figsize=(9, 5))
    ax = fig.subplots()
    for f in files:
        sc = load_scenario(f)
        sc = dataclasses.replace(sc, coupling=dataclasses.replace(
            sc.coupling, energy=dataclasses.replace(sc.coupling.energy, limit=0.0)))
        try:
            r = vbi.run_scenario(sc)
        except Exception as exc:  # a failing run is plotted up to the failure
            r = exc.result  # type: ignore[attr-defined]
        if "coupling.energy_residual" not in r.series:
            continue
        e = r["coupling.energy_residual"]
        print(f"{f.stem:40s} final energy residual {e[-1]:.3e}")
        style = dict(lw=2.0, color="k" if "1e13" in f.stem else "g") if f.stem.startswith("issue14") else dict(lw=0.8)
        ax.semilogy(r.time, np.maximum(e, 1e-12), label=f.stem, **style)
    ax.set_xlabel("time (s)")
    ax.set_ylabel("interface energy residual |W_b - W_v| / ∫|P_b|")
    ax.axhline(0.1, color="r", ls="--", lw=1.0, label="default energy_limit")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=6, ncol=3, loc="lower right")
    fig.suptitle("Interface energy residual, scenario suite and the issue 14 near-rigid case")
    FigureCanvasAgg(fig)
    fig.tight_layout()
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
