"""Tests of carefulness.report.tables on constructed predictions and replays."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import polars as pl
import pytest

from _predictions import C, NC, frame, make_pred, make_small_replays, replay_table
from carefulness.io.tables import polars_schema, write_csv
from carefulness.report import tables
from carefulness.schema import PREDICTIONS
from carefulness.trial import LABELS


@pytest.fixture()
def pred() -> pl.DataFrame:
    return make_pred()


@pytest.fixture()
def small_replays() -> tuple[dict, pl.DataFrame]:
    return make_small_replays()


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
                          & (pl.col("true_label") == NC)).height
    assert n_empty == 5
    assert counts[0].sum() == n_empty - 1  # the tie is in neither column
    assert rates[0].sum() == pytest.approx(0.8)


def test_confusion_empty_split_is_nan(pred: pl.DataFrame) -> None:
    counts, rates = tables.confusion(pred, "baseline", "train")
    assert counts.sum() == 0
    assert np.isnan(rates).all()
    counts, rates = tables.confusion(pred, "paper", "pick-place")
    assert counts.tolist() == [[0, 0], [0, 1]]
    assert np.isnan(rates[0]).all() and rates[1].tolist() == [0.0, 1.0]


def test_confusion_rows_long_format(pred: pl.DataFrame) -> None:
    rows = tables.confusion_rows(pred)
    assert len(rows) == len(tables.CLASSIFIER_NAMES) * len(tables.SPLIT_NAMES) * 4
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
    assert [r["rate"] for r in got if r["classifier"] == "baseline"] == [""] * 12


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
    # paper: train, test, pick-place; llr: train. Nothing for the baseline (no predictions).
    assert len(heads) == 4
    assert all("prefix-feature" not in h for h in heads)
    assert "| empty (not careful) | 0.60 (3) | 0.20 (1) |" in md
    assert "| full (careful) | 0.00 (0) | 1.00 (4) |" in md
    llr = [h for h in heads if h.startswith("## sequential likelihood ratio: training set")]
    assert llr == ["## sequential likelihood ratio: training set (9 trials, accuracy 1.00)"]


def test_markdown_accuracy_counts_ties_as_trials(pred: pl.DataFrame) -> None:
    md = tables.confusion_markdown(pred, False)
    # paper, training: 9 trials, 7 right (the tie is not right) -> 0.78
    assert "## paper Eq. 3 (belief adaptation): training set (9 trials, accuracy 0.78)" in md


def test_markdown_is_deterministic(pred: pl.DataFrame) -> None:
    shuffled = pred.sample(fraction=1.0, shuffle=True, seed=3)
    assert tables.confusion_markdown(shuffled, True) == tables.confusion_markdown(pred, True)


def test_anticipation_curve_by_hand(small_replays) -> None:
    replays, pred = small_replays
    curve = tables.anticipation(replays, pred)
    assert curve.columns[:4] == ["split", "n_trials", "t_s", "n_still_moving"]
    assert set(curve.columns) == {"split", "n_trials", "t_s", "n_still_moving", *tables.CLASSIFIER_NAMES}
    train = curve.filter(pl.col("split") == "train")
    assert train["t_s"].to_list() == [0.0, 0.1, 0.2, 0.3]
    assert train["n_trials"].to_list() == [2] * 4
    # B ends at step 1 (t=0.1); A at step 3 (t=0.3).
    assert train["n_still_moving"].to_list() == [2, 1, 1, 0]
    # paper: t=0 A tie (wrong), B 0 (wrong); t=0.1 A 1 wrong, B right; then A right, B keeps its final label.
    assert train["paper"].to_list() == [0.0, 0.5, 1.0, 1.0]
    # llr: A always right, B never decides (-1 counts as wrong)
    assert train["llr"].to_list() == [0.5] * 4
    # baseline: always careful -> B right, A wrong
    assert train["baseline"].to_list() == [0.5] * 4
    test = curve.filter(pl.col("split") == "test")
    assert test["n_trials"].to_list() == [1] * 3  # the half trial and the trial without replay are out
    assert test["llr"].to_list() == [0.0, 1.0, 1.0]
    assert test["paper"].to_list() == [1.0, 1.0, 1.0]
    assert test["baseline"].to_list() == [0.0, 0.0, 0.0]
    assert "pick-place" not in curve["split"].to_list()


def test_anticipation_uses_only_past_samples(small_replays) -> None:
    """The prediction at time t is the label at the last sample with time <= t."""
    replays, pred = small_replays
    key = ("p04", "mug", "full", "1")
    replays = dict(replays)
    replays[key] = replay_table([0.0, 0.15, 0.25], {"paper": [0, 1, 1]})
    curve = tables.anticipation(replays, pred).filter(pl.col("split") == "test")
    assert curve["t_s"].to_list() == [0.0, 0.1, 0.2, 0.3]
    assert curve["paper"].to_list() == [0.0, 0.0, 1.0, 1.0]


def test_anticipation_empty() -> None:
    curve = tables.anticipation({}, frame([]))
    assert curve.height == 0


def test_group_table_by_participant(pred: pl.DataFrame) -> None:
    g = tables.group_table(pred, "participant")
    assert g.columns == ["participant", "split", "classifier", "n_trials", "accuracy", "median_decision_time_s"]
    assert g.sort(["participant", "split", "classifier"]).equals(g)
    rows = {(r["participant"], r["split"], r["classifier"]): r for r in g.iter_rows(named=True)}
    p02 = rows[("p02", "train", "paper")]
    assert (p02["n_trials"], p02["accuracy"], p02["median_decision_time_s"]) == (4, 1.0, 1.0)
    p04 = rows[("p04", "test", "paper")]
    assert (p04["n_trials"], p04["accuracy"]) == (3, pytest.approx(1 / 3, abs=1e-4))
    # the 'half' trial has no true label: p05 has one labelled trial
    assert rows[("p05", "test", "paper")]["n_trials"] == 1
    assert rows[("p05", "test", "paper")]["accuracy"] == 0.0
    assert rows[("p01", "train", "paper")]["median_decision_time_s"] == pytest.approx(0.3)
    assert rows[("p01", "train", "paper")]["n_trials"] == 5


def test_group_table_counts_tie_as_wrong(pred: pl.DataFrame) -> None:
    g = tables.group_table(pred, "participant")
    r = g.filter((pl.col("participant") == "p01") & (pl.col("classifier") == "paper")).row(0, named=True)
    assert r["accuracy"] == pytest.approx(3 / 5)  # 3 right out of 5 trials, the tie is not right


def test_group_table_by_object(pred: pl.DataFrame) -> None:
    g = tables.group_table(pred, "object")
    rows = {(r["object"], r["split"], r["classifier"]): r for r in g.iter_rows(named=True)}
    rc = rows[("red-cup", "test", "paper")]
    assert (rc["n_trials"], rc["accuracy"]) == (1, 0.0)
    assert rows[("red-cup", "train", "llr")]["n_trials"] == 9
    assert rows[("blue-mug", "pick-place", "paper")]["accuracy"] == 1.0
    total = g["n_trials"].sum()
    assert total == pred.filter(pl.col("true_label").is_in(list(LABELS))).height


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
    md = tables.outcome_markdown(table, synthetic=True)
    assert "SYNTHETIC" in md and md.count("\n| ") == table.height + 1


def test_table_i_beside_the_paper():
    import polars as pl


    rows = []
    for i in range(10):
        for cond, true in (("empty", "not_careful"), ("full", "careful")):
            pred = true if i < 8 else ("careful" if true == "not_careful" else "not_careful")
            rows.append({"participant": "p07", "object": "mug", "condition": cond, "trial": str(i), "task": "pick-place",
                         "synthetic": False, "split": "pick-place", "true_label": true, "classifier": "paper",
                         "predicted_label": pred, "decision_step": 3, "decision_time_s": 0.025, "p_careful": 0.5,
                         "committed": None, "n_steps": 100, "duration_s": 0.8})
    frame, md = tables.table_i(pl.DataFrame(rows, schema=polars_schema(PREDICTIONS)), "paper", synthetic=False)
    rates = {(r["true"], r["predicted"]): r["rate"] for r in frame.iter_rows(named=True)}
    assert rates[("empty (not careful)", "not_careful")] == 0.8
    assert rates[("full (careful)", "careful")] == 0.8
    assert "0.93" in md and "0.07" in md and "SYNTHETIC" not in md


def test_calibration_and_decision_tables():
    import polars as pl


    rows = []
    for i, (true, p, step) in enumerate([("careful", 0.9, 0), ("careful", 0.6, 10), ("not_careful", 0.2, 0),
                                          ("not_careful", 0.7, 30)]):
        rows.append({"participant": "p01", "object": "red-cup", "condition": "full" if true == "careful" else "empty",
                     "trial": str(i), "task": "handover", "synthetic": False, "split": "train", "true_label": true,
                     "classifier": "llr", "predicted_label": "careful" if p > 0.5 else "not_careful",
                     "decision_step": step, "decision_time_s": step / 120, "p_careful": p, "committed": True,
                     "n_steps": 120, "duration_s": 1.0})
    pred = pl.DataFrame(rows, schema=polars_schema(PREDICTIONS))
    scores, rel = tables.calibration_table(pred)
    expected = ((0.9 - 1) ** 2 + (0.6 - 1) ** 2 + 0.2**2 + 0.7**2) / 4
    assert abs(scores["brier"][0] - round(expected, 4)) < 1e-9
    assert scores["mean_p_careful_when_full"][0] == 0.75
    assert rel["n"].sum() == 4
    dec = tables.decision_table(pred)
    assert dec["frac_decided_at_first_step"][0] == 0.5
    assert dec["decision_step_median"][0] == 5.0

