"""Tests of carefulness.belief.model: the model protocol and the choice of the fast GMR path."""

from __future__ import annotations

import numpy as np
import pytest

from _ds_data import MODELS, HandGMR, LinearDS
from carefulness.belief import DSModel, PaperClassifier
from carefulness.belief.model import ModelEvaluator


def test_models_follow_protocol():
    assert isinstance(MODELS[0], DSModel)
    assert isinstance(LinearDS(1.0), DSModel)
    assert not isinstance(object(), DSModel)


def test_fast_path_used_and_agrees_with_the_model():
    m = MODELS[0]
    ev = ModelEvaluator(m)
    assert ev.fast_f and ev.fast_logpdf and ev.gmr is not None
    x = np.linspace(-0.1, 0.7, 41)
    xd = np.linspace(-1.2, 0.2, 41)
    np.testing.assert_allclose(ev.f_vec(x), m.predict(x[:, None]).ravel(), rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(ev.logpdf_vec(x, xd), m.conditional_logpdf(x[:, None], xd[:, None]), rtol=1e-9)
    assert ev.f_scalar(0.3) == pytest.approx(float(m.predict(np.array([[0.3]]))[0, 0]), rel=1e-12)


def test_slow_path_calls_the_model():
    lin = LinearDS(2.0, 0.5)
    ev = ModelEvaluator(lin)
    assert not ev.fast_f and not ev.fast_logpdf and ev.gmr is None
    assert ev.f_scalar(0.25) == -0.5
    np.testing.assert_array_equal(ev.f_vec(np.array([[0.5, 1.0]])), [[-1.0, -2.0]])
    assert ev.logpdf_scalar(1.0, -2.0) == pytest.approx(float(lin.conditional_logpdf([[1.0]], [[-2.0]])[0]))
    np.testing.assert_allclose(ev.logpdf_vec([1.0, 0.5], [-2.0, 0.0]), lin.conditional_logpdf([1.0, 0.5], [-2.0, 0.0]))


def test_wrong_gmr_params_fall_back_with_a_warning():
    class Wrong(HandGMR):
        def gmr_params(self):
            p = list(super().gmr_params())
            p[2] = p[2] * 2.0
            return tuple(p)

    class WrongVariance(HandGMR):
        def gmr_params(self):
            p = list(super().gmr_params())
            p[5] = p[5] * 2.0
            return tuple(p)

    m = MODELS[0]
    with pytest.warns(RuntimeWarning, match="predict"):
        clf = PaperClassifier([Wrong(m.priors, m.means, m.covs), MODELS[1]], eps=4.0, dt=1 / 120)
    assert not clf.evaluators[0].fast_f and not clf.evaluators[0].fast_logpdf
    clf.step(0.3, -0.5)
    assert clf.f[0] == pytest.approx(float(m.predict(np.array([[0.3]]))[0, 0]), rel=1e-12)
    with pytest.warns(RuntimeWarning, match="conditional_logpdf"):
        ev = ModelEvaluator(WrongVariance(m.priors, m.means, m.covs))
    assert ev.fast_f and not ev.fast_logpdf


def test_five_params_give_f_only():
    class NoVariance(HandGMR):
        def gmr_params(self):
            return super().gmr_params()[:5]

    m = MODELS[1]
    ev = ModelEvaluator(NoVariance(m.priors, m.means, m.covs))
    assert ev.fast_f and not ev.fast_logpdf
    assert ev.logpdf_scalar(0.3, -0.4) == pytest.approx(float(m.conditional_logpdf([[0.3]], [[-0.4]])[0]))
