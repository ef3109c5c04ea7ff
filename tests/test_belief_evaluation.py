"""Tests of carefulness.belief.evaluation: decision steps, anticipation, calibration."""

from __future__ import annotations

import math

import numpy as np
import pytest

from carefulness.belief import (
    BatchResult,
    anticipation_curve,
    brier_score,
    calibration,
    decision_step_distribution,
    lock_in_step,
    reliability_table,
)


def _result(labels: list[list[int]], dt: float) -> BatchResult:
    lens = np.array([len(lab) for lab in labels])
    T = lens.max()
    mask = np.arange(T)[None, :] < lens[:, None]
    lab = np.full((len(labels), T), -1, np.int8)
    for i, s in enumerate(labels):
        lab[i, : len(s)] = s
    tt = np.where(mask, np.arange(T)[None, :] * dt, np.nan)
    p = np.where(lab == 1, 0.8, 0.2)[..., None] * np.array([-1.0, 1.0]) + np.array([1.0, 0.0])
    rows = np.arange(len(labels))
    ds = lock_in_step(lab, lens)
    return BatchResult(
        classifier="constructed", labels=("not_careful", "careful"), lengths=lens, mask=mask,
        time=tt, proba=p, label=lab, final_label=lab[rows, lens - 1].astype(np.int64),
        final_proba=p[rows, lens - 1], decision_step=ds, decision_time=tt[rows, ds],
    )


def test_decision_step_distribution_constructed():
    # Decision steps (lock-in): 0, 2, 3, 1; leader changes 0, 1, 2, 1.
    r = _result([[1, 1, 1], [0, 0, 1, 1], [1, 1, 0, 1], [0, 1]], dt=0.1)
    np.testing.assert_array_equal(r.decision_step, [0, 2, 3, 1])
    d = decision_step_distribution(r, within=(1, 3), at_steps=(0, 2, 3), max_hist=3)
    assert d["classifier"] == "constructed" and d["n"] == 4
    assert d["mean"] == pytest.approx(1.5)
    assert d["quantiles"]["min"] == 0.0 and d["quantiles"]["max"] == 3.0
    assert d["quantiles"]["median"] == pytest.approx(1.5)
    assert d["decision_time_s"]["max"] == pytest.approx(0.3)
    assert d["frac_within"] == {1: 0.25, 3: 0.75}
    # Every final label is 1. Step 0 label == 1: trials 0 and 2; step 2 (3 trials long
    # enough): trials 0 and 1; step 3 (2 trials): both.
    assert d["frac_leader_is_final_at"] == {0: 0.5, 2: pytest.approx(2 / 3), 3: 1.0}
    assert d["n_leader_changes"] == pytest.approx(1.0)
    assert d["hist"] == [1, 1, 1, 1]  # steps 0, 1, 2 and one ">= 3"
    d = decision_step_distribution(_result([[1, 1]], dt=0.1), at_steps=(5,))
    assert math.isnan(d["frac_leader_is_final_at"][5])


def test_anticipation_curve_constructed():
    # dt = 0.05 s. Trial A (true careful=1): labels 0,0,1,1,1 (t = 0..0.2).
    # Trial B (true 0): 1,0 (t = 0, 0.05), ends early -> final 0 afterwards.
    r = _result([[0, 0, 1, 1, 1], [1, 0]], dt=0.05)
    curve = anticipation_curve({"c": r, "d": r}, ["careful", "not_careful"], times=[0.0, 0.05, 0.1, 0.2, 1.0])
    # t=0: A 0 (wrong), B 1 (wrong) -> 0; t=0.05: A 0 wrong, B 0 right -> .5;
    # t=0.1: A 1 right, B ended (final 0) right -> 1; t=0.2, 1.0 -> 1.
    np.testing.assert_allclose(curve.accuracy["c"], [0.0, 0.5, 1.0, 1.0, 1.0])
    np.testing.assert_array_equal(curve.n_still_moving, [2, 1, 1, 0, 0])
    assert curve.n_trials == 2
    rows = curve.rows()
    assert rows[1] == {"t_s": 0.05, "n_still_moving": 1, "c": 0.5, "d": 0.5}
    default = anticipation_curve({"c": r}, [1, 0], step_s=0.1)
    np.testing.assert_allclose(default.times, [0.0, 0.1, 0.2])
    # A tie (-1) counts as wrong.
    tie = _result([[-1, -1]], dt=0.1)
    assert anticipation_curve({"c": tie}, [0], times=[0.0]).accuracy["c"][0] == 0.0


def test_anticipation_curve_refuses():
    with pytest.raises(ValueError, match="no results"):
        anticipation_curve({}, [0])
    with pytest.raises(ValueError, match="same trials"):
        anticipation_curve({"a": _result([[0, 1]], 0.1), "b": _result([[0]], 0.1)}, [0])


def test_calibration():
    assert brier_score([1.0, 0.0, 0.5], [1, 0, 1]) == pytest.approx(0.25 / 3)
    tab = reliability_table([0.05, 0.15, 0.95, 1.0], ["not_careful", "careful", "careful", "careful"], n_bins=10)
    assert len(tab) == 10 and tab[0]["n"] == 1 and tab[1]["observed_frac_careful"] == 1.0
    assert tab[0]["observed_frac_careful"] == 0.0 and tab[0]["bin_hi"] == pytest.approx(0.1)
    assert tab[9]["n"] == 2 and tab[9]["mean_predicted"] == pytest.approx(0.975)
    assert math.isnan(tab[5]["mean_predicted"])
    r = _result([[1, 1], [0, 0]], dt=0.1)
    c = calibration(r, [1, 0])
    assert c["classifier"] == "constructed" and c["brier"] == pytest.approx(0.04)
    assert sum(row["n"] for row in c["reliability"]) == 2
