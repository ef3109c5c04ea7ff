"""Tests of carefulness.belief.results: result containers, padding, leaders and lock-in."""

from __future__ import annotations

import numpy as np
import pytest

from carefulness.belief import BatchResult, TrialResult, leader_labels, lock_in_step
from carefulness.belief.results import assemble_batch, label_index, pad_trials


def test_lock_in_step_constructed():
    assert lock_in_step([1, 1, 1]) == 0
    assert lock_in_step([-1, 1, 0, 0, 1, 1]) == 4
    assert lock_in_step([0, 1, 0]) == 2
    assert lock_in_step([1]) == 0
    lab = np.array([[0, 0, 1, 1, -1], [1, 0, 0, -1, -1], [-1, -1, -1, -1, -1]])
    np.testing.assert_array_equal(lock_in_step(lab, [4, 3, 5]), [2, 1, 0])


def test_leader_labels():
    p = np.array([[[0.6, 0.4], [0.5, 0.5], [0.2, 0.8], [np.nan, np.nan]]])
    np.testing.assert_array_equal(leader_labels(p), [[0, -1, 1, -1]])
    np.testing.assert_array_equal(leader_labels([[0.2, 0.3, 0.5], [0.4, 0.4, 0.2]]), [2, -1])


def test_pad_trials():
    X, XD, TT, mask, lens = pad_trials([[0.5, 0.4, 0.3], [0.2]], [[-1.0, -1.0, -1.0], [-0.5]],
                                       [[2.0, 2.1, 2.25], [7.0]], dt=0.01)
    np.testing.assert_array_equal(lens, [3, 1])
    np.testing.assert_array_equal(mask, [[True, True, True], [True, False, False]])
    np.testing.assert_array_equal(X, [[0.5, 0.4, 0.3], [0.2, 0.0, 0.0]])
    np.testing.assert_array_equal(XD[1], [-0.5, 0.0, 0.0])
    np.testing.assert_allclose(TT[0], [0.0, 0.1, 0.25])  # since the trial's first sample
    assert TT[1, 0] == 0.0 and np.all(np.isnan(TT[1, 1:]))
    _, _, TT, _, _ = pad_trials(np.zeros((2, 4)), np.zeros((2, 4)), None, dt=0.5, lengths=[4, 2])
    np.testing.assert_array_equal(TT[0], [0.0, 0.5, 1.0, 1.5])
    assert np.all(np.isnan(TT[1, 2:]))


@pytest.mark.parametrize(
    "xs,xdots,times,match",
    [
        ([], [], None, "no trials"),
        ([[0.1]], [[0.1], [0.2]], None, "same number"),
        ([[0.1, 0.2]], [[0.1]], None, "equal lengths"),
        ([[0.1, 0.2]], [[0.1, 0.2]], [[0.0]], "equal lengths"),
        ([[]], [[]], None, "at least one sample"),
        ([[0.1, np.nan]], [[0.1, 0.2]], None, "finite"),
        ([[0.1, 0.2]], [[np.inf, 0.2]], None, "finite"),
    ],
)
def test_pad_trials_refuses(xs, xdots, times, match):
    with pytest.raises(ValueError, match=match):
        pad_trials(xs, xdots, times, dt=0.01)


def test_assemble_batch_and_trial():
    P = np.array([[[0.6, 0.4], [0.3, 0.7], [0.2, 0.8]], [[0.45, 0.55], [9.0, 9.0], [9.0, 9.0]]])
    lab = leader_labels(P)
    mask = np.array([[True, True, True], [True, False, False]])
    TT = np.where(mask, np.array([0.0, 0.1, 0.2]), np.nan)
    lens = np.array([3, 1])
    r = assemble_batch("demo", ("not_careful", "careful"), P, lab, TT, mask, lens, f=np.zeros((2, 3, 2)))
    assert isinstance(r, BatchResult) and r.n_trials == 2
    np.testing.assert_array_equal(r.label, [[0, 1, 1], [1, -1, -1]])
    assert np.all(np.isnan(r.proba[1, 1:]))
    np.testing.assert_array_equal(r.final_label, [1, 1])
    np.testing.assert_array_equal(r.final_proba, [[0.2, 0.8], [0.45, 0.55]])
    np.testing.assert_array_equal(r.p_careful, [0.8, 0.55])
    np.testing.assert_array_equal(r.decision_step, [1, 0])
    np.testing.assert_allclose(r.decision_time, [0.1, 0.0])
    t = r.trial(1)
    assert isinstance(t, TrialResult)
    assert t.proba.shape == (1, 2) and t.f.shape == (1, 2) and t.error is None and t.committed is None
    assert t.final_label_name == "careful"
    np.testing.assert_array_equal(t.final_proba, [0.45, 0.55])
    t.proba[0, 0] = -1.0  # a copy
    assert r.proba[1, 0, 0] == 0.45
    r2 = assemble_batch("demo", ("a", "b"), P, lab, TT, mask, lens, decision_step=np.array([2, 0]))
    np.testing.assert_array_equal(r2.decision_step, [2, 0])
    tie = TrialResult("x", ("a", "b"), np.zeros(1), np.full((1, 2), 0.5), np.array([-1], np.int8), -1, 0, 0.0)
    assert tie.final_label_name is None


def test_label_index():
    labels = ("not_careful", "careful")
    np.testing.assert_array_equal(label_index(["careful", "not_careful"], labels), [1, 0])
    np.testing.assert_array_equal(label_index(np.array([1, 0, 1]), labels), [1, 0, 1])
    with pytest.raises(ValueError):
        label_index(["sloppy"], labels)
