"""bench/sweep_rate.py runs at a tiny size (no timing asserted), so it cannot rot."""

from bench import sweep_rate


def test_sweep_rate_benchmark_runs(tmp_path):
    rows, n_builds = sweep_rate.measure("A1", "108", [1], tmp_path)
    assert n_builds == 1 and rows[0]["runs"] == 1 and rows[0]["runs_per_min"] > 0
    assert "runs/min" in sweep_rate.markdown(rows, "A1", "108", n_builds)
