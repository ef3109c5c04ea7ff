"""Tests of carefulness.report.scores: balanced accuracies and their bootstrap intervals, on constructed tables."""

from __future__ import annotations

import math

import numpy as np
import polars as pl
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from _predictions import C, NC, anticipation_frame, anticipation_rows, frame, make_pred, pred_row
from carefulness.report import scores


def test_balanced_by_hand() -> None:
    right = np.array([True, False, True, True, True])
    truth = np.array([0, 0, 1, 1, 1])
    assert scores.balanced(right, truth) == 0.75  # (1/2 + 3/3) / 2
    assert scores.balanced(right[2:], truth[2:]) == 1.0  # one label only: its share
    assert math.isnan(scores.balanced(np.zeros(0, bool), np.zeros(0, int)))
    # unbalanced sets: a classifier that always says careful gets 0.5, not the share of careful trials
    truth = np.array([1] * 9 + [0])
    assert scores.balanced(truth == 1, truth) == 0.5


def _balanced_data(n_people: int = 5, n: int = 10, p_right: float = 0.7, seed: int = 0):
    rng = np.random.default_rng(seed)
    groups = np.repeat([f"p{i}" for i in range(n_people)], 2 * n)
    truth = np.tile(np.r_[np.zeros(n, int), np.ones(n, int)], n_people)
    right = rng.random(groups.size) < p_right
    return groups, right, truth


def test_bootstrap_interval_holds_the_estimate_and_is_reproducible() -> None:
    g, right, truth = _balanced_data()
    point = scores.balanced(right, truth)
    lo, hi = scores.bootstrap_interval(g, right, truth, 500, seed=3)
    assert lo <= point <= hi and 0.0 <= lo < hi <= 1.0
    assert scores.bootstrap_interval(g, right, truth, 500, seed=3) == (lo, hi)
    assert scores.bootstrap_interval(g, right, truth, 500, seed=4) != (lo, hi)
    # more trials per person, narrower
    g2, r2, t2 = _balanced_data(n=80)
    lo2, hi2 = scores.bootstrap_interval(g2, r2, t2, 500, seed=3)
    assert hi2 - lo2 < hi - lo


def test_bootstrap_resamples_participants_first() -> None:
    """Two people always right, two always wrong: the people, not the 200 trials, are the sample size."""
    groups = np.repeat(["a", "b", "c", "d"], 50)
    truth = np.tile(np.r_[np.zeros(25, int), np.ones(25, int)], 4)
    right = np.isin(groups, ["a", "b"])
    assert scores.balanced(right, truth) == 0.5
    lo, hi = scores.bootstrap_interval(groups, right, truth, 2000, seed=0)
    assert lo <= 0.1 and hi >= 0.9  # 1 in 16 resamples picks only right (or only wrong) people
    # one participant: only the trials are resampled
    one = np.full(groups.size, "a")
    lo1, hi1 = scores.bootstrap_interval(one, right, truth, 1000, seed=0)
    assert 0.35 < lo1 <= 0.5 <= hi1 < 0.65


def test_bootstrap_interval_of_nothing_is_nan() -> None:
    lo, hi = scores.bootstrap_interval(np.array([], str), np.array([], bool), np.array([], int), 100, seed=0)
    assert math.isnan(lo) and math.isnan(hi)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 1000), p=st.floats(0.05, 0.95), n_people=st.integers(1, 6))
def test_bootstrap_interval_is_inside_the_range_of_the_statistic(seed: int, p: float, n_people: int) -> None:
    g, right, truth = _balanced_data(n_people=n_people, n=6, p_right=p, seed=seed)
    lo, hi = scores.bootstrap_interval(g, right, truth, 100, seed=seed)
    assert 0.0 <= lo <= hi <= 1.0


# -------------------------------------------------------------------------------------------------------- headline


def test_headline_by_hand() -> None:
    pred = make_pred()
    head = scores.headline(pred, 0.5, 200, 1)
    assert list(head.columns) == ["fold", "set", "mode", "classifier", "n_trials", "n_participants",
                                  "balanced_accuracy_end", "end_lo", "end_hi", "correct_decided_early", "early_lo",
                                  "early_hi", "share_decided", "median_decision_s"]
    # the sets reported, each from its own fold; the training set is not a headline
    keys = {(r["fold"], r["set"], r["mode"]) for r in head.iter_rows(named=True)}
    assert keys == {("paper", "test", "causal"), ("paper", "test", "offline"), ("lopo", "lopo", "causal"),
                    ("paper", "pick-place", "causal"), ("paper", "pick-place", "offline")}

    def row(fold, split, mode):
        return head.filter((pl.col("fold") == fold) & (pl.col("set") == split) & (pl.col("mode") == mode)
                           & (pl.col("classifier") == "paper")).row(0, named=True)

    t = row("paper", "test", "causal")
    # test set: empty 0/2 right, full 1/2 right (the half trial is not scored)
    assert (t["n_trials"], t["n_participants"]) == (4, 2)
    assert t["balanced_accuracy_end"] == 0.25
    assert t["correct_decided_early"] == 0.25  # every decision at 0.5 s: within 0.5 s
    assert t["share_decided"] == 1.0 and t["median_decision_s"] == 0.5
    assert t["end_lo"] <= 0.25 <= t["end_hi"]
    o = row("paper", "test", "offline")
    assert (o["balanced_accuracy_end"], o["end_lo"], o["end_hi"]) == (1.0, 1.0, 1.0)
    lopo = row("lopo", "lopo", "causal")
    assert (lopo["n_trials"], lopo["n_participants"], lopo["balanced_accuracy_end"]) == (13, 4, 0.5)
    # decided later than early_s: right at the end, not early
    late = scores.headline(pred, 0.4, 200, 1)
    r = late.filter((pl.col("set") == "test") & (pl.col("mode") == "causal")).row(0, named=True)
    assert r["balanced_accuracy_end"] == 0.25 and r["correct_decided_early"] == 0.0
    # reproducible
    assert scores.headline(pred, 0.5, 200, 1).equals(head)


