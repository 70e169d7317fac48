"""Benchmarks: each module prints a table and can record it in BENCHMARKS.md."""
