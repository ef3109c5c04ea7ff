"""Gaussian mixture regression (GMR) for a generic full-covariance mixture.

The joint mixture is over ``(x, y)`` with ``x`` the first ``d_in`` coordinates
and ``y`` the rest. For every input ``x``

    h_k(x) = pi_k N(x; mu_x,k, Sigma_x,k) / sum_j pi_j N(x; mu_x,j, Sigma_x,j)
    f_k(x) = mu_y,k + A_k (x - mu_x,k),   A_k = Sigma_yx,k Sigma_x,k^-1
    f(x)   = sum_k h_k(x) f_k(x)

and ``p(y | x) = sum_k h_k(x) N(y; f_k(x), Sigma_y,k - A_k Sigma_xy,k)``.
Everything is vectorised over many inputs: (n, d_in) -> (n, d_out).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

from .gmm import cholesky_pd, log_gaussian, responsibilities, weighted_log_densities


def _split(means: ArrayLike, covariances: ArrayLike, d_in: int):
    m = np.asarray(means, dtype=float)
    c = np.asarray(covariances, dtype=float)
    mx, my = m[:, :d_in], m[:, d_in:]
    sxx, sxy = c[:, :d_in, :d_in], c[:, :d_in, d_in:]
    syx, syy = c[:, d_in:, :d_in], c[:, d_in:, d_in:]
    # A_k = Sigma_yx Sigma_xx^-1 = (Sigma_xx^-1 Sigma_xy)^T
    a = np.swapaxes(np.linalg.solve(sxx, sxy), -1, -2)
    return mx, my, sxx, syx, syy, a


def gmr_terms(
    X: ArrayLike, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike, d_in: int | None = None
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-component GMR terms.

    X (n, d_in); priors (K,); means (K, d_in + d_out); covariances (K, D, D).
    ``d_in`` defaults to ``X.shape[1]``.

    Returns ``h`` (n, K), the gating weights (rows sum to 1), and ``f_k``
    (n, K, d_out), each component's linear prediction; ``f = sum_k h f_k``.
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    d_in = X.shape[1] if d_in is None else d_in
    mx, my, sxx, _, _, a = _split(means, covariances, d_in)
    h = responsibilities(weighted_log_densities(X, priors, mx, sxx))
    fk = my[None, :, :] + np.einsum("kij,nkj->nki", a, X[:, None, :] - mx[None, :, :])
    return h, fk


def gmr(
    X: ArrayLike, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike, d_in: int | None = None
) -> NDArray[np.float64]:
    """GMR conditional mean ``E[y | x]`` at every row of X: (n, d_in) -> (n, d_out)."""
    h, fk = gmr_terms(X, priors, means, covariances, d_in)
    return np.einsum("nk,nki->ni", h, fk)


def gmr_conditional_logpdf(
    X: ArrayLike, Y: ArrayLike, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike
) -> NDArray[np.float64]:
    """``log p(y | x)`` under the mixture (a mixture of Gaussian conditionals), (n,)."""
    X = np.atleast_2d(np.asarray(X, dtype=float))
    Y = np.atleast_2d(np.asarray(Y, dtype=float))
    d_in = X.shape[1]
    mx, my, sxx, syx, syy, a = _split(means, covariances, d_in)
    logh = weighted_log_densities(X, priors, mx, sxx)
    logh = logh - logsumexp(logh, axis=1, keepdims=True)
    fk = my[None, :, :] + np.einsum("kij,nkj->nki", a, X[:, None, :] - mx[None, :, :])
    cond = syy - np.einsum("kij,kjl->kil", a, np.swapaxes(syx, -1, -2))
    ll = log_gaussian(Y[:, None, :] - fk, cholesky_pd(cond))
    return logsumexp(logh + ll, axis=1)
