"""Tests of carefulness.report.summary: summary.md from the report tables (constructed predictions)."""

from __future__ import annotations

import re

import polars as pl
import pytest

from _predictions import C, NC, anticipation_frame, anticipation_rows, frame, make_pred, pred_row
from carefulness.pipeline.classify import Hyperparameters
from carefulness.report import scores, tables
from carefulness.report.summary import HEADLINE_BEGIN, HEADLINE_END, PAPER, headline_block, summary_markdown

EARLY_S = 0.5


def _hyperparameters() -> pl.DataFrame:
    hp = Hyperparameters(n_components=2, eps=1.2, paper_commit=0.7, transfer_calibration="none").as_dict()
    return pl.DataFrame([{"fold": "paper", "objective": "likelihood", **hp, "set_not_chosen": "objective"},
                         {"fold": "lopo-p01", "objective": "likelihood", **hp, "set_not_chosen": "objective"}])


def _anticipation() -> pl.DataFrame:
    rows = []
    for i, cond in enumerate(("empty", "full")):
        key = ("p0" + str(i + 1), "red-cup", cond, "1")
        p = [0.5, 0.9, 0.9] if cond == "full" else [0.5, 0.1, 0.1]
        rows += anticipation_rows(key, "paper", [0.0, 0.2, 0.6], p, 1, split="lopo", fold="lopo")
    return scores.curve(anticipation_frame(rows))


def _inputs(synthetic: bool) -> dict:
    pred = make_pred()
    fig2 = pl.DataFrame({
        "object": ["all"], "measure": ["duration_s"], "mean_not_careful": [0.75], "std_not_careful": [0.15],
        "n_not_careful": [40], "mean_careful": [1.21], "std_careful": [0.35], "n_careful": [41], "welch_p": [1e-6],
    })
    t1, _ = tables.table_i(pred, "paper", synthetic)
    return dict(
        synthetic=synthetic, data_source="logs/", n_trials=pred.select("participant", "object", "condition",
                                                                         "trial").unique().height,
        n_rejected=5, unlabelled=["p05/red-cup/half/0"], fig2=fig2, pred=pred,
        headline=scores.headline(pred, EARLY_S, 200, 7), hyperparameters=_hyperparameters(), table1=t1,
        outcomes=pl.DataFrame(), anticipation_=_anticipation(),
        models={"careful": {"n_components": 4, "objective": "likelihood", "n_trials": 15, "n_samples": 1500}},
        decisions=tables.decision_table(pred), early_s=EARLY_S, calibration=tables.calibration_table(pred)[0],
    )


def test_summary_names_the_data_and_puts_each_number_beside_the_paper() -> None:
    text = summary_markdown(**_inputs(True))
    assert "SYNTHETIC demo cohort" in text.splitlines()[2]
    assert "Accepted trials: 15; rejected files: 5" in text
    assert "conditions without a label" in text and "`p05/red-cup/half/0`" in text
    assert f"Paper: {PAPER['table_i']}." in text
    assert "| duration_s | 0.750 ± 0.150 (40) | 1.210 ± 0.350 (41) | < 1e-4 |" in text
    # paper classifier, causal, paper's fold: training 7 of 9 right (a tie counts as wrong, as in confusion.md),
    # test 1 of 4, pick and place 1 of 1; leave-one-participant-out 6 of 13
    assert "| paper Eq. 3 (belief adaptation) | 0.78 (7/9) | 0.25 (1/4) | 1.00 (1/1) | 0.46 (6/13) |" in text
    assert "## paper Eq. 3 (belief adaptation): training set (9 trials, accuracy 0.78)" in tables.confusion_markdown(
        make_pred(), True)
    assert "- careful: SEDS, K = 4, objective likelihood, 15 training trials, 1500 samples" in text
    # the selected settings, per fold
    assert "| paper | likelihood | 2 | 1.2 | 0.7 | 0.99 | 1 | 0.8 | 1 | none | 0.8 |" in text
    assert "| lopo-p01 | likelihood | 2 |" in text
    assert "Set by the config, not chosen (a grid of one value): objective." in text
    # the decisions table lists the causal test and lopo sets only, each from its own fold
    dec = text[text.index("## When the classifiers commit"):].split("\n\n")[2].splitlines()
    assert dec[2:] == ["| paper Eq. 3 (belief adaptation) | leave-one-participant-out | 1.00 | 0.500 | 0.00 | 0.46 |",
                       "| paper Eq. 3 (belief adaptation) | test set | 1.00 | 0.500 | 0.00 | 0.25 |"]
    # anticipation, lopo causal: at 0.1 s both ties (0.0), from 0.2 s both right
    assert "| paper Eq. 3 (belief adaptation) | 0.00 | 1.00 | 1.00 | 1.00 | 1.00 | 1.00 |" in text


