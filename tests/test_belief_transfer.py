"""Tests of carefulness.belief.transfer: 3-D prefix features, calibrated with the participant's other trials."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from _inputs import C, NC, cohort
from carefulness.belief.transfer import CALIBRATIONS, TransferClassifier, TransferStream, reference_stats
from carefulness.features import PREFIX_FEATURES, prefix_features

RATE = 120.0
#: Training people differ by tempo (a factor of two) and lift more than a full cup changes either.
TRAIN = {"a": (1.0, 0.03), "b": (1.45, 0.05), "c": (0.72, 0.02), "d": (1.2, 0.025)}
#: New people: one slower and one faster than anyone seen.
TEST = {"e": (0.6, 0.045), "f": (1.7, 0.02)}


def _features(trials) -> list[np.ndarray]:
    return [prefix_features(t.t, t.position, t.speed, RATE) for t in trials]


@pytest.fixture(scope="module")
def data():
    train = cohort(TRAIN, 4, seed=1)
    test = cohort(TEST, 4, seed=2)
    return {
        "train": (_features(train), [t.label for t in train], [t.participant for t in train]),
        "test": (_features(test), [t.label for t in test], [t.participant for t in test]),
    }


@pytest.fixture(scope="module")
def fitted(data) -> dict[str, TransferClassifier]:
    F, y, g = data["train"]
    return {cal: TransferClassifier(C=1.0, calibration=cal, rate_hz=RATE).fit(F, y, g) for cal in CALIBRATIONS}


def _balanced_at_end(P, y) -> float:
    pred = np.array([p[-1] > 0.5 for p in P])
    truth = np.array([lab == C for lab in y])
    return float(np.mean([np.mean(pred[truth == v] == v) for v in (False, True)]))


# ------------------------------------------------------------------------------------------------ reference_stats


def test_reference_stats_by_hand() -> None:
    a = np.array([[1.0, 10.0], [2.0, 20.0], [3.0, 30.0]])
    b = np.array([[3.0, 30.0]])  # one step only: held at its last value
    mean, sd = reference_stats([a, b], 4)
    np.testing.assert_allclose(mean, [[2.0, 20.0], [2.5, 25.0], [3.0, 30.0], [3.0, 30.0]])
    np.testing.assert_allclose(sd, [[1.0, 10.0], [0.5, 5.0], [0.0, 0.0], [0.0, 0.0]])
    assert reference_stats([a], 3) is None  # one other trial: no spread
    assert reference_stats([], 3) is None


# ----------------------------------------------------------------------------------------------- streaming = batch


@pytest.mark.parametrize("calibration", CALIBRATIONS)
def test_stream_equals_batch(data, fitted, calibration: str) -> None:
    clf = fitted[calibration]
    F, _, g = data["test"]
    # make one trial longer than every other trial of its participant (the references end before it does)
    F = list(F)
    F[0] = np.vstack([F[0], np.repeat(F[0][-1:], 40, axis=0)])
    batch = clf.predict_proba_trials(F, g)
    for i, f in enumerate(F):
        refs = [F[j] for j in range(len(F)) if j != i and g[j] == g[i]]
        s = clf.stream(reference=refs)
        assert isinstance(s, TransferStream)
        streamed = np.array([s.step(row) for row in f])
        np.testing.assert_allclose(streamed, batch[i], rtol=0, atol=1e-12)
        assert batch[i].shape == (f.shape[0],)
        assert np.all((batch[i] >= 0) & (batch[i] <= 1))


def test_stream_without_references_is_uncalibrated(fitted, data) -> None:
    """Fewer than two other trials of the person: nothing to standardise with, the features go in as they are."""
    F, _, _ = data["test"]
    clf = fitted["participant"]
    one = clf.predict_proba_trials([F[0]], ["e"])[0]  # alone in its group
    s = clf.stream(reference=[F[1]])
    np.testing.assert_allclose([s.step(r) for r in F[0]], one, atol=1e-12)
    s = clf.stream()
    np.testing.assert_allclose([s.step(r) for r in F[0]], one, atol=1e-12)


# ---------------------------------------------------------------------------------------------------- calibration


def test_participant_calibration_uses_only_the_participants_other_trials(data, fitted) -> None:
    clf = fitted["participant"]
    F, _, g = data["test"]
    F = list(F)
    base = clf.predict_proba_trials(F, g)
    e = [i for i, p in enumerate(g) if p == "e"]
    f_ = [i for i, p in enumerate(g) if p == "f"]
    # another participant's data, changed entirely: nothing of this participant changes
    G = list(F)
    for j in f_:
        G[j] = F[j] * 1.7 + 0.3
    changed = clf.predict_proba_trials(G, g)
    for i in e:
        np.testing.assert_array_equal(changed[i], base[i])
    # the same participant's other trial changed: the calibration moves (it is really used)
    H = list(F)
    H[e[1]] = F[e[1]] + 1.0
    moved = clf.predict_proba_trials(H, g)
    assert not np.allclose(moved[e[0]], base[e[0]])
    # without calibration, the other trials never matter
    raw = fitted["none"]
    np.testing.assert_array_equal(raw.predict_proba_trials(H, g)[e[0]], raw.predict_proba_trials(F, g)[e[0]])
    # the reference is the other trials only: the batch equals a stream calibrated with them (not with itself)
    s = clf.stream([F[j] for j in e[1:]])
    np.testing.assert_allclose([s.step(r) for r in F[e[0]]], base[e[0]], atol=1e-12)
    s = clf.stream([F[j] for j in e])  # itself among the references: a different calibration
    assert not np.allclose([s.step(r) for r in F[e[0]]], base[e[0]], atol=1e-9)


@settings(max_examples=25, deadline=None)
@given(k=st.integers(0, 60), scale=st.floats(0.2, 5.0), shift=st.floats(-2.0, 2.0), which=st.integers(0, 7))
def test_changing_a_trials_later_samples_changes_nothing_earlier(data, fitted, k, scale, shift, which) -> None:
    """Causal per trial: rows after step k of the trial's prefix features, changed, leave rows 0..k as they were."""
    F, _, g = data["test"]
    F = list(F)
    i = which % len(F)
    k = min(k, F[i].shape[0] - 1)
    G = list(F)
    G[i] = F[i].copy()
    G[i][k + 1:] = F[i][k + 1:] * scale + shift
    for cal in CALIBRATIONS:
        a = fitted[cal].predict_proba_trials([F[i]], [g[i]])[0]
        b = fitted[cal].predict_proba_trials([G[i]], [g[i]])[0]
        np.testing.assert_array_equal(a[: k + 1], b[: k + 1])
        # and with the participant's other trials as the reference
        s1, s2 = (fitted[cal].stream([F[j] for j in range(len(F)) if j != i and g[j] == g[i]]) for _ in range(2))
        r1 = [s1.step(r) for r in F[i][: k + 1]]
        r2 = [s2.step(r) for r in G[i][: k + 1]]
        assert r1 == r2


