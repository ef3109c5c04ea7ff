"""Tests of carefulness.report.tables on constructed predictions and replays."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from _predictions import C, NC, frame, make_pred, pred_row
from carefulness.io.tables import write_csv
from carefulness.report import tables
from carefulness.trial import LABELS


@pytest.fixture()
def pred() -> pl.DataFrame:
    return make_pred()


def test_confusion_counts_and_rates(pred: pl.DataFrame) -> None:
    counts, rates = tables.confusion(pred, "paper", "train")
    assert counts.tolist() == [[3, 1], [0, 4]]
    # Rates are over the row's trials, ties included in the denominator.
    np.testing.assert_allclose(rates, [[3 / 5, 1 / 5], [0.0, 1.0]])
    counts, rates = tables.confusion(pred, "paper", "test")
    assert counts.tolist() == [[0, 2], [1, 1]]  # the 'half' trial counts nowhere
    np.testing.assert_allclose(rates, [[0.0, 1.0], [0.5, 0.5]])


def test_confusion_ties_excluded_from_columns(pred: pl.DataFrame) -> None:
    counts, rates = tables.confusion(pred, "paper", "train")
    n_empty = pred.filter((pl.col("classifier") == "paper") & (pl.col("split") == "train")
                          & (pl.col("fold") == "paper") & (pl.col("mode") == "causal")
                          & (pl.col("true_label") == NC)).height
    assert n_empty == 5
    assert counts[0].sum() == n_empty - 1  # the tie is in neither column
    assert rates[0].sum() == pytest.approx(0.8)


def test_confusion_by_mode_and_fold(pred: pl.DataFrame) -> None:
    """Offline rows are a mode of their own; the lopo set comes from the lopo fold only."""
    counts, _ = tables.confusion(pred, "paper", "train", mode="offline")
    assert counts.tolist() == [[5, 0], [0, 4]]  # offline: every one right (the tie too)
    counts, _ = tables.confusion(pred, "paper", "test", mode="offline")
    assert counts.tolist() == [[2, 0], [0, 2]]
    counts, rates = tables.confusion(pred, "paper", "lopo")
    # every labelled handover, each predicted careful by the lopo fold; the paper fold's rows are not counted
    assert counts.tolist() == [[0, 7], [0, 6]]
    np.testing.assert_allclose(rates, [[0.0, 1.0], [0.0, 1.0]])
    # select: exactly one fold and one mode
    for split, fold in (("train", "paper"), ("test", "paper"), ("pick-place", "paper"), ("lopo", "lopo")):
        for mode in ("causal", "offline"):
            d = tables.select(pred, "paper", split, mode)
            assert set(d["fold"].to_list()) <= {fold} and set(d["mode"].to_list()) <= {mode}
            assert d.height == pred.filter((pl.col("classifier") == "paper") & (pl.col("split") == split)
                                           & (pl.col("fold") == fold) & (pl.col("mode") == mode)).height
    assert tables.select(pred, "paper", "lopo", "offline").height == 0


def test_accuracy_counts_ties_as_wrong(pred: pl.DataFrame) -> None:
    assert tables.accuracy(pred, "paper", "train") == (7, 9)
    assert tables.accuracy(pred, "paper", "train", "offline") == (9, 9)
    assert tables.accuracy(pred, "paper", "test") == (1, 4)  # the half trial is not scored
    assert tables.accuracy(pred, "paper", "lopo") == (6, 13)


def test_confusion_empty_split_is_nan(pred: pl.DataFrame) -> None:
    counts, rates = tables.confusion(pred, "baseline", "train")
    assert counts.sum() == 0
    assert np.isnan(rates).all()
    counts, rates = tables.confusion(pred, "paper", "pick-place")
    assert counts.tolist() == [[0, 0], [0, 1]]
    assert np.isnan(rates[0]).all() and rates[1].tolist() == [0.0, 1.0]


def test_confusion_rows_long_format(pred: pl.DataFrame) -> None:
    rows = tables.confusion_rows(pred)
    assert len(rows) == len(tables.MAIN_CLASSIFIERS) * len(tables.SPLIT_NAMES) * 4
    assert {r["classifier"] for r in rows} == set(tables.MAIN_CLASSIFIERS)
    keys = {(r["classifier"], r["split"], r["true_label"], r["predicted_label"]) for r in rows}
    assert len(keys) == len(rows)
    by = {(r["classifier"], r["split"], r["true_label"], r["predicted_label"]): r for r in rows}
    assert by[("paper", "train", NC, NC)] == {**by[("paper", "train", NC, NC)], "count": 3, "rate": 0.6}
    assert by[("paper", "train", NC, C)]["count"] == 1 and by[("paper", "train", NC, C)]["rate"] == 0.2
    assert by[("baseline", "test", C, C)]["rate"] is None  # no trials: no rate, not 0 and not NaN
    for r in rows:
        counts, _ = tables.confusion(pred, r["classifier"], r["split"])
        assert r["count"] == counts[LABELS.index(r["true_label"]), LABELS.index(r["predicted_label"])]


def test_confusion_rows_write_as_csv(pred: pl.DataFrame, tmp_path: Path) -> None:
    out = tmp_path / "confusion.csv"
    write_csv(pl.DataFrame(tables.confusion_rows(pred)), out)
    with out.open() as fh:
        got = list(csv.DictReader(fh))
    assert got[0]["classifier"] == "paper" and got[0]["count"] == "3" and float(got[0]["rate"]) == 0.6
    assert [r["rate"] for r in got if r["classifier"] == "baseline"] == [""] * 4 * len(tables.SPLIT_NAMES)


def test_markdown_synthetic_line_only_when_synthetic(pred: pl.DataFrame) -> None:
    real = tables.confusion_markdown(pred, False)
    synth = tables.confusion_markdown(pred, True)
    assert "SYNTHETIC" not in real
    assert synth.count("SYNTHETIC") == 1
    assert synth.replace("**Data: the SYNTHETIC demo cohort, not real captures.**\n\n", "") == real


def test_markdown_sections_and_cells(pred: pl.DataFrame) -> None:
    md = tables.confusion_markdown(pred, False)
    assert md.startswith("# Fig. 6")
    assert md.endswith("\n") and not md.endswith("\n\n\n")
    heads = [line for line in md.splitlines() if line.startswith("## ")]
    # paper: train, test, pick-place, lopo; llr: train. Nothing for the baseline (no predictions).
    assert len(heads) == 5
    assert all("prefix-feature" not in h for h in heads)
    assert "| empty (not careful) | 0.60 (3) | 0.20 (1) |" in md
    assert "| full (careful) | 0.00 (0) | 1.00 (4) |" in md
    llr = [h for h in heads if h.startswith("## sequential likelihood ratio: training set")]
    assert llr == ["## sequential likelihood ratio: training set (9 trials, accuracy 1.00)"]


def test_markdown_accuracy_counts_ties_as_trials(pred: pl.DataFrame) -> None:
    md = tables.confusion_markdown(pred, False)
    # paper, training: 9 trials, 7 right (the tie is not right) -> 0.78
    assert "## paper Eq. 3 (belief adaptation): training set (9 trials, accuracy 0.78)" in md
    assert "## paper Eq. 3 (belief adaptation): leave-one-participant-out (13 trials, accuracy 0.46)" in md


def test_markdown_is_deterministic(pred: pl.DataFrame) -> None:
    shuffled = pred.sample(fraction=1.0, shuffle=True, seed=3)
    assert tables.confusion_markdown(shuffled, True) == tables.confusion_markdown(pred, True)


def test_outcome_table_matches_per_trial_records():
    """The outcome table is exactly the per-trial robot records, grouped."""
    import numpy as np
    import polars as pl


    rng = np.random.default_rng(3)
    n = 40
    recs = pl.DataFrame(
        {
            "condition": rng.choice(["empty", "full"], n).tolist(),
            "mode": rng.choice(["careful", "not_careful"], n).tolist(),
            "spilled_fraction": rng.uniform(0, 0.3, n).round(3),
            "n_spilled": rng.integers(0, 4, n),
            "completion_time_s": rng.uniform(3, 5, n),
            "peak_cup_tilt_deg": rng.uniform(1, 40, n),
            "placed": rng.random(n) > 0.1,
            "n_fallbacks": rng.integers(0, 2, n),
            "torque_violations": np.zeros(n, dtype=np.int64),
            "env_contact_steps": rng.choice([0, 0, 0, 12], n),
        }
    )
    table = tables.outcome_table(recs)
    assert table["n_trials"].sum() == n
    for row in table.iter_rows(named=True):
        g = recs.filter((pl.col("condition") == row["condition"]) & (pl.col("mode") == row["mode"]))
        assert row["n_trials"] == g.height
        assert row["mean_spilled_fraction"] == round(float(g["spilled_fraction"].mean()), 4)
        assert row["frac_trials_spilling"] == round(float((g["n_spilled"] > 0).mean()), 4)
        assert row["mean_completion_time_s"] == round(float(g["completion_time_s"].mean()), 4)
        assert row["qp_fallbacks"] == int(g["n_fallbacks"].sum())
        assert row["trials_touching_furniture"] == int((g["env_contact_steps"] > 0).sum())
    md = tables.outcome_markdown(table, synthetic=True)
    assert "SYNTHETIC" in md and md.count("\n| ") == table.height + 1


def test_table_i_beside_the_paper():
    rows = []
    for i in range(10):
        for cond, true in (("empty", NC), ("full", C)):
            p = true if i < 8 else (C if true == NC else NC)
            rows.append(pred_row("p07", "mug", cond, i, "paper", p, split="pick-place", task="pick-place"))
            # the offline analysis and the lopo fold are not Table I
            rows.append(pred_row("p07", "mug", cond, i, "paper", NC, split="pick-place", task="pick-place",
                                 mode="offline"))
            rows.append(pred_row("p07", "mug", cond, i, "paper", NC, split="pick-place", task="pick-place",
                                 fold="lopo"))
    table, md = tables.table_i(frame(rows), "paper", synthetic=False)
    rates = {(r["true"], r["predicted"]): r["rate"] for r in table.iter_rows(named=True)}
    counts = {(r["true"], r["predicted"]): r["count"] for r in table.iter_rows(named=True)}
    assert rates[("empty (not careful)", NC)] == 0.8 and counts[("empty (not careful)", NC)] == 8
    assert rates[("full (careful)", C)] == 0.8 and counts[("full (careful)", NC)] == 2
    assert {r["paper_rate"] for r in table.iter_rows(named=True)} == {0.8, 0.2, 0.07, 0.93}
    assert "0.93" in md and "0.07" in md and "SYNTHETIC" not in md and "causal" in md


def test_calibration_and_decision_tables():
    rows = []
    for i, (true, p, step) in enumerate([(C, 0.9, 0), (C, 0.6, 10), (NC, 0.2, 0), (NC, 0.7, 30)]):
        cond = "full" if true == C else "empty"
        pred_label = C if p > 0.5 else NC
        r = pred_row("p01", "red-cup", cond, i, "llr", pred_label, split="train", decision_time=step / 120,
                     p_careful=p, motion_s=1.0, lock_in_time=0.0 if i < 3 else 0.5)
        rows.append(r)
    # an undecided trial: no decision time, never 'decided and right'
    rows.append(pred_row("p01", "red-cup", "full", 9, "llr", C, split="train", decided=False, p_careful=0.55,
                         motion_s=1.0))
    # the same trials offline, all certain and right: a mode of their own
    rows += [{**r, "mode": "offline", "p_careful": 1.0 if r["true_label"] == C else 0.0} for r in list(rows)]
    pred = frame(rows)
    scores, rel = tables.calibration_table(pred)
    s = scores.filter(pl.col("mode") == "causal").row(0, named=True)
    expected = ((0.9 - 1) ** 2 + (0.6 - 1) ** 2 + 0.2**2 + 0.7**2 + (0.55 - 1) ** 2) / 5
    assert (s["classifier"], s["split"], s["n_trials"]) == ("llr", "train", 5)
    assert abs(s["brier"] - round(expected, 4)) < 1e-9
    assert s["mean_p_careful_when_full"] == round((0.9 + 0.6 + 0.55) / 3, 4)
    assert s["mean_p_careful_when_empty"] == 0.45
    assert scores.filter(pl.col("mode") == "offline")["brier"][0] == 0.0
    assert rel.filter(pl.col("mode") == "causal")["n"].sum() == 5
    dec = tables.decision_table(pred)
    assert dec.height == 2 and dec["mode"].to_list() == ["causal", "offline"]
    d = dec.filter(pl.col("mode") == "causal").row(0, named=True)
    assert (d["fold"], d["classifier"], d["split"], d["n_trials"]) == ("paper", "llr", "train", 5)
    assert d["share_decided"] == 0.8
    assert d["share_decided_at_first_step"] == 0.4  # two of five at step 0; the undecided one is not
    assert d["decision_time_median_s"] == round(np.median([0, 10 / 120, 0, 30 / 120]), 4)
    assert d["share_decided_and_right"] == 0.6  # trials 0, 1, 2; 3 decided wrong; 4 undecided
    assert d["decision_at_fraction_of_motion"] == round(np.median([0, 10 / 120, 0, 30 / 120]), 4)  # motion 1 s
    assert d["share_locked_in_at_first_step"] == 0.6  # lock-in at 0 s: trials 0, 1, 2
    assert d["lock_in_time_median_s"] == 0.0
