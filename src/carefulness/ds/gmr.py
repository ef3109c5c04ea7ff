"""Gaussian mixture regression (GMR): the one GMR of the package.

Generic full-covariance mixtures, and the fast 1-D evaluator.

The joint mixture is over ``(x, y)`` with ``x`` the first ``d_in`` coordinates
and ``y`` the rest. For every input ``x``

    h_k(x) = pi_k N(x; mu_x,k, Sigma_x,k) / sum_j pi_j N(x; mu_x,j, Sigma_x,j)
    f_k(x) = mu_y,k + A_k (x - mu_x,k),   A_k = Sigma_yx,k Sigma_x,k^-1
    f(x)   = sum_k h_k(x) f_k(x)

and ``p(y | x) = sum_k h_k(x) N(y; f_k(x), Sigma_y,k - A_k Sigma_xy,k)``.
:func:`gmr_terms`, :func:`gmr` and :func:`gmr_conditional_logpdf` are
vectorised over many inputs: (n, d_in) -> (n, d_out).

:class:`GMR1D` is the fast evaluator of the 1-D case (one state ``x`` [m],
its velocity ``xdot`` [m/s]) that the online classifiers call once per
sample: pure-Python scalar methods and numpy vectorised ones over the arrays
of :class:`GMRParams`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple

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


# --------------------------------------------------------------------------
# The fast 1-D evaluator (one state dimension: x [m], xdot [m/s])
# --------------------------------------------------------------------------


class GMRParams(NamedTuple):
    """Arrays of a 1-D GMR over ``(x, xdot)``, one entry per component ``k``.

    ``f(x) = sum_k h_k(x) (mu_xdot_k + A_k (x - mu_x_k))`` with
    ``h_k(x) ∝ priors_k N(x; mu_x_k, var_x_k)``; and
    ``p(xdot | x) = sum_k h_k(x) N(xdot; mu_xdot_k + A_k (x - mu_x_k), cond_var_k)``.

    Attributes:
        priors: mixing weights, (K,), sum 1.
        mu_x: component means in x [m], (K,).
        mu_xdot: component means in xdot [m/s], (K,).
        var_x: component variances in x [m^2], (K,).
        A: regression slopes ``Sigma_xdot,x / Sigma_x,x`` [1/s], (K,).
        cond_var: ``Sigma_xdot,xdot - Sigma_xdot,x^2 / Sigma_x,x`` [m^2/s^2],
            (K,); optional (a 5-tuple is accepted: then only ``f(x)`` can be
            evaluated, not ``log p(xdot | x)``).
    """

    priors: NDArray[np.float64]
    mu_x: NDArray[np.float64]
    mu_xdot: NDArray[np.float64]
    var_x: NDArray[np.float64]
    A: NDArray[np.float64]
    cond_var: NDArray[np.float64] | None = None


class GMR1D:
    """A 1-D GMR's ``f(x)`` and ``log p(xdot | x)``, fast: scalar (pure Python) and vectorised (numpy).

    Built from :class:`GMRParams` (``SEDS.gmr_params()`` gives them for a 1-D
    model). Components with a prior ``<= 0`` are dropped. Units: ``x`` [m],
    ``xdot`` and ``f(x)`` [m/s], ``log p(xdot | x)`` [log(s/m)].

    The scalar methods (:meth:`f_scalar`, :meth:`logpdf_scalar`: Python
    floats and :mod:`math`, a few microseconds per call, for one sample at a
    time) and the vectorised ones (:meth:`f_vec`, :meth:`logpdf_vec`: any
    array shape) perform the same floating-point operations in the same
    order; they can differ only where ``np.exp``/``np.log`` differ from
    ``math.exp``/``math.log`` (a few ulp with SIMD builds). They agree with
    :func:`gmr` and :func:`gmr_conditional_logpdf` to rounding (not bitwise:
    the operations differ).

    Args:
        params: a :class:`GMRParams`, or a 5- or 6-tuple in its field order.

    Attributes:
        K: number of (kept) components.
        has_logpdf: whether ``cond_var`` was given (``logpdf_*`` available).
    """

    def __init__(self, params: GMRParams | Sequence[ArrayLike]) -> None:
        params = GMRParams(*params)
        pri = np.asarray(params.priors, float).ravel()
        if np.any(pri <= 0):
            keep = pri > 0
        else:
            keep = np.ones_like(pri, bool)
        self._mu_x = np.asarray(params.mu_x, float).ravel()[keep]
        self._mu_xd = np.asarray(params.mu_xdot, float).ravel()[keep]
        var_x = np.asarray(params.var_x, float).ravel()[keep]
        self._A = np.asarray(params.A, float).ravel()[keep]
        pri = pri[keep]
        # log prior + log normaliser of N(x; mu, var) without the 2*pi (it cancels).
        self._logc = np.log(pri) - 0.5 * np.log(var_x)
        self._hinv = 0.5 / var_x
        self.K = int(pri.size)
        # Python-float copies for the scalar path.
        self._l_mu_x = [float(v) for v in self._mu_x]
        self._l_mu_xd = [float(v) for v in self._mu_xd]
        self._l_A = [float(v) for v in self._A]
        self._l_logc = [float(v) for v in self._logc]
        self._l_hinv = [float(v) for v in self._hinv]
        self._l_rng = range(self.K)
        self.has_logpdf = params.cond_var is not None
        if self.has_logpdf:
            cv = np.asarray(params.cond_var, float).ravel()[keep]
            self._glogc = -0.5 * np.log(2.0 * math.pi * cv)
            self._ghinv = 0.5 / cv
            self._l_glogc = [float(v) for v in self._glogc]
            self._l_ghinv = [float(v) for v in self._ghinv]

    def probe_points(self) -> NDArray[np.float64]:
        """Points [m] that exercise every component: each ``mu_x``, ``mu_x -+ 2 sd``, and 0.

        For checking this evaluator against another implementation of the
        same model.
        """
        sd = np.sqrt(0.5 / self._hinv)
        return np.concatenate([self._mu_x, self._mu_x - 2 * sd, self._mu_x + 2 * sd, [0.0]])

    # -- f(x) ----------------------------------------------------------------
    def f_scalar(self, x: float) -> float:
        """``f(x)`` [m/s] at one point ``x`` [m] (a Python float)."""
        mu_x, mu_xd, A, logc, hinv = self._l_mu_x, self._l_mu_xd, self._l_A, self._l_logc, self._l_hinv
        ls = [0.0] * self.K
        m = -math.inf
        for k in self._l_rng:
            d = x - mu_x[k]
            lk = logc[k] - hinv[k] * d * d
            ls[k] = lk
            if lk > m:
                m = lk
        num = 0.0
        den = 0.0
        for k in self._l_rng:
            w = math.exp(ls[k] - m)
            den = den + w
            num = num + w * (mu_xd[k] + A[k] * (x - mu_x[k]))
        return num / den

    def f_vec(self, x: ArrayLike) -> NDArray[np.float64]:
        """``f(x)`` [m/s] at many points ``x`` [m], any shape (same shape out)."""
        x = np.asarray(x, float)
        ls = []
        m = np.full(x.shape, -np.inf)
        for k in range(self.K):
            d = x - self._mu_x[k]
            lk = self._logc[k] - self._hinv[k] * d * d
            ls.append(lk)
            m = np.maximum(m, lk)
        num = np.zeros(x.shape)
        den = np.zeros(x.shape)
        for k in range(self.K):
            w = np.exp(ls[k] - m)
            den = den + w
            num = num + w * (self._mu_xd[k] + self._A[k] * (x - self._mu_x[k]))
        return num / den

    # -- log p(xdot | x) -------------------------------------------------------
    def _need_logpdf(self) -> None:
        """Refuse ``log p(xdot | x)`` without the conditional variances."""
        if not self.has_logpdf:
            raise ValueError("this GMR1D was built without cond_var: log p(xdot | x) is not available")

    def logpdf_scalar(self, x: float, xdot: float) -> float:
        """``log p(xdot | x)`` at one point (``x`` [m], ``xdot`` [m/s], Python floats)."""
        if not self.has_logpdf:
            self._need_logpdf()
        mu_x, mu_xd, A, logc, hinv = self._l_mu_x, self._l_mu_xd, self._l_A, self._l_logc, self._l_hinv
        glogc, ghinv = self._l_glogc, self._l_ghinv
        ls = [0.0] * self.K
        ajs = [0.0] * self.K
        m = -math.inf
        ma = -math.inf
        for k in self._l_rng:
            d = x - mu_x[k]
            lk = logc[k] - hinv[k] * d * d
            r = xdot - (mu_xd[k] + A[k] * d)
            ak = lk + (glogc[k] - ghinv[k] * r * r)
            ls[k] = lk
            ajs[k] = ak
            if lk > m:
                m = lk
            if ak > ma:
                ma = ak
        den = 0.0
        num = 0.0
        for k in self._l_rng:
            den = den + math.exp(ls[k] - m)
            num = num + math.exp(ajs[k] - ma)
        return (ma + math.log(num)) - (m + math.log(den))

    def logpdf_vec(self, x: ArrayLike, xdot: ArrayLike) -> NDArray[np.float64]:
        """``log p(xdot | x)`` at many points, ``x`` [m] and ``xdot`` [m/s] of one (common) shape."""
        self._need_logpdf()
        x = np.asarray(x, float)
        xdot = np.asarray(xdot, float)
        ls, ajs = [], []
        m = np.full(x.shape, -np.inf)
        ma = np.full(x.shape, -np.inf)
        for k in range(self.K):
            d = x - self._mu_x[k]
            lk = self._logc[k] - self._hinv[k] * d * d
            r = xdot - (self._mu_xd[k] + self._A[k] * d)
            ak = lk + (self._glogc[k] - self._ghinv[k] * r * r)
            ls.append(lk)
            ajs.append(ak)
            m = np.maximum(m, lk)
            ma = np.maximum(ma, ak)
        den = np.zeros(x.shape)
        num = np.zeros(x.shape)
        for k in range(self.K):
            den = den + np.exp(ls[k] - m)
            num = num + np.exp(ajs[k] - ma)
        return (ma + np.log(num)) - (m + np.log(den))