def test_prediction_takes_no_label() -> None:
    """The calibration is unlabelled: prediction has no label argument at all (and the stream none either)."""
    import inspect

    assert list(inspect.signature(TransferClassifier.predict_proba_trials).parameters) == ["self", "features",
                                                                                          "groups"]
    assert list(inspect.signature(TransferClassifier.stream).parameters) == ["self", "reference", "max_steps"]


# ------------------------------------------------------------------------------------------------------- learning


def test_learns_a_separable_problem_and_transfers(data, fitted) -> None:
    """On new people whose tempo lies outside the training range, calibrated with their own other trials, the
    classifier gets the condition at the motion's end; uncalibrated, tempo and condition are confused."""
    F, y, g = data["test"]
    cal = _balanced_at_end(fitted["participant"].predict_proba_trials(F, g), y)
    raw = _balanced_at_end(fitted["none"].predict_proba_trials(F, g), y)
    assert cal >= 0.9, cal
    assert cal > raw
    # in-sample sanity: the training people themselves
    Ft, yt, gt = data["train"]
    assert _balanced_at_end(fitted["participant"].predict_proba_trials(Ft, gt), yt) >= 0.9
    assert fitted["participant"].n_features_in_ == len(PREFIX_FEATURES)
    # training rows: one per 0.1 s of each trial and its last step
    every = int(round(0.1 * RATE))
    assert fitted["none"].n_training_rows_ == sum(len(np.unique(np.r_[np.arange(0, f.shape[0], every),
                                                                     f.shape[0] - 1])) for f in Ft)


# ----------------------------------------------------------------------------------------------- sklearn manner


def test_sklearn_manner(data) -> None:
    F, y, g = data["train"]
    clf = TransferClassifier(C=0.5, calibration="participant", step_s=0.2, rate_hz=RATE)
    params = clf.get_params()
    with pytest.raises(NotFittedError):
        clf.predict_proba_trials(F[:1])
    with pytest.raises(NotFittedError):
        clf.stream()
    assert clf.fit(F, y, g) is clf
    assert clf.get_params() == params  # fit sets only trailing-underscore attributes
    assert params == {"C": 0.5, "calibration": "participant", "step_s": 0.2, "rate_hz": RATE, "max_iter": 2000,
                      "labels": (NC, C)}
    fresh = clone(clf)
    assert fresh.get_params() == params and not hasattr(fresh, "logreg_")
    # refit is deterministic
    again = TransferClassifier(**params).fit(F, y, g)
    np.testing.assert_array_equal(again.predict_proba_trials(F[:2], g[:2])[0], clf.predict_proba_trials(F[:2], g[:2])[0])


def test_refuses_what_it_cannot_fit(data) -> None:
    F, y, g = data["train"]
    with pytest.raises(ValueError, match="calibration must be one of"):
        TransferClassifier(calibration="global").fit(F, y, g)
    with pytest.raises(ValueError, match="one label and one participant per trial"):
        TransferClassifier().fit(F, y[:-1], g)
    with pytest.raises(ValueError, match="one label and one participant per trial"):
        TransferClassifier().fit(F, y, g[:-1])
    only = [i for i, lab in enumerate(y) if lab == C]
    with pytest.raises(ValueError, match="both labels"):
        TransferClassifier().fit([F[i] for i in only], [y[i] for i in only], [g[i] for i in only])
