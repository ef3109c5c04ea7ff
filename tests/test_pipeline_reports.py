"""Tests of carefulness.pipeline.reports: the classifier report and summary.md from the tiny cohort's replay.

The replay (tests/conftest.py tiny_replay) of p03 and p07 with the paper's fold and lopo-p03.
"""

from __future__ import annotations

import json
from pathlib import Path

import polars as pl
import pytest

from carefulness.io.tables import write_csv
from carefulness.pipeline import reports
from carefulness.pipeline.classify import CLASSIFIERS
from carefulness.report import scores, tables
from carefulness.report.summary import HEADLINE_BEGIN, HEADLINE_END
from carefulness.schema import PREDICTIONS, TRIAL_KEY, names

PEOPLE = ("p03", "p07")


@pytest.fixture(scope="module")
def report(tiny_replay, tiny_folds, tmp_path_factory) -> dict:
    out = tmp_path_factory.mktemp("report")
    rep = out / "report"
    run = tiny_replay["out"]
    folds = [tiny_folds["fold_dir"]["paper"], tiny_folds["fold_dir"]["lopo-p03"]]
    facts = reports.classifier_report([run / f"{p}.parquet" for p in PEOPLE],
                                      [run / f"{p}.anticipation.parquet" for p in PEOPLE],
                                      [tiny_replay[p]["dir"] for p in PEOPLE], folds, tiny_folds["cfg"], rep)
    return {"facts": facts, "rep": rep, "out": out, "folds": folds}


def test_classifier_report_writes_every_table(report, tiny_replay) -> None:
    rep = report["rep"]
    pred = pl.concat([tiny_replay[p]["pred"] for p in PEOPLE])
    n_trials = pred.select(*TRIAL_KEY).unique().height
    assert report["facts"] == {"n_trials": n_trials, "synthetic": True}
    for f in ("predictions.csv", "headline.csv", "confusion.csv", "confusion.md", "anticipation.csv",
              "calibration.csv", "reliability.csv", "decisions.csv", "by_participant.csv", "by_object.csv",
              "hyperparameters.csv", "selection.csv"):
        assert (rep / f).is_file() and (rep / f).stat().st_size > 0, f
    for stem in ("fig6_confusion", "fig5_beliefs", "anticipation"):
        for ext in ("png", "svg"):
            assert (rep / "figures" / f"{stem}.{ext}").is_file(), (stem, ext)
    csv = pl.read_csv(rep / "predictions.csv")
    assert csv.columns == names(PREDICTIONS) and csv.height == pred.height
    assert csv.select(*TRIAL_KEY, "fold", "mode", "classifier").rows() == sorted(
        pred.select(*TRIAL_KEY, "fold", "mode", "classifier").rows())


def test_headline_csv_is_the_headline_of_the_predictions(report, tiny_replay, tiny_folds) -> None:
    cfg = tiny_folds["cfg"]
    pred = reports.read_predictions([tiny_replay["out"] / f"{p}.parquet" for p in PEOPLE])
    want = scores.headline(pred, cfg["evaluation"]["early_s"], cfg["evaluation"]["bootstrap"], cfg["seed"])
    got = pl.read_csv(report["rep"] / "headline.csv")
    assert got.columns == want.columns and got.height == want.height
    key = ["fold", "set", "mode", "classifier"]
    for a, b in zip(got.sort(key).iter_rows(named=True), want.sort(key).iter_rows(named=True)):
        for k, v in b.items():
            assert a[k] == (pytest.approx(v, abs=1e-4) if isinstance(v, float) else v), k
    # every classifier, causal and offline, on the lopo set (p03) and pick and place of both folds (p07)
    sets = {(r["fold"], r["set"], r["mode"]) for r in got.iter_rows(named=True)}
    assert {("lopo", "lopo", m) for m in ("causal", "offline")} <= sets
    assert {("paper", "pick-place", "causal"), ("lopo", "pick-place", "causal")} <= sets
    assert set(got["classifier"]) == set(CLASSIFIERS)


