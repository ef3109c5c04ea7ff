"""Tests of carefulness.belief.threshold: the majority class and the one-figure threshold baselines."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from carefulness.belief.decision import commit
from carefulness.belief.threshold import MajorityClassifier, ThresholdClassifier, fit_threshold

NC, C = "not_careful", "careful"


def _ba(pred: np.ndarray, y: np.ndarray) -> float:
    return float(np.mean([np.mean(pred[y == c] == c) for c in (0, 1) if np.any(y == c)]))


# ------------------------------------------------------------------------------------------------ fit_threshold


def test_fit_threshold_by_hand() -> None:
    assert fit_threshold([1.0, 2.0, 3.0, 4.0], [0, 0, 1, 1]) == (2.5, True, 1.0)
    assert fit_threshold([1.0, 2.0, 3.0, 4.0], [1, 1, 0, 0]) == (2.5, False, 1.0)
    # one value of each label: the midpoint
    assert fit_threshold([1.0, 3.0], [0, 1]) == (2.0, True, 1.0)
    # overlap: values 1..5 labelled 0 1 0 1 1. Careful above 1.5: (1/2 + 3/3) / 2 = 0.75; above 3.5: both empty
    # right, two of three full: (1 + 2/3) / 2, the best
    cut, above, ba = fit_threshold([1, 2, 3, 4, 5], [0, 1, 0, 1, 1])
    assert (cut, above) == (3.5, True) and ba == pytest.approx((1.0 + 2 / 3) / 2)
    # order of the inputs does not matter
    assert fit_threshold([5, 1, 4, 2, 3], [1, 0, 1, 1, 0]) == (cut, above, ba)


def test_fit_threshold_ties_go_to_the_lowest_cut_and_careful_above() -> None:
    # every cut gives 0.5 on labels that do not depend on the value: the first candidate, below every value
    cut, above, ba = fit_threshold([1.0, 1.0, 2.0, 2.0], [0, 1, 0, 1])
    assert (cut, above, ba) == (0.0, True, 0.5)
    # a single label: predicting it everywhere is perfect; careful below the lowest cut = all not careful
    assert fit_threshold([1.0, 2.0], [0, 0]) == (0.0, False, 1.0)
    assert fit_threshold([1.0, 2.0], [1, 1]) == (0.0, True, 1.0)


def test_fit_threshold_without_values_is_refused() -> None:
    with pytest.raises(ValueError, match="no training values"):
        fit_threshold([], [])


@settings(max_examples=150, deadline=None)
@given(data=st.lists(st.tuples(st.integers(0, 12).map(float), st.integers(0, 1)), min_size=1, max_size=25))
def test_fit_threshold_is_the_best_cut(data) -> None:
    v = np.array([a for a, _ in data])
    y = np.array([b for _, b in data])
    cut, above, ba = fit_threshold(v, y)
    pred = (v > cut) if above else (v <= cut)
    assert ba == pytest.approx(_ba(pred.astype(int), y))
    # no cut anywhere (every half-integer and both ends) and no direction does better
    for c in np.arange(-1.0, 14.0, 0.5):
        for up in (True, False):
            p = (v > c) if up else (v <= c)
            assert _ba(p.astype(int), y) <= ba + 1e-12


# ------------------------------------------------------------------------------------------ ThresholdClassifier


def test_threshold_classifier_by_hand() -> None:
    clf = ThresholdClassifier("peak_speed").fit([0.3, 0.4, 0.6, 0.7], [NC, NC, C, C])
    assert clf.name == "peak_speed_threshold"
    assert (clf.cut_, clf.careful_above_, clf.training_balanced_accuracy_) == (0.5, True, 1.0)
    crossing, never, at_end = clf.predict_proba_trials([[0.1, 0.3, 0.55, 0.6], [0.1, 0.2, 0.3], [0.2, 0.4, 0.51]])
    # undecided (0.5) until the figure crosses the cut, then the label above it
    assert crossing.tolist() == [0.5, 0.5, 1.0, 1.0]
    # the motion ended below the cut: the label below it, at the last step
    assert never.tolist() == [0.5, 0.5, 0.0]
    assert at_end.tolist() == [0.5, 0.5, 1.0]
    # careful below the cut: the labels swap
    slow = ThresholdClassifier("elapsed").fit([1.0, 1.2, 0.5, 0.6], [NC, NC, C, C])
    assert (slow.cut_, slow.careful_above_) == (0.8, False)
    a, b = slow.predict_proba_trials([np.arange(0, 1.0, 0.25), np.arange(0, 0.7, 0.25)])
    assert a.tolist() == [0.5, 0.5, 0.5, 1.0]  # never over 0.8 s: careful, announced at the end
    assert b.tolist() == [0.5, 0.5, 1.0]


def test_threshold_classifier_uses_the_running_maximum() -> None:
    """A figure that falls back under the cut has still crossed it: the announcement stands."""
    clf = ThresholdClassifier("peak_speed").fit([0.3, 0.7], [NC, C])
    (p,) = clf.predict_proba_trials([[0.1, 0.9, 0.2, 0.1]])
    assert p.tolist() == [0.5, 1.0, 1.0, 1.0]


def test_threshold_decisions_with_threshold_one() -> None:
    """Every trial is decided: at the crossing with the label above, or at its last step with the other one."""
    clf = ThresholdClassifier("elapsed").fit([0.8, 0.9, 1.5, 1.6], [NC, NC, C, C])  # long = careful
    t_long, t_short = np.arange(0, 2.0, 0.1), np.arange(0, 0.7, 0.1)
    P = clf.predict_proba_trials([t_long, t_short])
    d = commit(np.vstack([P[0], np.r_[P[1], np.full(t_long.size - t_short.size, np.nan)]]), 1.0,
               [t_long.size, t_short.size])
    assert d.decided.all()
    assert d.label.tolist() == [1, 0]
    assert d.step[0] == int(np.argmax(t_long > clf.cut_)) and d.step[1] == t_short.size - 1


@settings(max_examples=150, deadline=None)
@given(
    values=st.lists(st.floats(0.0, 3.0), min_size=2, max_size=40),
    k=st.integers(0, 39),
    later=st.lists(st.floats(0.0, 3.0), min_size=40, max_size=40),
    cut=st.floats(0.1, 2.9),
    above=st.booleans(),
)
def test_threshold_classifier_is_causal(values, k, later, cut, above) -> None:
    """Changing the figure after step k changes no output up to k; a trial cut at k (its motion ended there) agrees
    before k and differs at most at k (the end-of-motion rule)."""
    clf = ThresholdClassifier("peak_speed")
    clf.cut_, clf.careful_above_, clf.training_balanced_accuracy_ = cut, above, 1.0
    r = np.asarray(values)
    k = min(k, r.size - 1)
    r2 = r.copy()
    r2[k + 1:] = later[: r.size - k - 1]
    p, p2 = clf.predict_proba_trials([r, r2])
    np.testing.assert_array_equal(p[: k + 1] if k < r.size - 1 else p, p2[: k + 1] if k < r.size - 1 else p2)
    (cut_short,) = clf.predict_proba_trials([r[: k + 1]])
    np.testing.assert_array_equal(cut_short[:k], p[:k])
    assert set(np.unique(p)) <= {0.0, 0.5, 1.0}
    # once announced, a label never changes
    first = np.flatnonzero(p != 0.5)
    if first.size:
        assert np.all(p[first[0]:] == p[first[0]])


def test_threshold_classifier_unfitted_and_params() -> None:
    clf = ThresholdClassifier("elapsed")
    with pytest.raises(NotFittedError):
        clf.predict_proba_trials([[0.1, 0.2]])
    assert clf.get_params() == {"feature": "elapsed", "labels": (NC, C)}
    fitted = clf.fit([0.1, 0.9], [NC, C])
    assert fitted is clf and clf.get_params()["feature"] == "elapsed"
    assert not hasattr(clone(clf), "cut_")


# ------------------------------------------------------------------------------------------- MajorityClassifier


def test_majority_classifier() -> None:
    m = MajorityClassifier()
    with pytest.raises(NotFittedError):
        m.predict_proba_trials([3])
    assert m.fit([C, NC, C]) is m
    assert (m.label_, m.share_careful_) == (1, pytest.approx(2 / 3))
    a, b = m.predict_proba_trials([3, 1])
    assert a.tolist() == [1.0, 1.0, 1.0] and b.tolist() == [1.0]
    assert MajorityClassifier().fit([NC, NC, C]).label_ == 0
    assert MajorityClassifier().fit([NC, C]).label_ == 1  # a tie: careful
    assert MajorityClassifier().fit([0, 0, 1]).label_ == 0  # indices work as labels
    with pytest.raises(ValueError, match="no training trials"):
        MajorityClassifier().fit([])
    # announced at the first step (commitment threshold 1)
    (p,) = MajorityClassifier().fit([NC]).predict_proba_trials([4])
    d = commit(p, 1.0)
    assert (d.step[0], d.label[0]) == (0, 0)
    assert MajorityClassifier.name == "majority" and clone(m).get_params() == {"labels": (NC, C)}
