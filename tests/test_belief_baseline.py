"""Tests of carefulness.belief.baseline: prefix features and the logistic-regression baseline."""

from __future__ import annotations

import numpy as np
import pytest
from sklearn.base import clone
from sklearn.exceptions import NotFittedError

from _ds_data import MODELS, trials
from carefulness.belief import PREFIX_FEATURES, PrefixFeatureBaseline, prefix_features


def test_prefix_features():
    F = prefix_features([0.5, 0.4, 0.2], [-1.0, -3.0, -2.0], [1.0, 1.1, 1.2])
    assert F.shape == (3, len(PREFIX_FEATURES))
    np.testing.assert_allclose(F[2], [2.0, 3.0, 0.2, 0.3, 0.2, -2.0])
    np.testing.assert_allclose(F[0], [1.0, 1.0, 0.0, 0.0, 0.5, -1.0])


def test_prefix_features_are_causal():
    rng = np.random.default_rng(0)
    x, xd, t = rng.uniform(size=20), rng.normal(size=20), np.arange(20) * 0.01
    full = prefix_features(x, xd, t)
    np.testing.assert_array_equal(prefix_features(x[:8], xd[:8], t[:8]), full[:8])


def test_baseline_fits_and_predicts():
    rng = np.random.default_rng(4)
    xs, xds, y = trials(MODELS, 20, rng, 60, 120)
    est = PrefixFeatureBaseline()
    with pytest.raises(NotFittedError):
        est.predict_proba_trial(xs[0], xds[0])
    with pytest.raises(NotFittedError):
        est.replay_batch(xs, xds)
    assert est.fit(xs, xds, np.array(["not_careful", "careful"])[y]) is est
    assert est.n_features_in_ == 6 and est.n_training_rows_ > 20
    P = est.predict_proba_trial(xs[0], xds[0])
    assert P.shape == (len(xs[0]), 2)
    np.testing.assert_allclose(P.sum(axis=1), 1.0)
    r = est.replay_batch(xs, xds)
    assert np.mean(r.final_label == y) >= 0.8
    np.testing.assert_allclose(r.trial(0).proba, P)
    # Labels as indices train the same model as labels as names.
    est_i = PrefixFeatureBaseline().fit(xs, xds, y)
    np.testing.assert_array_equal(est_i.predict_proba_trial(xs[0], xds[0]), P)
    assert clone(est).get_params()["C"] == 1.0
    with pytest.raises(ValueError, match="one label per trial"):
        PrefixFeatureBaseline().fit(xs, xds, y[:-1])