def test_hyperparameters_are_the_folds_selection(report) -> None:
    hp = pl.read_csv(report["rep"] / "hyperparameters.csv")
    assert hp["fold"].to_list() == ["lopo-p03", "paper"]  # folder order
    for row in hp.iter_rows(named=True):
        chosen = json.loads((Path(report["folds"][0]).parent / row["fold"] / "selection.json").read_text())
        for k in ("n_components", "eps", "paper_commit", "transfer_calibration", "objective"):
            assert row[k] == chosen[k], k
        assert row["set_not_chosen"] == ", ".join(chosen["set_not_chosen"])
    sel = pl.read_csv(report["rep"] / "selection.csv")
    assert set(sel["fold"]) == {"paper", "lopo-p03"}


def test_summary_from_the_report_tables(report, tiny_replay, tiny_folds, tmp_path: Path) -> None:
    """summary.md reads the report folder and the paper fold's models: causal and offline side by side."""
    res = tmp_path / "results"
    rep = res / "report"
    rep.mkdir(parents=True)
    for f in report["rep"].glob("*.*"):
        (rep / f.name).write_bytes(f.read_bytes())
    (res / "folds" / "paper" / "models").mkdir(parents=True)
    for f in (tiny_folds["fold_dir"]["paper"] / "models").glob("*.json"):
        (res / "folds" / "paper" / "models" / f.name).write_bytes(f.read_bytes())
    (res / "ingest").mkdir()
    (res / "ingest" / "rejected.tsv").write_bytes((tiny_folds["res"] / "ingest" / "rejected.tsv").read_bytes())
    # the robot's tables, as the robot report writes them (no simulation here)
    pred = reports.read_predictions([tiny_replay["out"] / f"{p}.parquet" for p in PEOPLE])
    t1, _ = tables.table_i(pred, "paper", True)
    write_csv(t1, rep / "table1.csv")
    outcomes = pl.DataFrame({"condition": ["empty", "full"], "mode": ["not_careful", "careful"],
                             "spilled_fraction": [0.0, 0.0], "n_spilled": [0, 0], "completion_time_s": [4.0, 5.5],
                             "peak_cup_tilt_deg": [10.0, 1.0], "placed": [True, True], "n_fallbacks": [0, 0],
                             "torque_violations": [0, 0], "env_contact_steps": [0, 0]})
    write_csv(tables.outcome_table(outcomes), rep / "outcomes.csv")
    reports.fig2(tiny_folds["res"] / "trial_summary.parquet", tiny_folds["cfg"], rep / "figures" / "fig2",
                 rep / "fig2_duration_speed.csv")
    out = tmp_path / "summary.md"
    reports.summary(res, "logs", tiny_folds["cfg"], out)
    text = out.read_text(encoding="utf-8")
    assert "SYNTHETIC" in text
    assert text.count(HEADLINE_BEGIN) == 1 and text.count(HEADLINE_END) == 1
    block = text[text.index(HEADLINE_BEGIN):text.index(HEADLINE_END)]
    assert "Leave-one-participant-out" in block and "| end, causal | end, offline |" in block
    head = pl.read_csv(rep / "headline.csv").filter((pl.col("fold") == "lopo") & (pl.col("set") == "lopo"))
    for name in ("paper Eq. 3 (belief adaptation)", "majority class", "3-D prefix features, calibrated per participant"):
        assert f"| {name} |" in block, name
    r = head.filter((pl.col("classifier") == "paper") & (pl.col("mode") == "causal")).row(0, named=True)
    assert f"{r['balanced_accuracy_end']:.2f} [{r['end_lo']:.2f}, {r['end_hi']:.2f}]" in block
    assert "| paper | likelihood |" in text and "| lopo-p03 | likelihood |" in text
    assert "## Table I: pick and place" in text
