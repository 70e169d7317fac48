"""Run the seeded input fuzz tests and sum up what they saw: mutated files, distinct messages.

    python3 scripts/fuzz_stats.py                    # CI's seed, CI's number of cases
    python3 scripts/fuzz_stats.py --seed 7 --scale 10 -n 2
    python3 scripts/fuzz_stats.py --messages         # also list every distinct message

Each fuzz test (tests/test_fuzz_*.py, engine in tests/fuzz_inputs.py) writes its case
count and its messages (numbers and paths stripped) into the folder of
``VBI_FUZZ_STATS``; this script sets it, runs pytest and prints
"N mutated files, M distinct messages" over all of them. The exit code is pytest's.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FILES = ["tests/test_fuzz_inputs.py", "tests/test_fuzz_commands.py", "tests/test_fuzz_fmu_files.py"]


def main(argv=None) -> int:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--seed", type=int, default=None, help="VBI_FUZZ_SEED (default: the tests' fixed seed)")
    p.add_argument("--scale", type=float, default=None, help="VBI_FUZZ_SCALE: multiply the number of cases")
    p.add_argument("-n", default="2", help="pytest-xdist workers (default 2, as in CI)")
    p.add_argument("--messages", action="store_true", help="list the distinct messages")
    args = p.parse_args(argv)
    with tempfile.TemporaryDirectory(prefix="vbi_fuzz_stats_") as folder:
        env = dict(os.environ, VBI_FUZZ_STATS=folder)
        if args.seed is not None:
            env["VBI_FUZZ_SEED"] = str(args.seed)
        if args.scale is not None:
            env["VBI_FUZZ_SCALE"] = str(args.scale)
        code = subprocess.call([sys.executable, "-m", "pytest", "-p", "no:cacheprovider", "-q", "-n", args.n,
                                "--durations=3", *FILES], cwd=ROOT, env=env)
        stats = [json.loads(f.read_text()) for f in sorted(Path(folder).glob("*.json"))]
    messages: dict[str, int] = {}
    for s in stats:
        for m, k in s["messages"].items():
            messages[m] = messages.get(m, 0) + k
    cases = sum(s["cases"] for s in stats)
    for s in stats:
        print(f"  {s['name']}: {s['cases']} mutated files, {len(s['messages'])} distinct messages, "
              f"exit codes {s['by_code']}, {len(s['failures'])} failure(s)")
    if args.messages:
        for m, k in sorted(messages.items()):
            print(f"  {k:5d}  {m}")
    seed = stats[0]["seed"] if stats else args.seed
    print(f"{cases} mutated files, {len(messages)} distinct messages (seed {seed}, {len(stats)} of {len(FILES)} "
          f"fuzz tests reported)")
    return code


if __name__ == "__main__":
    sys.exit(main())
