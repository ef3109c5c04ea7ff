"""End to end: the Snakemake workflow on a small copy of the demo cohort (p01, p03, p07).

Two from-scratch runs into two results folders (``_workflow.workflow_runs``,
shared with test_faults) back every test here: the outputs, determinism
across the runs, the no-op rerun, and the incremental dry-run after adding a
participant. Strict mode and layout errors are checked with one ingest job
and a dry-run.
"""

from __future__ import annotations

import csv
import json
import re
import shutil
from pathlib import Path

import polars as pl
import pytest

from carefulness.pipeline.classify import CLASSIFIERS

from _workflow import (  # noqa: F401 - workflow_runs is a fixture
    COHORT,
    KEYS,
    REPO,
    add_participant,
    differing,
    dry_run_jobs,
    participants_tsv,
    result_files,
    snakemake,
    workflow_runs,
)

pytestmark = pytest.mark.xdist_group("workflow")


@pytest.fixture(scope="module")
def wf(workflow_runs):
    return workflow_runs


def truth() -> list[dict[str, str]]:
    """The generator's ground truth for every file of the cohort (one row per file)."""
    with (REPO / "logs" / "synthetic_truth.tsv").open(encoding="utf-8") as fh:
        return [r for r in csv.DictReader(fh, delimiter="\t") if r["participant"] in COHORT]


def key_of(rel: str) -> tuple[str, ...]:
    return Path(rel).with_suffix("").parts


def test_rejected_lists_the_bad_files_with_reasons(wf) -> None:
    rows = list(csv.DictReader((wf["a"] / "ingest" / "rejected.tsv").open(encoding="utf-8"), delimiter="\t"))
    want = {r["path"]: r["reject"] for r in truth() if r["reject"]}
    # p01: truncated; p03: near-static, damaged (frozen then a jump back), too short, a single row
    assert len(want) == 5
    got = {r["source"]: r for r in rows}
    assert len(got) == len(rows)  # each file once
    assert set(got) == set(want)
    for src, r in got.items():
        assert r["status"] == "rejected" and r["stage"] in ("ingest", "kinematics")
        assert src in r["reason"], r["reason"]  # the reason names the file (file[:line]: why)
        assert len(r["reason"]) > len(str(wf["logs"] / src)) + 10
    assert "truncated" in got["p01/plastic-cup/full/5.csv"]["reason"]


def test_trials_are_the_accepted_files(wf) -> None:
    trials = pl.read_parquet(wf["a"] / "trials.parquet")
    summary = pl.read_parquet(wf["a"] / "trial_summary.parquet")
    want = {key_of(r["path"]) for r in truth() if not r["reject"]}
    files = {tuple(f.relative_to(wf["logs"]).with_suffix("").parts) for f in wf["logs"].glob("*/*/*/*.*")}
    assert want <= files and len(files) == len(truth())
    assert set(summary.select(KEYS).iter_rows()) == want
    assert summary.height == len(want)
    assert set(trials.select(KEYS).unique().iter_rows()) == want
    assert set(trials["participant"].unique()) == set(COHORT)
    assert trials.filter(pl.col("participant") == "p07")["task"].unique().to_list() == ["pick-place"]
    assert trials["synthetic"].all()


def test_models_fitted_on_the_split(wf) -> None:
    for label in ("not_careful", "careful"):
        doc = json.loads((wf["a"] / "folds" / "paper" / "models" / f"{label}.json").read_text(encoding="utf-8"))
        text = json.dumps(doc)
        # provenance: only p01 red-cup trials of this label trained the model
        keys = re.findall(r'"(p\d\d/[^/"]+/(?:empty|full)/[^/"]+)"', text)
        assert keys, "the model file lists its training trials"
        cond = "empty" if label == "not_careful" else "full"
        assert all(k.startswith(f"p01/red-cup/{cond}/") for k in keys), keys


