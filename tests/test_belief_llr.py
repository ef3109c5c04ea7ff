"""Tests of carefulness.belief.llr: the sequential likelihood-ratio classifier."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from _ds_data import DT, MODELS, LinearDS, integrate, random_hand_gmr, trials
from carefulness.belief import DEFAULT_CORRELATION_TIME_S, SequentialLLRClassifier, ess_weight


def test_ess_weight():
    assert ess_weight(120.0, 0.1) == pytest.approx(1 / 12)
    assert ess_weight(120.0, 0.0) == 1.0
    assert ess_weight(120.0) == ess_weight(120.0, DEFAULT_CORRELATION_TIME_S)
    assert SequentialLLRClassifier(MODELS, threshold=4.6, dt=DT).weight == pytest.approx(1 / 12)


def test_threshold_and_weight():
    lin = [LinearDS(2.0, 0.5), LinearDS(1.0, 0.5)]
    # Constant increments: x = 1, xdot = -1 (the careful mean): per step
    # log N(0; 0, .5) - log N(1; 0, .5) = 0.5 * (1/0.5)**2 = 2; weight 1 -> LLR_t = 2 (t+1).
    clf = SequentialLLRClassifier(lin, threshold=5.0, weight=1.0, dt=0.01)
    r = clf.run_trial(np.ones(6), -np.ones(6))
    np.testing.assert_allclose(r.llr, 2.0 * np.arange(1, 7), atol=1e-12)
    assert r.committed and r.decision_step == 2 and r.final_label == 1
    assert r.decision_time == pytest.approx(0.02)
    assert r.proba[0, 1] == pytest.approx(1 / (1 + math.exp(-2.0)))
    # A prior and no crossing: decided by sign at the end.
    clf = SequentialLLRClassifier(lin, threshold=50.0, weight=0.5, prior=0.2, dt=0.01)
    r = clf.run_trial(np.ones(6), -np.ones(6))
    np.testing.assert_allclose(r.llr, math.log(0.25) + np.arange(1, 7), atol=1e-12)
    assert not r.committed and r.decision_step == 5 and r.final_label == 1
    np.testing.assert_array_equal(r.label, [0, 1, 1, 1, 1, 1])


def test_arguments_checked():
    with pytest.raises(ValueError, match="exactly two"):
        SequentialLLRClassifier([LinearDS(1.0)] * 3, threshold=4.6, labels=("a", "b", "c"))
    with pytest.raises(ValueError, match="prior"):
        SequentialLLRClassifier(MODELS, threshold=4.6, prior=1.0)
    with pytest.raises(ValueError, match="threshold"):
        SequentialLLRClassifier(MODELS, threshold=0.0)


@pytest.mark.parametrize("models", [MODELS, [LinearDS(2.0, 0.2), LinearDS(1.0, 0.2)]])
def test_streaming_equals_batch(models):
    rng = np.random.default_rng(1)
    xs, xds, _ = trials(models, 6, rng)
    times = [np.arange(len(x)) * DT + 3.0 for x in xs]  # absolute timestamps: onset subtracted
    llr = SequentialLLRClassifier(models, threshold=4.6, dt=DT)
    batch = llr.replay_batch(xs, xds, times)
    for i in range(len(xs)):
        tr = llr.run_trial(xs[i], xds[i], times[i])
        bt = batch.trial(i)
        np.testing.assert_allclose(bt.proba, tr.proba, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(bt.label, tr.label)
        assert bt.final_label == tr.final_label
        assert bt.decision_step == tr.decision_step
        assert bt.decision_time == pytest.approx(tr.decision_time, abs=1e-12)
        np.testing.assert_allclose(bt.llr, tr.llr, rtol=0, atol=1e-10)
        assert bt.committed == tr.committed
    b = llr.replay_batch(xs, xds)
    assert np.all(np.isnan(b.llr[~b.mask])) and np.all(b.label[~b.mask] == -1)


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.integers(0, 2**32 - 1))
def test_probabilities_stay_a_distribution(seed):
    rng = np.random.default_rng(seed)
    models = [random_hand_gmr(rng), random_hand_gmr(rng)]
    T = int(rng.integers(1, 150))
    x = rng.uniform(-0.2, 0.8, T)
    xd = rng.uniform(-3.0, 1.0, T)
    llr = SequentialLLRClassifier(models, threshold=4.6, dt=DT).run_trial(x, xd)
    assert np.all((llr.proba >= 0) & (llr.proba <= 1))
    np.testing.assert_allclose(llr.proba.sum(axis=1), 1.0, atol=1e-12)


@pytest.mark.parametrize("label", [0, 1])
def test_own_trajectory_classified_early(label):
    x, xd = integrate(MODELS[label], 0.5, 150)
    llr = SequentialLLRClassifier(MODELS, threshold=4.6, dt=DT).run_trial(x, xd)
    assert llr.final_label == label and llr.committed
    assert llr.decision_step <= 40
    # Slow path (models without gmr_params) agrees on the linear DS.
    lin = [LinearDS(2.0, 0.2), LinearDS(1.0, 0.2)]
    x, xd = integrate(lin[label], 0.5, 60)
    assert SequentialLLRClassifier(lin, threshold=4.6, dt=DT).run_trial(x, xd).final_label == label


def test_fast_path_flags():
    llr = SequentialLLRClassifier(MODELS, threshold=4.6, dt=DT)
    assert all(ev.fast_logpdf for ev in llr.evaluators)
