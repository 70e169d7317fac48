"""The benchmark code runs at a tiny size (no timing is asserted), so it cannot rot."""

from bench import bridge_step


def test_bridge_step_benchmark_runs():
    rows = bridge_step.run(steps=5, repeats=1, cases=((4, 1), (4, 3)))
    assert [r["case"] for r in rows] == ["bare fmpy + pythonfmu floor", "bridge FMU", "bridge FMU"]
    assert all(r["us_per_step"] > 0 for r in rows)