def test_report_files_exist(wf) -> None:
    report = wf["a"] / "report"
    for rel in ("predictions.csv", "confusion.csv", "confusion.md", "anticipation.csv", "by_participant.csv",
                "by_object.csv", "fig2_duration_speed.csv"):
        assert (report / rel).stat().st_size > 0, rel
    for stem in ("fig2_duration_speed", "fig4_models", "fig5_beliefs", "fig6_confusion", "anticipation"):
        for ext in ("png", "svg"):
            assert (report / "figures" / f"{stem}.{ext}").stat().st_size > 1000, f"{stem}.{ext}"
    md = (report / "confusion.md").read_text(encoding="utf-8")
    assert "SYNTHETIC" in md  # made from the synthetic cohort, and it says so
    pred = pl.read_csv(report / "predictions.csv", schema_overrides={"trial": pl.String})
    summary = pl.read_parquet(wf["a"] / "trial_summary.parquet")
    # every trial once per fold kind (the paper's split, leave-one-participant-out), mode and classifier
    assert set(pred["fold"]) == {"paper", "lopo"} and set(pred["mode"]) == {"causal", "offline"}
    assert set(pred["classifier"]) == set(CLASSIFIERS)
    per = pred.group_by("fold", "mode", "classifier").agg(pl.len(), pl.struct(KEYS).n_unique().alias("trials"))
    assert per.height == 2 * 2 * len(CLASSIFIERS)
    assert (per["len"] == summary.height).all() and (per["trials"] == summary.height).all()
    paper = pred.filter(pl.col("fold") == "paper")
    assert set(paper["split"]) == {"train", "test", "pick-place"}
    lopo = pred.filter(pl.col("fold") == "lopo")
    assert set(lopo["split"]) == {"lopo", "pick-place"}
    assert set(lopo.filter(pl.col("split") == "pick-place")["participant"]) == {"p07"}
    assert set(pred.filter(pl.col("split") == "train")["participant"]) == {"p01"}
    assert set(pred.filter(pl.col("split") == "train")["object"]) == {"red-cup"}


def test_no_temporaries_left(wf) -> None:
    leftovers = [p for p in wf["a"].rglob("*") if p.is_file() and p.name != ".snakemake_timestamp"
                 and (p.name.startswith(".") or ".tmp" in p.name)]
    assert leftovers == []


def test_second_run_is_a_no_op(wf) -> None:
    res = snakemake(wf["logs"], wf["a"], "-n")
    assert res.returncode == 0, res.stderr
    assert "Nothing to be done" in res.stdout + res.stderr
    assert dry_run_jobs(res.stdout + res.stderr) == []


def test_rerun_from_scratch_is_byte_identical(wf) -> None:
    a, b = wf["a"], wf["b"]
    # Logs and benchmarks differ (timings); everything else, byte for byte.
    compared = result_files(a)
    assert any(f.suffix == ".png" for f in compared) and any(f.suffix == ".json" for f in compared)
    assert any(f.suffix == ".mcap" for f in compared) and any(f.suffix == ".md" for f in compared)
    assert differing(a, b) == ([], [])


def test_strict_mode_fails_on_the_bad_file(wf) -> None:
    results = wf["base"] / "results_strict"
    # Snakemake reads --config values with YAML's BaseLoader; the start checks type them as the
    # schema asks, so `strict=true` (text) is the boolean, as `strict=True` is.
    res = snakemake(wf["logs"], results, config=("strict=true",), target=[str(results / "ingest" / "p01.tsv")])
    assert res.returncode != 0
    log = (results / "logs" / "ingest" / "p01.log").read_text(encoding="utf-8")
    assert "Traceback" not in log
    errors = [ln for ln in log.splitlines() if ln.startswith("error: ")]
    assert len(errors) == 1 and "p01/plastic-cup/full/5.csv" in errors[0], log
    assert errors[0].endswith("(strict: true makes every rejected file fatal)")
    # The job's error reaches the terminal (the default profile's show-failed-logs), not only the log.
    terminal = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    assert terminal == errors, res.stderr[-3000:]
    assert not (results / "ingest" / "p01.tsv").exists()


def test_folder_without_row_stops_at_start(wf) -> None:
    logs = wf["base"] / "logs_bad"
    (logs / "p07" / "blue-mug" / "empty").mkdir(parents=True)
    shutil.copy(REPO / "logs" / "p07" / "blue-mug" / "empty" / "1.csv", logs / "p07" / "blue-mug" / "empty" / "1.csv")
    shutil.copytree(logs / "p07", logs / "p99")
    participants_tsv(logs, ("p07", "p01"))  # p99: a folder without a row; p01: a row without a folder
    results = wf["base"] / "results_bad"
    res = snakemake(logs, results, "-n")
    assert res.returncode != 0
    tsv = logs / "participants.tsv"
    errors = [ln for ln in res.stderr.splitlines() if ln.startswith("error: ")]
    assert errors == [
        f"error: {tsv}: folder p99/ has no row in participants.tsv (add: p99<TAB>handover|pick-place<TAB>no<TAB>notes)",
        f"error: {tsv}:2: participant 'p01' has no folder {logs / 'p01'}",
    ], res.stderr
    assert "Traceback" not in res.stderr + res.stdout
    assert not results.exists()  # nothing ran


