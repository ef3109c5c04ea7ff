"""Tests of carefulness.report.summary: summary.md from the report tables (constructed predictions)."""

from __future__ import annotations

import polars as pl

from _predictions import make_pred
from carefulness.report import tables
from carefulness.report.summary import PAPER, summary_markdown


def _inputs(synthetic: bool) -> dict:
    pred = make_pred()
    fig2 = pl.DataFrame({
        "object": ["all"], "measure": ["duration_s"], "mean_not_careful": [0.75], "std_not_careful": [0.15],
        "n_not_careful": [40], "mean_careful": [1.21], "std_careful": [0.35], "n_careful": [41], "welch_p": [1e-6],
    })
    t1, _ = tables.table_i(pred, "paper", synthetic)
    decisions = pl.DataFrame({"classifier": ["paper"], "median_step": [19.0], "median_time_s": [0.158]})
    return dict(
        synthetic=synthetic, data_source="logs/", n_trials=pred.height, n_rejected=5, fig2=fig2,
        pred=pred, table1=t1,
        outcomes=pl.DataFrame(), anticipation_=pl.DataFrame(),
        models={"careful": {"n_components": 4, "objective": "likelihood", "n_trials": 15, "n_samples": 1500}},
        decisions=decisions, calibration=tables.calibration_table(pred)[0],
    )


def test_summary_names_the_data_and_puts_each_number_beside_the_paper() -> None:
    text = summary_markdown(**_inputs(True))
    assert "SYNTHETIC demo cohort" in text.splitlines()[2]
    assert "Accepted trials: 24; rejected files: 5" in text
    assert f"Paper: {PAPER['table_i']}." in text
    assert "| duration_s | 0.750 ± 0.150 (40) | 1.210 ± 0.350 (41) | < 1e-4 |" in text
    # paper classifier, training split: 7 of 9 right (a tie counts as wrong, as in confusion.md)
    assert "| paper Eq. 3 (belief adaptation) | 0.78 (7/9) | 0.25 (1/4) | 1.00 (1/1) |" in text
    assert "## paper Eq. 3 (belief adaptation): training set (9 trials, accuracy 0.78)" in tables.confusion_markdown(
        make_pred(), True)
    assert "| paper Eq. 3 (belief adaptation) | 19 | 0.158 |" in text
    assert "- careful: SEDS, K = 4, objective likelihood, 15 training trials, 1500 samples" in text


def test_summary_of_real_data_carries_no_synthetic_note() -> None:
    text = summary_markdown(**_inputs(False))
    assert "SYNTHETIC" not in text
    assert summary_markdown(**_inputs(False)) == text