def test_summary_of_real_data_carries_no_synthetic_note() -> None:
    text = summary_markdown(**_inputs(False))
    assert "SYNTHETIC" not in text and "synthetic" not in text
    assert summary_markdown(**_inputs(False)) == text


def _row(block: str, name: str) -> list[str]:
    lines = [ln for ln in block.splitlines() if ln.startswith(f"| {name} |")]
    return [c.strip() for c in lines[0].strip("|").split("|")] if lines else []


def test_headline_block_is_the_headline_table_causal_beside_offline() -> None:
    """Every cell of the block is the headline table's figure and interval, causal and offline side by side."""
    pred = make_pred()
    head = scores.headline(pred, EARLY_S, 300, 11)
    block = headline_block(head, EARLY_S, synthetic=False)
    assert block.startswith(HEADLINE_BEGIN + "\n") and block.rstrip().endswith(HEADLINE_END)
    assert block.count("| classifier | end, causal | end, offline | early, causal | early, offline |") == 2
    lopo_part, paper_part = block.split("**The paper's split")
    assert "Leave-one-participant-out" in lopo_part and "13 trials, 4 participants" in lopo_part
    assert "4 trials, 2 participants" in paper_part

    def cell(fold: str, split: str, mode: str, key: str, lo: str, hi: str) -> str:
        r = head.filter((pl.col("fold") == fold) & (pl.col("set") == split) & (pl.col("mode") == mode)
                        & (pl.col("classifier") == "paper")).row(0, named=True)
        return f"{r[key]:.2f} [{r[lo]:.2f}, {r[hi]:.2f}]"

    for part, fold, split in ((lopo_part, "lopo", "lopo"), (paper_part, "paper", "test")):
        cells = _row(part, "paper Eq. 3 (belief adaptation)")
        want = [cell(fold, split, "causal", "balanced_accuracy_end", "end_lo", "end_hi")]
        want.append(cell(fold, split, "offline", "balanced_accuracy_end", "end_lo", "end_hi")
                    if fold == "paper" else "n/a")  # the constructed lopo fold has no offline rows
        want.append(cell(fold, split, "causal", "correct_decided_early", "early_lo", "early_hi"))
        want.append(cell(fold, split, "offline", "correct_decided_early", "early_lo", "early_hi")
                    if fold == "paper" else "n/a")
        assert cells == ["paper Eq. 3 (belief adaptation)", *want]
    # offline on the paper's test set: every prediction right, decided at 0.5 s (within early_s)
    assert _row(paper_part, "paper Eq. 3 (belief adaptation)")[2].startswith("1.00 [1.00, 1.00]")
    # no row for a classifier without predictions
    assert not _row(block, "sequential likelihood ratio")  # the llr has training rows only


def test_headline_block_synthetic_and_empty() -> None:
    head = scores.headline(make_pred(), EARLY_S, 100, 1)
    assert "**synthetic**" in headline_block(head, EARLY_S, True)
    assert "synthetic" not in headline_block(head, EARLY_S, False)
    empty = headline_block(pl.DataFrame(), EARLY_S, False)
    assert empty.startswith(HEADLINE_BEGIN) and HEADLINE_END in empty and "| classifier |" not in empty
    assert f"within {EARLY_S:g} s" in empty


@pytest.mark.parametrize("early_s", [0.25, 1.0])
def test_headline_early_follows_early_s(early_s: float) -> None:
    """'Early' is decided and right within early_s: decisions at 0.5 s count for 1.0 s, not for 0.25 s."""
    rows = [pred_row(f"p{i}", "mug", cond, i, "paper", lab, split="test", decision_time=0.5)
            for i, (cond, lab) in enumerate((("empty", NC), ("full", C)) * 3)]
    head = scores.headline(frame(rows), early_s, 100, 3)
    r = head.filter(pl.col("mode") == "causal").row(0, named=True)
    assert r["balanced_accuracy_end"] == 1.0
    assert r["correct_decided_early"] == (1.0 if early_s >= 0.5 else 0.0)
    block = headline_block(head, early_s, False)
    assert re.search(rf"within {early_s:g} s", block)
