"""The ingest benchmark runs and reports consistent figures (tiny size: a smoke test, not a timing)."""

from __future__ import annotations

from carefulness.bench.ingest import run


def test_bench_ingest_small() -> None:
    r = run(size_mb=0.3, repeats=1, seed=1)
    assert 0.15 < r["file_mb"] < 0.6 and r["columns"] > 50 and r["frames"] >= 240
    for key in ("read_trial_s", "polars_read_csv_s", "read_trial_mb_per_s", "polars_mb_per_s", "ratio"):
        assert r[key] > 0
    assert abs(r["ratio"] - r["read_trial_s"] / r["polars_read_csv_s"]) < 1e-12
    assert r["machine"]["cpu_count"] >= 1 and r["machine"]["polars"]
