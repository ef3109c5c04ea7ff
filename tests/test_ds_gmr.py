"""Tests of carefulness.ds.gmr: generic GMR against a brute-force reference, and the fast 1-D evaluator GMR1D."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import multivariate_normal

from _ds_data import MODELS, reaching_1d, spiral
from carefulness.ds import SEDS, gmr, gmr_conditional_logpdf, gmr_terms
from carefulness.ds.gmr import GMR1D, GMRParams
from carefulness.ds.gmm import mixture_logpdf


def _random_mixture(rng, K, d_in, d_out):
    D = d_in + d_out
    priors = rng.dirichlet(np.ones(K))
    means = rng.normal(size=(K, D)) * 2
    M = rng.normal(size=(K, D, D))
    covs = M @ np.swapaxes(M, -1, -2) + 0.3 * np.eye(D)
    return priors, means, covs


def _brute(x, priors, means, covs, d_in):
    """Per point, per component, textbook GMR and log p(y|x) terms."""
    K = len(priors)
    w = np.array([priors[k] * multivariate_normal(means[k, :d_in], covs[k, :d_in, :d_in]).pdf(x) for k in range(K)])
    h = w / w.sum()
    fk, ck = [], []
    for k in range(K):
        sxx, sxy = covs[k, :d_in, :d_in], covs[k, :d_in, d_in:]
        syx, syy = covs[k, d_in:, :d_in], covs[k, d_in:, d_in:]
        A = syx @ np.linalg.inv(sxx)
        fk.append(means[k, d_in:] + A @ (x - means[k, :d_in]))
        ck.append(syy - A @ sxy)
    return h, np.array(fk), np.array(ck)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), K=st.integers(1, 4), d_in=st.integers(1, 3), d_out=st.integers(1, 3))
def test_gmr_matches_brute_force(seed, K, d_in, d_out):
    rng = np.random.default_rng(seed)
    priors, means, covs = _random_mixture(rng, K, d_in, d_out)
    X = rng.normal(size=(7, d_in)) * 2
    Y = rng.normal(size=(7, d_out))
    f = gmr(X, priors, means, covs)
    h, fk = gmr_terms(X, priors, means, covs)
    lc = gmr_conditional_logpdf(X, Y, priors, means, covs)
    assert f.shape == (7, d_out) and h.shape == (7, K) and fk.shape == (7, K, d_out)
    for n in range(7):
        hb, fkb, ckb = _brute(X[n], priors, means, covs, d_in)
        np.testing.assert_allclose(h[n], hb, rtol=1e-8, atol=1e-12)
        np.testing.assert_allclose(fk[n], fkb, rtol=1e-8, atol=1e-10)
        np.testing.assert_allclose(f[n], hb @ fkb, rtol=1e-8, atol=1e-10)
        pb = sum(hb[k] * multivariate_normal(fkb[k], ckb[k]).pdf(Y[n]) for k in range(K))
        np.testing.assert_allclose(lc[n], np.log(pb), rtol=1e-8, atol=1e-10)


def test_far_points_stay_finite():
    """Log-sum-exp gating: every component density underflows, yet h is a proper distribution."""
    rng = np.random.default_rng(1)
    priors, means, covs = _random_mixture(rng, 3, 2, 2)
    X = np.array([[1e4, -1e4], [3e3, 2e3]])
    h, _ = gmr_terms(X, priors, means, covs)
    assert np.all(np.isfinite(h)) and np.allclose(h.sum(1), 1.0)
    assert np.all(np.isfinite(gmr(X, priors, means, covs)))


@pytest.fixture(scope="module")
def fitted2d():
    X, V = spiral(2, seed=3)
    return SEDS(n_components=3, objective="likelihood", max_iter=150, random_state=0).fit(X, V), X, V


def test_seds_predict_is_gmr_of_its_joint_mixture(fitted2d):
    m, X, V = fitted2d
    Xq = np.random.default_rng(0).normal(size=(50, 2)) * 10
    np.testing.assert_allclose(m.predict(Xq), gmr(Xq, m.priors_, m.means_, m.covariances_), rtol=1e-7, atol=1e-9)
    h, fk = m.gmr_terms(Xq)
    hg, fkg = gmr_terms(Xq, m.priors_, m.means_, m.covariances_)
    np.testing.assert_allclose(h, hg, rtol=1e-8, atol=1e-12)
    np.testing.assert_allclose(fk, fkg, rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(np.einsum("nk,nki->ni", h, fk), m.predict(Xq), rtol=1e-12, atol=1e-12)


def test_seds_densities_match_generic_mixture(fitted2d):
    m, X, V = fitted2d
    np.testing.assert_allclose(
        m.conditional_logpdf(X, V), gmr_conditional_logpdf(X, V, m.priors_, m.means_, m.covariances_), rtol=1e-7, atol=1e-8
    )
    np.testing.assert_allclose(
        m.joint_logpdf(X, V), mixture_logpdf(np.hstack([X, V]), m.priors_, m.means_, m.covariances_), rtol=1e-7, atol=1e-8
    )
    # log p(x, xdot) = log p(x) + log p(xdot | x)
    px = mixture_logpdf(X, m.priors_, m.means_[:, :2], m.covariances_[:, :2, :2])
    np.testing.assert_allclose(m.joint_logpdf(X, V), px + m.conditional_logpdf(X, V), rtol=1e-9, atol=1e-9)


# --------------------------------------------------------------------------- the fast 1-D evaluator


def _params_of(priors, means, covs) -> GMRParams:
    return GMRParams(
        priors, means[:, 0], means[:, 1], covs[:, 0, 0], covs[:, 1, 0] / covs[:, 0, 0],
        covs[:, 1, 1] - covs[:, 1, 0] ** 2 / covs[:, 0, 0],
    )


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10_000), K=st.integers(1, 4))
def test_gmr1d_matches_the_generic_gmr(seed, K):
    rng = np.random.default_rng(seed)
    priors, means, covs = _random_mixture(rng, K, 1, 1)
    g = GMR1D(_params_of(priors, means, covs))
    assert g.K == K and g.has_logpdf
    x = rng.normal(size=9) * 2
    y = rng.normal(size=9)
    f = gmr(x[:, None], priors, means, covs)[:, 0]
    lc = gmr_conditional_logpdf(x[:, None], y[:, None], priors, means, covs)
    np.testing.assert_allclose(g.f_vec(x), f, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.logpdf_vec(x, y), lc, rtol=1e-9, atol=1e-9)
    # The scalar path performs the vectorised path's operations (up to exp/log ulps).
    np.testing.assert_allclose([g.f_scalar(float(v)) for v in x], g.f_vec(x), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(
        [g.logpdf_scalar(float(a), float(b)) for a, b in zip(x, y)], g.logpdf_vec(x, y), rtol=1e-13, atol=1e-13
    )
    assert isinstance(g.f_scalar(0.3), float)
    # Any shape in, the same shape out.
    assert g.f_vec(x.reshape(3, 3)).shape == (3, 3)
    np.testing.assert_array_equal(g.f_vec(x.reshape(3, 3)).ravel(), g.f_vec(x))


def test_gmr1d_far_points_stay_finite():
    g = GMR1D(MODELS[0].gmr_params())
    x = np.array([-1e3, 1e3, 50.0])
    assert np.all(np.isfinite(g.f_vec(x))) and np.all(np.isfinite(g.logpdf_vec(x, -x)))
    assert np.isfinite(g.f_scalar(-1e3)) and np.isfinite(g.logpdf_scalar(1e3, 0.0))


def test_gmr1d_drops_empty_components_and_needs_cond_var_for_densities():
    rng = np.random.default_rng(3)
    priors, means, covs = _random_mixture(rng, 2, 1, 1)
    p = _params_of(priors, means, covs)
    with_empty = GMRParams(*(np.append(a, v) for a, v in zip(p, (0.0, 5.0, -1.0, 0.3, 2.0, 0.1))))
    g, g0 = GMR1D(p), GMR1D(with_empty)
    assert g0.K == 2
    x = np.linspace(-3, 3, 13)
    np.testing.assert_array_equal(g0.f_vec(x), g.f_vec(x))
    np.testing.assert_array_equal(g0.probe_points(), g.probe_points())
    f_only = GMR1D(tuple(p)[:5])
    assert not f_only.has_logpdf
    np.testing.assert_array_equal(f_only.f_vec(x), g.f_vec(x))
    with pytest.raises(ValueError, match="cond_var"):
        f_only.logpdf_vec(x, x)
    with pytest.raises(ValueError, match="cond_var"):
        f_only.logpdf_scalar(0.1, 0.2)


def test_gmr1d_of_a_fitted_seds():
    X, V = reaching_1d()
    m = SEDS(3, max_iter=60, random_state=0).fit(X, V)
    g = GMR1D(m.gmr_params())
    pts = g.probe_points()
    assert pts.shape == (3 * 3 + 1,)
    np.testing.assert_allclose(g.f_vec(X[:, 0]), m.predict(X)[:, 0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(g.logpdf_vec(X[:, 0], V[:, 0]), m.conditional_logpdf(X, V), rtol=1e-9, atol=1e-9)
