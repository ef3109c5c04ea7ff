"""GMR: vectorised evaluation against a brute-force per-point reference."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.stats import multivariate_normal

from _ds_data import spiral
from carefulness.ds import SEDS, gmr, gmr_conditional_logpdf, gmr_terms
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


def test_shapes_1d():
    from _ds_data import reaching_1d

    X, V = reaching_1d()
    m2 = SEDS(2, max_iter=50, random_state=0).fit(X, V)
    m1 = SEDS(2, max_iter=50, random_state=0).fit(X, V[:, 0])
    assert m2.predict(X).shape == (len(X), 1)
    assert m1.predict(X).shape == (len(X),)  # mirrors y, as scikit-learn regressors do
    assert m1.velocity(X).shape == (len(X), 1)
    np.testing.assert_array_equal(m1.velocity(X), m2.predict(X))
    assert m1.conditional_logpdf(X, V[:, 0]).shape == (len(X),)
    assert m1.joint_logpdf(X, V).shape == (len(X),)
    with pytest.raises(ValueError):
        m2.conditional_logpdf(X, np.hstack([V, V]))


def test_gmr_params_1d():
    from _ds_data import reaching_1d

    X, V = reaching_1d()
    m = SEDS(3, max_iter=60, random_state=0).fit(X, V)
    pri, mx, mv, vx, A, cv = m.gmr_params()
    x = X[:, 0]
    w = pri * np.exp(-0.5 * (x[:, None] - mx) ** 2 / vx) / np.sqrt(2 * np.pi * vx)
    h = w / w.sum(1, keepdims=True)
    np.testing.assert_allclose(np.sum(h * (mv + A * (x[:, None] - mx)), 1), m.predict(X)[:, 0], rtol=1e-7, atol=1e-10)
    dens = np.sum(h * np.exp(-0.5 * (V[:, 0, None] - mv - A * (x[:, None] - mx)) ** 2 / cv) / np.sqrt(2 * np.pi * cv), 1)
    np.testing.assert_allclose(np.log(dens), m.conditional_logpdf(X, V), rtol=1e-7, atol=1e-9)
    with pytest.raises(ValueError):
        SEDS(1, max_iter=5).fit(np.ones((5, 2)) * [1, 2], np.ones((5, 2))).gmr_params()
