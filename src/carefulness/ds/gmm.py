"""Gaussian densities and mixtures, vectorised and numerically stable.

Shapes: ``n`` points, ``K`` components, ``D`` dimensions. All log-densities
are natural logarithms; responsibilities are computed with log-sum-exp so
that far-away points (every component density underflowing) stay finite.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.special import logsumexp

LOG_2PI = float(np.log(2.0 * np.pi))


def cholesky_pd(covariances: ArrayLike) -> NDArray[np.float64]:
    """Lower Cholesky factors of a stack ``(K, D, D)`` of symmetric positive-definite matrices.

    Raises ``numpy.linalg.LinAlgError`` if one is not positive definite.
    """
    c = np.asarray(covariances, dtype=float)
    return np.linalg.cholesky(0.5 * (c + np.swapaxes(c, -1, -2)))


def log_gaussian(residuals: NDArray[np.float64], chol: NDArray[np.float64]) -> NDArray[np.float64]:
    """Log-density of ``N(0, L L^T)`` at per-component residuals.

    Parameters
    ----------
    residuals : (n, K, D) array, ``y - mean_k`` for every point and component.
    chol : (K, D, D) array of lower Cholesky factors ``L_k``.

    Returns
    -------
    (n, K) array of log-densities.
    """
    d = residuals.shape[-1]
    linv = np.linalg.inv(chol)
    z = batched_matvec(linv, residuals)
    logdet = np.sum(np.log(np.diagonal(chol, axis1=-2, axis2=-1)), axis=-1)
    return -0.5 * d * LOG_2PI - logdet[None, :] - 0.5 * np.sum(z * z, axis=-1)


def batched_matvec(M: NDArray[np.float64], r: NDArray[np.float64]) -> NDArray[np.float64]:
    """``M_k r_nk``: M (K, D, D), r (n, K, D) -> (n, K, D); loops over the (small) D."""
    out = M[None, :, :, 0] * r[:, :, None, 0]
    for j in range(1, r.shape[-1]):
        out = out + M[None, :, :, j] * r[:, :, None, j]
    return out


def linear_terms(A: NDArray[np.float64], X: NDArray[np.float64]) -> NDArray[np.float64]:
    """``A_k x_n``: A (K, D_out, D_in), X (n, D_in) -> (n, K, D_out), as a batched matmul."""
    return np.matmul(X, np.swapaxes(A, -1, -2)).transpose(1, 0, 2)


def weighted_log_densities(
    X: ArrayLike, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike
) -> NDArray[np.float64]:
    """``log pi_k + log N(x_n; mu_k, Sigma_k)`` for a full-covariance mixture.

    X (n, D); priors (K,); means (K, D); covariances (K, D, D). Returns (n, K).
    """
    X = np.atleast_2d(np.asarray(X, dtype=float))
    means = np.asarray(means, dtype=float)
    chol = cholesky_pd(covariances)
    with np.errstate(divide="ignore"):
        logpi = np.log(np.asarray(priors, dtype=float))
    return logpi[None, :] + log_gaussian(X[:, None, :] - means[None, :, :], chol)


def responsibilities(weighted_logdens: NDArray[np.float64]) -> NDArray[np.float64]:
    """Normalise ``(n, K)`` weighted log-densities into responsibilities (rows sum to 1)."""
    return np.exp(weighted_logdens - logsumexp(weighted_logdens, axis=1, keepdims=True))


def mixture_logpdf(X: ArrayLike, priors: ArrayLike, means: ArrayLike, covariances: ArrayLike) -> NDArray[np.float64]:
    """Log-density ``log sum_k pi_k N(x; mu_k, Sigma_k)`` at every row of X (n, D) -> (n,)."""
    return logsumexp(weighted_log_densities(X, priors, means, covariances), axis=1)
