"""The master-overhead benchmark runs (tiny size); no timing is asserted."""

from bench import master_overhead


def test_master_overhead_benchmark_runs_at_a_tiny_size(tmp_path):
    fmu = master_overhead.build_gains(tmp_path)
    rows = master_overhead.measure(steps=8, repeats=1, fmu=fmu)
    assert [r[0] for r in rows][:3] == ["bare loop, raw FMI C calls (floor)", "bare loop through fmpy's FMU2Slave API",
                                        "orchestrator jacobi, extrapolation 0"]
    assert len(rows) == 2 + len(master_overhead.SCHEMES)
    header, body = master_overhead.format_rows(rows)
    assert len(header) == 4 and len(body) == len(rows)
