"""Tests of carefulness.ds.gmm: Gaussian densities and mixtures against scipy."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import multivariate_normal

from carefulness.ds.gmm import (
    cholesky_pd,
    linear_terms,
    log_gaussian,
    mixture_logpdf,
    responsibilities,
    weighted_log_densities,
)


def _mixture(rng, K, D):
    M = rng.normal(size=(K, D, D))
    return rng.dirichlet(np.ones(K)), rng.normal(size=(K, D)), M @ np.swapaxes(M, -1, -2) + 0.2 * np.eye(D)


@pytest.mark.parametrize("K,D", [(1, 1), (3, 2), (2, 4)])
def test_densities_match_scipy(K, D):
    rng = np.random.default_rng(K * 10 + D)
    priors, means, covs = _mixture(rng, K, D)
    X = rng.normal(size=(6, D))
    wl = weighted_log_densities(X, priors, means, covs)
    ref = np.stack([np.log(priors[k]) + multivariate_normal(means[k], covs[k]).logpdf(X) for k in range(K)], axis=1)
    np.testing.assert_allclose(wl.reshape(ref.shape), ref, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(mixture_logpdf(X, priors, means, covs), np.log(np.exp(ref).sum(axis=1)), rtol=1e-10)
    lg = log_gaussian(X[:, None, :] - means[None], cholesky_pd(covs))
    np.testing.assert_allclose(lg, ref - np.log(priors), rtol=1e-10, atol=1e-10)


def test_responsibilities_far_away_and_cholesky():
    rng = np.random.default_rng(0)
    priors, means, covs = _mixture(rng, 3, 2)
    h = responsibilities(weighted_log_densities(np.array([[1e4, 1e4]]), priors, means, covs))
    assert np.all(np.isfinite(h)) and h.sum() == pytest.approx(1.0)
    L = cholesky_pd(covs)
    np.testing.assert_allclose(L @ np.swapaxes(L, -1, -2), covs, rtol=1e-12, atol=1e-12)
    with pytest.raises(np.linalg.LinAlgError):
        cholesky_pd(np.array([[[1.0, 2.0], [2.0, 1.0]]]))
    with np.errstate(divide="ignore"):
        wl = weighted_log_densities(np.zeros((1, 2)), [0.0, 1.0, 0.0], means, covs)
    assert wl[0, 0] == -np.inf and np.isfinite(wl[0, 1])


def test_linear_terms():
    A = np.arange(12.0).reshape(2, 2, 3)
    X = np.arange(6.0).reshape(2, 3)
    out = linear_terms(A, X)
    assert out.shape == (2, 2, 2)
    for n in range(2):
        for k in range(2):
            np.testing.assert_array_equal(out[n, k], A[k] @ X[n])