def test_adding_a_participant_runs_only_its_jobs(wf) -> None:
    logs = wf["logs"]
    add_participant(logs, "p08")
    try:
        res = snakemake(logs, wf["a"], "-n")
        assert res.returncode == 0, res.stderr
        jobs = dry_run_jobs(res.stdout + res.stderr)
    finally:
        shutil.rmtree(logs / "p08")
        participants_tsv(logs, COHORT)
    per_participant = {(r, p) for r, p in jobs if p is not None}
    assert {("ingest", "p08"), ("kinematics", "p08"), ("replay", "p08")} <= per_participant
    assert {p for _, p in per_participant} == {"p08"}, jobs  # nothing for p01, p03, p07
    aggregate = {r for r, p in jobs if p is None}
    assert "fit" not in aggregate and "train_set" not in aggregate  # a test participant does not refit
    assert {"trials", "report_classifiers"} <= aggregate
    assert aggregate <= {"trials", "report_classifiers", "fig2", "fig4"}, aggregate


def test_a_participant_recorded_as_ros2_bags_runs_through_the_whole_workflow(tmp_path: Path) -> None:
    """A participant whose trials are ROS 2 bags (both storages, /tf) dropped into logs/: ingest to the robot."""
    import numpy as np

    from _rosbag import write_bag
    from carefulness.io import mcap, read_trial
    from carefulness.trial import TrialId

    logs = tmp_path / "logs"
    shutil.copytree(REPO / "logs" / "p01", logs / "p01")
    bags = []
    for i, (cond, n) in enumerate((("empty", "1"), ("empty", "2"), ("full", "1"), ("full", "2"))):
        src = read_trial(REPO / "logs" / "p01" / "red-cup" / cond / f"{n}.csv", body="wrist",
                         identity=TrialId("p01", "red-cup", cond, n))
        ok = np.isfinite(src.position).all(axis=1)
        storage = ("mcap", "db3")[i % 2]
        f = write_bag(tmp_path / "bags" / f"{cond}{n}", storage, "tf",
                      motion_=(src.t[ok] - src.t[ok][0], src.position[ok], src.orientation[ok]))
        (logs / "r01" / "mug" / cond).mkdir(parents=True, exist_ok=True)
        bags.append(shutil.copy(f, logs / "r01" / "mug" / cond / f"{n}{f.suffix}"))
    participants_tsv(logs, ("p01",))
    with (logs / "participants.tsv").open("a", encoding="utf-8") as fh:
        fh.write("r01\thandover\tno\tROS 2 bags (rosbag2 MCAP and SQLite3)\n")
    res = tmp_path / "results"
    out = snakemake(logs, res, target=[str(res / "report" / "predictions.csv"), str(res / "rrd" / "r01")])
    assert out.returncode == 0, out.stderr[-4000:]
    ingest = pl.read_csv(res / "ingest" / "r01.tsv", separator="\t", schema_overrides={"trial": pl.String})
    assert ingest["status"].to_list() == ["accepted"] * 4, ingest
    for cond, n in (("empty", "1"), ("full", "2")):
        meta = mcap.read_metadata(res / "mcap" / "r01" / "mug" / cond / f"{n}.mcap")
        assert meta["source_format"].startswith("rosbag2-"), meta
    pred = pl.read_csv(res / "report" / "predictions.csv", schema_overrides={"trial": pl.String})
    mine = pred.filter((pl.col("participant") == "r01") & (pl.col("fold") == "paper") & (pl.col("mode") == "causal"))
    assert sorted(set(mine.select("condition", "trial").iter_rows())) == [
        ("empty", "1"), ("empty", "2"), ("full", "1"), ("full", "2")]
    assert set(mine["split"]) == {"test"} and mine["p_careful"].is_finite().all()
    assert sorted(p.relative_to(res / "rrd" / "r01").as_posix() for p in (res / "rrd" / "r01").rglob("*.rrd")) == [
        "mug/empty/1.rrd", "mug/empty/2.rrd", "mug/full/1.rrd", "mug/full/2.rrd"]
