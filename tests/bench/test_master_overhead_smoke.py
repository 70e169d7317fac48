"""The master-overhead benchmark runs (tiny size); no timing is asserted."""

from bench import master_overhead


def test_master_overhead_benchmark_runs_at_a_tiny_size(tmp_path):
    fmu = master_overhead.build_gains(tmp_path)
    rows = master_overhead.measure(steps=8, repeats=1, fmu=fmu, native=True, cache=tmp_path / "fmus")
    names = [r[0] for r in rows]
    assert names[:2] == ["gains (pythonfmu): jacobi, extrapolation 0", "gains (pythonfmu): jacobi, extrapolation 1"]
    assert len(rows) in (len(master_overhead.SCHEMES), 3 * len(master_overhead.SCHEMES))  # native ones if they build
    # the floor replays the loop's own calls: Jacobi 0 on the pair makes 7 per step (4 get/set, 2 steps, and 2
    # record reads of which one comes with its FMU's last settle read, plan.settle_records)
    assert rows[0][4] == 7.0
    header, body = master_overhead.format_rows(rows)
    assert len(header) == 6 and len(body) == len(rows)
    assert [t[2] for t in master_overhead.target_rows(rows)][0] in ("met", "**missed**")
