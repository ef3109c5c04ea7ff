"""Tests of carefulness.belief.decision: the causal commitment rule shared by every classifier."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from carefulness.belief.decision import Decisions, commit


def test_commit_by_hand() -> None:
    d = commit([0.5, 0.55, 0.7, 0.3, 0.95], 0.7)
    assert isinstance(d, Decisions)
    assert d.step.tolist() == [2] and d.label.tolist() == [1] and d.proba.tolist() == [0.7]
    assert d.decided.tolist() == [True]
    # the first step reaching the threshold, whichever label leads there
    d = commit([0.5, 0.45, 0.28, 0.9], 0.7)
    assert (d.step[0], d.label[0], d.proba[0]) == (2, 0, 0.28)
    # never reached: undecided, no label, no probability
    d = commit([0.5, 0.6, 0.4, 0.69], 0.7)
    assert d.step.tolist() == [-1] and d.label.tolist() == [-1] and np.isnan(d.proba[0])
    assert d.decided.tolist() == [False]
    assert d.step.dtype == np.int64 and d.label.dtype == np.int8


def test_commit_many_trials_with_lengths() -> None:
    P = np.array([
        [0.5, 0.9, 0.9, 0.9],     # step 1
        [0.5, 0.6, 0.95, 0.95],   # length 2: the 0.95 after its end does not count
        [0.2, np.nan, 0.5, 0.5],  # step 0, not careful
        [0.5, np.nan, 0.85, 0.5],  # a NaN is skipped, step 2
    ])
    d = commit(P, 0.8, lengths=[4, 2, 4, 4])
    assert d.step.tolist() == [1, -1, 0, 2]
    assert d.label.tolist() == [1, -1, 0, 1]
    np.testing.assert_array_equal(d.proba, [0.9, np.nan, 0.2, 0.85])


def test_threshold_one_commits_only_on_certainty() -> None:
    d = commit([[0.5, 0.999999, 1.0, 0.0], [0.5, 0.0, 1.0, 1.0], [0.5, 0.5, 0.5, 0.5]], 1.0)
    assert d.step.tolist() == [2, 1, -1]
    assert d.label.tolist() == [1, 0, -1]
    # the threshold classifiers emit {0, 0.5, 1}: the first 0 or 1 is their decision
    d = commit([0.5, 0.5, 0.0], 1.0)
    assert (d.step[0], d.label[0], d.proba[0]) == (2, 0, 0.0)


@pytest.mark.parametrize("threshold", [0.49, 1.01, -1.0, np.nan])
def test_threshold_outside_half_to_one_is_refused(threshold: float) -> None:
    with pytest.raises(ValueError, match=r"\[0.5, 1\]"):
        commit([0.5, 0.9], threshold)


def test_a_tie_is_never_a_decision() -> None:
    """A probability of exactly 0.5 has no leading label: it cannot be the label announced, at any threshold."""
    d = commit([[0.5, 0.5, 0.5], [0.5, 0.5, 0.2]], 0.5)
    assert d.step.tolist() == [-1, 2]
    assert d.label.tolist() == [-1, 0]


# ---------------------------------------------------------------------------------------------------- properties


def _reference(p: np.ndarray, threshold: float, n: int) -> tuple[int, int]:
    """The rule as the docstring states it, one step at a time: (step, label) of the first confident step."""
    for k in range(n):
        v = p[k]
        if np.isfinite(v) and v != 0.5 and max(v, 1.0 - v) >= threshold - 1e-12:  # a tie leads nowhere
            return k, int(v >= 0.5)
    return -1, -1


PROBS = arrays(np.float64, st.tuples(st.integers(1, 5), st.integers(1, 30)),
               elements=st.one_of(st.floats(0.0, 1.0), st.sampled_from([0.0, 1.0, 0.5, np.nan])))
# thresholds strictly above 0.5 (a tie at 0.5 has its own test above)
THRESHOLDS = st.one_of(st.floats(0.5, 1.0, exclude_min=True), st.sampled_from([0.6, 0.8, 0.99, 1.0]))


@settings(max_examples=200, deadline=None)
@given(P=PROBS, threshold=THRESHOLDS, data=st.data())
def test_commit_is_the_first_step_reaching_the_threshold(P: np.ndarray, threshold: float, data) -> None:
    n, tmax = P.shape
    lengths = np.array(data.draw(st.lists(st.integers(1, tmax), min_size=n, max_size=n)))
    d = commit(P, threshold, lengths)
    for i in range(n):
        step, label = _reference(P[i], threshold, int(lengths[i]))
        assert (d.step[i], d.label[i]) == (step, label)
        if step >= 0:
            assert d.proba[i] == P[i, step]
            assert max(d.proba[i], 1 - d.proba[i]) >= threshold - 1e-12
            # no earlier step was confident (a tie is never confident)
            earlier = P[i, :step]
            assert not np.any((np.nan_to_num(np.maximum(earlier, 1 - earlier), nan=0.0) >= threshold - 1e-12)
                              & (earlier != 0.5))
        else:
            assert np.isnan(d.proba[i])


@settings(max_examples=200, deadline=None)
@given(P=PROBS, threshold=THRESHOLDS, data=st.data())
def test_nothing_after_the_decision_matters(P: np.ndarray, threshold: float, data) -> None:
    """Changing every probability after step k changes no decision made at or before k, and the samples up to k
    alone (a trial that ends at k) give the same decision, or none when it comes later."""
    n, tmax = P.shape
    k = data.draw(st.integers(0, tmax - 1))
    Q = P.copy()
    Q[:, k + 1:] = data.draw(arrays(np.float64, (n, tmax - k - 1), elements=st.floats(0.0, 1.0)))
    a, b = commit(P, threshold), commit(Q, threshold)
    early = (a.step >= 0) & (a.step <= k)
    np.testing.assert_array_equal(a.step[early], b.step[early])
    np.testing.assert_array_equal(a.label[early], b.label[early])
    np.testing.assert_array_equal(a.proba[early], b.proba[early])
    # and a decision after k in one is after k in the other (or none)
    assert np.all((b.step[~early] > k) | (b.step[~early] == -1))
    cut = commit(P[:, : k + 1], threshold)
    np.testing.assert_array_equal(cut.step, np.where(early, a.step, -1))
    np.testing.assert_array_equal(cut.label, np.where(early, a.label, -1))


@settings(max_examples=100, deadline=None)
@given(P=PROBS)
def test_threshold_one_decides_on_zero_or_one_only(P: np.ndarray) -> None:
    d = commit(P, 1.0)
    for i in np.flatnonzero(d.decided):
        assert min(d.proba[i], 1 - d.proba[i]) <= 1e-12
    certain = (np.nan_to_num(np.minimum(P, 1 - P), nan=1.0) <= 1e-12).any(axis=1)
    np.testing.assert_array_equal(d.decided, certain)


@settings(max_examples=100, deadline=None)
@given(P=PROBS, lo=st.floats(0.5, 1.0, exclude_min=True), hi=st.floats(0.5, 1.0, exclude_min=True))
def test_a_higher_threshold_never_decides_earlier(P: np.ndarray, lo: float, hi: float) -> None:
    lo, hi = min(lo, hi), max(lo, hi)
    a, b = commit(P, lo), commit(P, hi)
    assert np.all(a.decided | ~b.decided)  # decided at hi -> decided at lo
    both = a.decided & b.decided
    assert np.all(a.step[both] <= b.step[both])


def test_one_trial_and_padded_batch_agree() -> None:
    rng = np.random.default_rng(1)
    trials = [rng.uniform(0, 1, n) for n in (5, 12, 1, 30)]
    P = np.full((4, 30), np.nan)
    for i, p in enumerate(trials):
        P[i, : p.size] = p
    d = commit(P, 0.9, [p.size for p in trials])
    for i, p in enumerate(trials):
        one = commit(p, 0.9)
        assert (one.step[0], one.label[0]) == (d.step[i], d.label[i])