def test_headline_undecided_and_wrong_decisions_are_not_early() -> None:
    rows = [
        pred_row("p1", "mug", "full", 1, "llr", C, split="test", decision_time=0.2),  # right, early
        pred_row("p1", "mug", "full", 2, "llr", C, split="test", decided=False),  # right at the end, undecided
        # decided wrong early, right at the end (the robot acted on the wrong label)
        pred_row("p2", "mug", "full", 3, "llr", C, split="test", decision_time=0.1, decision_label=NC),
        pred_row("p2", "mug", "empty", 1, "llr", NC, split="test", decision_time=0.3),
    ]
    r = scores.headline(frame(rows), 0.5, 100, 0).row(0, named=True)
    assert r["balanced_accuracy_end"] == 1.0
    assert r["correct_decided_early"] == pytest.approx((1 / 3 + 1) / 2, abs=1e-4)
    assert r["share_decided"] == 0.75 and r["median_decision_s"] == 0.2


# -------------------------------------------------------------------------------------------------------- by_group


def test_by_group_by_participant_and_object() -> None:
    pred = make_pred()
    g = scores.by_group(pred, "participant")
    assert list(g.columns) == ["participant", "fold", "set", "mode", "classifier", "n_trials",
                               "balanced_accuracy_end", "accuracy_end"]
    assert g.sort("participant", "fold", "set", "mode", "classifier").equals(g)
    rows = {(r["participant"], r["fold"], r["set"], r["mode"]): r for r in g.iter_rows(named=True)
            if r["classifier"] == "paper"}
    p04 = rows[("p04", "paper", "test", "causal")]
    assert (p04["n_trials"], p04["accuracy_end"], p04["balanced_accuracy_end"]) == (3, pytest.approx(0.3333), 0.5)
    assert rows[("p05", "paper", "test", "causal")]["n_trials"] == 1  # the half trial is not scored
    assert rows[("p04", "paper", "test", "offline")]["accuracy_end"] == 1.0
    # lopo: p01 (5 empty, all predicted careful): 0 right, its tie included
    assert rows[("p01", "lopo", "lopo", "causal")]["accuracy_end"] == 0.0
    assert ("p01", "paper", "train", "causal") not in rows  # the training set is not reported
    o = scores.by_group(pred, "object")
    assert set(o["object"].to_list()) == {"mug", "red-cup", "blue-mug"}
    mug = o.filter((pl.col("object") == "mug") & (pl.col("fold") == "paper") & (pl.col("mode") == "causal"))
    assert mug["n_trials"].to_list() == [3]


def test_by_group_of_nothing() -> None:
    assert scores.by_group(frame([]), "participant").height == 0


# ----------------------------------------------------------------------------------------------------------- curve


def test_curve_by_hand() -> None:
    A = ("p01", "red-cup", "empty", "1")
    B = ("p02", "red-cup", "full", "1")
    grid = [0.0, 0.1, 0.2, 0.3]
    rows = anticipation_rows(A, "paper", [0.05, 0.15, 0.25], [0.5, 0.3, 0.2], 1, grid=grid) + \
        anticipation_rows(B, "paper", [0.0, 0.1], [0.4, 0.8], -1, grid=grid)
    # and what must not count: an unlabelled trial, and another fold
    rows += anticipation_rows(("p03", "red-cup", "half", "1"), "paper", [0.0], [0.9], 0, grid=grid,
                              split="unlabelled")
    rows += anticipation_rows(A, "paper", [0.0], [0.9], 0, grid=grid, fold="lopo", split="lopo")
    c = scores.curve(anticipation_frame(rows))
    assert list(c.columns) == ["fold", "set", "mode", "classifier", "t_s", "n_trials", "n_still_moving",
                               "balanced_accuracy", "decided_and_right"]
    test = c.filter((pl.col("fold") == "paper") & (pl.col("set") == "test"))
    assert test["t_s"].to_list() == grid
    assert test["n_trials"].to_list() == [2, 2, 2, 2]
    # A is still moving until 0.25 s, B until 0.1 s
    assert test["n_still_moving"].to_list() == [2, 1, 1, 0]
    # t=0: A not seen yet (wrong), B 0.4 (wrong); t=0.1: A tie (wrong), B right; t=0.2 on: A right, B keeps right
    assert test["balanced_accuracy"].to_list() == [0.0, 0.5, 1.0, 1.0]
    # A decided (not careful, right) at its step 1 (t=0.15); B never decides
    assert test["decided_and_right"].to_list() == [0.0, 0.0, 0.5, 0.5]
    lopo = c.filter(pl.col("fold") == "lopo")
    assert lopo["balanced_accuracy"].to_list() == [0.0] * 4 and lopo["n_trials"].to_list() == [1] * 4
    assert scores.curve(anticipation_frame([])).height == 0
