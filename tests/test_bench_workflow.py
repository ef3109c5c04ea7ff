"""Tests of carefulness.bench.workflow: the cohort scaling and the per-rule split (no workflow run here)."""

from __future__ import annotations

from pathlib import Path

import pytest

from carefulness.bench.workflow import per_rule_times, scaled_cohort
from carefulness.errors import CarefulnessError

REPO = Path(__file__).resolve().parents[1]


def test_a_scaled_cohort_repeats_every_participant_under_new_ids(tmp_path):
    n = scaled_cohort(REPO / "logs", tmp_path / "logs", 2)
    rows = (tmp_path / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()[1:]
    original = (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()[1:]
    assert n == len(rows) == 2 * len(original)
    ids = [r.split("\t")[0] for r in rows]
    assert len(set(ids)) == n and all((tmp_path / "logs" / i).is_dir() for i in ids)
    first = original[0].split("\t")[0]
    assert f"{first}x2" in ids
    assert sorted(p.name for p in (tmp_path / "logs" / f"{first}x2").rglob("*")) == sorted(
        p.name for p in (REPO / "logs" / first).rglob("*"))


def test_per_rule_sums_the_benchmark_files(tmp_path):
    b = tmp_path / "benchmarks"
    (b / "robot").mkdir(parents=True)
    head = "s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load\tcpu_time\n"
    (b / "robot" / "p01.tsv").write_text(head + "10.0\t0:00:10\t1\t1\t1\t1\t0\t0\t50\t8.0\n", encoding="utf-8")
    (b / "robot" / "p02.tsv").write_text(head + "5.0\t0:00:05\t1\t1\t1\t1\t0\t0\t50\t4.5\n", encoding="utf-8")
    (b / "fit.tsv").write_text(head + "2.0\t0:00:02\t1\t1\t1\t1\t0\t0\t50\t1.0\n", encoding="utf-8")
    out = per_rule_times(b)
    assert out == {"fit": {"jobs": 1, "wall_s": 2.0, "cpu_s": 1.0}, "robot": {"jobs": 2, "wall_s": 15.0, "cpu_s": 12.5}}


def test_robot_trials_counts_the_rows_of_the_robot_tables(tmp_path):
    import polars as pl

    from carefulness.bench.workflow import robot_trials

    (tmp_path / "robot").mkdir()
    pl.DataFrame({"trial": ["a", "b", "c"]}).write_parquet(tmp_path / "robot" / "p01.parquet")
    pl.DataFrame({"trial": ["d"]}).write_parquet(tmp_path / "robot" / "p02.parquet")
    (tmp_path / "robot" / "notes.txt").write_text("not a table", encoding="utf-8")
    assert robot_trials(tmp_path) == 4
    assert robot_trials(tmp_path / "nothing") == 0


def test_the_ratio_to_a_baseline_is_per_trial_and_none_without_trials():
    from carefulness.bench.workflow import over_baseline

    now = {"clean_s": 80.0, "robot_per_trial_s": {"wall": 0.3, "cpu": 0.28}}
    before = {"clean_s": 70.0, "robot_per_trial_s": {"wall": 0.45, "cpu": 0.4}}
    out = over_baseline(now, before)
    assert out["robot_per_trial_over_baseline"] == {"wall": 0.667, "cpu": 0.7}
    assert out["clean_over_baseline"] == round(80 / 70, 3)
    none = over_baseline(now, {"clean_s": 70.0, "robot_per_trial_s": {"wall": None, "cpu": None}})
    assert none["robot_per_trial_over_baseline"] == {"wall": None, "cpu": None}


def test_a_baseline_without_its_environment_is_refused_with_what_to_do(tmp_path):
    import pytest

    from carefulness.bench.workflow import run
    from carefulness.errors import CarefulnessError

    with pytest.raises(CarefulnessError, match=r"no \.venv/bin/snakemake; run `\./run workflow --help` there"):
        run(repo=REPO, scales=(1,), baseline=tmp_path)


def test_the_whole_run_cpu_counts_what_a_finished_child_and_its_own_child_used():
    import subprocess
    import sys

    from carefulness.bench.workflow import _children_cpu_s

    # A child that starts a grandchild burning CPU, waits for it, and prints the grandchild's own count.
    code = ("import resource, subprocess, sys; "
            "subprocess.run([sys.executable, '-c', 'sum(i * i for i in range(3_000_000))'], check=True); "
            "ru = resource.getrusage(resource.RUSAGE_CHILDREN); print(ru.ru_utime + ru.ru_stime)")
    before = _children_cpu_s()
    grandchild = float(subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                                      check=True).stdout)
    used = _children_cpu_s() - before
    assert grandchild > 0.05
    assert used >= grandchild - 1e-3


def test_the_robot_stage_alone_reruns_exactly_the_robot_outputs(tmp_path):
    from carefulness.bench.workflow import robot_alone_command

    with pytest.raises(CarefulnessError, match="no robot outputs"):
        robot_alone_command(tmp_path)
    (tmp_path / "robot").mkdir()
    for p in ("p02", "p01"):
        (tmp_path / "robot" / f"{p}.parquet").write_bytes(b"")
    cmd = robot_alone_command(tmp_path)
    assert cmd[:3] == ["--forcerun", "robot", "--"]
    assert cmd[3:] == [str(tmp_path / "robot" / "p01.parquet"), str(tmp_path / "robot" / "p02.parquet")]


def test_the_ratio_of_the_robot_stage_alone_is_reported_when_both_have_it():
    from carefulness.bench.workflow import over_baseline

    cur = {"robot_per_trial_s": {"wall": 0.2, "cpu": 0.1}, "clean_s": 70.0,
           "robot_alone": {"per_trial_s": {"wall": 0.15, "cpu": 0.16}}}
    base = {"robot_per_trial_s": {"wall": 0.4, "cpu": 0.4}, "clean_s": 140.0,
            "robot_alone": {"per_trial_s": {"wall": 0.45, "cpu": 0.48}}}
    r = over_baseline(cur, base)
    assert r["robot_alone_per_trial_over_baseline"] == {"wall": 0.333, "cpu": 0.333}
    without = {k: v for k, v in cur.items() if k != "robot_alone"}
    assert "robot_alone_per_trial_over_baseline" not in over_baseline(without, base)
