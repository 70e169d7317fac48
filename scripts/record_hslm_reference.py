"""The independent maximum of the HSLM acceptance window (tests/assessment/test_hslm_15m.py).

``python scripts/record_hslm_reference.py`` computes, with the test's ``reference`` (the exact-mode
modal solution of tests/assessment/hslm_reference.py: a 2.5 km/h scan of HSLM-A1..A10, then a
bounded search to 0.02 km/h), the largest deck acceleration over 320 .. 360 km/h at the window's
damping, and writes it with what it was computed from to
tests/assessment/data/hslm_15m_window_reference.json: the damping ratio, the speeds, and the
SHA-256 of the reference's code (hslm_reference.py and the ``reference`` function). The window
test checks that its damping and that code are the recorded ones, then holds the assessment to the
stored value, train and speed (the scan is 2 to 3 s of CPU); ``pytest --run-slow
tests/assessment/test_hslm_15m.py`` computes it again and compares it with the file.
"""

from __future__ import annotations

import json
import sys
from datetime import date
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

OUT = ROOT / "tests" / "assessment" / "data" / "hslm_15m_window_reference.json"


def compute() -> dict:
    """The window's reference (value m/s^2, train, speed km/h) and what it was computed from."""
    from orchestrator.assessment import eurocode
    from tests.assessment import test_hslm_15m as t

    # the assessment's damping of the window's bridge (Table 6.6 + the additional damping at 15 m)
    zeta = eurocode.table_6_6_damping("prestressed", t.L) + eurocode.additional_damping(t.L)
    value, train, speed = t.reference(zeta, *t.WINDOW_KMH)
    return {"damping_ratio": zeta, "speeds_kmh": list(t.WINDOW_KMH), "code_sha256": t.reference_code_hash(),
            "value": float(value), "train": train, "speed_kmh": float(speed)}


def main() -> int:
    out = {"method": "tests/assessment/test_hslm_15m.reference (exact sine modes, tests/assessment/hslm_reference.py)",
           "made": date.today().isoformat(), **compute()}
    OUT.parent.mkdir(parents=True, exist_ok=True)
    OUT.write_text(json.dumps(out, indent=1) + "\n")
    print(f"{out['value']:.9g} m/s^2, {out['train']} at {out['speed_kmh']:.6g} km/h -> {OUT}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
