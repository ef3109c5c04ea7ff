"""SEDS: Stable Estimator of Dynamical Systems (Khansari-Zadeh and Billard, T-RO 2011).

A Gaussian mixture over ``(x, xdot)``, ``x`` in R^d, whose GMR conditional mean
``xdot = f(x)`` is globally asymptotically stable at the origin *by
construction*. For every component ``k`` the fitted parameters satisfy

* ``A_k + A_k^T`` negative definite, with ``A_k = Sigma_xdot,x,k Sigma_x,k^-1``;
* ``mu_xdot,k = A_k mu_x,k`` (so the component's GMR term is ``A_k x``);
* ``Sigma_k`` (the joint ``2d x 2d`` covariance) positive definite;

hence ``f(x) = sum_k h_k(x) A_k x`` and ``V(x) = |x|^2`` has
``dV/dt = 2 sum_k h_k(x) x^T A_k x < 0`` for every ``x != 0``.

Parameterisation (unconstrained vector for L-BFGS), per component:

* prior logit ``w_k`` (priors = softmax(w));
* ``mu_x,k`` (d);
* ``Sigma_x,k = L L^T``, ``L`` lower triangular with diagonal ``exp(l) + sqrt(reg)``;
* ``A_k = -(B B^T + eps I) + (S - S^T)``, ``B`` lower triangular, ``S`` strictly
  lower triangular (any matrix with symmetric part ``<= -eps I`` is reachable);
* ``Sigma_xdot,x,k = A_k Sigma_x,k`` and ``Sigma_xdot,k = A_k Sigma_x,k A_k^T + R R^T``
  where ``R R^T`` (``R`` lower triangular, diagonal ``exp(r) + sqrt(reg)``) is the
  conditional covariance of ``xdot`` given ``x``;
* ``mu_xdot,k = A_k mu_x,k``.

Objectives (both with analytic gradients):

* ``"likelihood"``: minus the mean log-likelihood of the joint samples;
* ``"mse"``: the mean squared error of the GMR velocity ``f(x_n) - xdot_n``
  (averaged over samples and dimensions). ``R`` does not enter it; after the
  fit each ``R R^T`` is set in closed form to the gating-weighted covariance of
  the residuals ``xdot - A_k x`` (plus ``reg``), so that ``conditional_logpdf``
  is meaningful.

The fit runs in internally rescaled coordinates ``x / s_x``, ``xdot / s_v``
with *scalar* ``s_x``, ``s_v`` (the RMS of the data). A scalar rescaling maps
``A_k`` to ``(s_v / s_x) A_k``, a positive multiple, so the constraints hold
unchanged in the original coordinates (a per-dimension scaling would not keep
``A_k + A_k^T`` negative definite).

Units: ``X`` in the state's unit (m for the paper, mm for LASA), ``Xdot`` in
that unit per second; ``A_k`` in 1/s.
"""

from __future__ import annotations

import functools
import time
import warnings
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.optimize import minimize
from scipy.special import logsumexp
from sklearn.base import BaseEstimator, RegressorMixin
from threadpoolctl import threadpool_limits
from sklearn.exceptions import ConvergenceWarning
from sklearn.mixture import GaussianMixture
from sklearn.utils import check_random_state
from sklearn.utils.validation import check_array, check_is_fitted, validate_data

from .gmm import LOG_2PI, batched_matvec, cholesky_pd, linear_terms, log_gaussian
from .gmr import GMRParams

OBJECTIVES = ("likelihood", "mse")


# --------------------------------------------------------------------------- #
# Parameter vector <-> constrained matrices
# --------------------------------------------------------------------------- #


@dataclass(frozen=True)
class _Layout:
    """Where each parameter block sits in the flat vector."""

    K: int
    d: int
    with_r: bool

    @property
    def nt(self) -> int:
        return self.d * (self.d + 1) // 2

    @property
    def ns(self) -> int:
        return self.d * (self.d - 1) // 2

    def sizes(self) -> list[tuple[str, int]]:
        K, d = self.K, self.d
        out = [("w", K), ("mu", K * d), ("lx", K * self.nt), ("b", K * self.nt), ("s", K * self.ns)]
        if self.with_r:
            out.append(("r", K * self.nt))
        return out

    @property
    def size(self) -> int:
        return sum(n for _, n in self.sizes())

    def split(self, theta: NDArray[np.float64]) -> dict[str, NDArray[np.float64]]:
        out, i = {}, 0
        for name, n in self.sizes():
            out[name] = theta[i : i + n]
            i += n
        return out


@functools.lru_cache(maxsize=None)
def _tril(d: int) -> tuple[tuple[NDArray[np.intp], NDArray[np.intp]], NDArray[np.bool_]]:
    ti = np.tril_indices(d)
    return ti, ti[0] == ti[1]


@functools.lru_cache(maxsize=None)
def _stril(d: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    return np.tril_indices(d, -1)


def _lse(a: NDArray[np.float64], axis: int = 1) -> NDArray[np.float64]:
    """Log-sum-exp along ``axis`` (keeps the dimension); finite inputs assumed."""
    m = np.max(a, axis=axis, keepdims=True)
    return m + np.log(np.sum(np.exp(a - m), axis=axis, keepdims=True))


def _chol_from_raw(raw: NDArray[np.float64], K: int, d: int, floor: float) -> NDArray[np.float64]:
    """(K, nt) raw entries -> (K, d, d) lower-triangular factors with diagonal exp(.) + floor."""
    ti, dg = _tril(d)
    vals = raw.reshape(K, -1).copy()
    vals[:, dg] = np.exp(vals[:, dg]) + floor
    L = np.zeros((K, d, d))
    L[:, ti[0], ti[1]] = vals
    return L


def _raw_from_chol(L: NDArray[np.float64], floor: float) -> NDArray[np.float64]:
    K, d, _ = L.shape
    ti, dg = _tril(d)
    vals = L[:, ti[0], ti[1]].copy()
    vals[:, dg] = np.log(np.maximum(vals[:, dg] - floor, 1e-3 * max(floor, 1e-12)))
    return vals.ravel()


def _unpack(theta: NDArray[np.float64], lay: _Layout, reg: float, eps: float) -> dict[str, NDArray[np.float64]]:
    K, d = lay.K, lay.d
    p = lay.split(theta)
    floor = float(np.sqrt(reg))
    ti, _ = _tril(d)
    si = _stril(d)
    B = np.zeros((K, d, d))
    B[:, ti[0], ti[1]] = p["b"].reshape(K, -1)
    S = np.zeros((K, d, d))
    if lay.ns:
        S[:, si[0], si[1]] = p["s"].reshape(K, -1)
    A = -(B @ np.swapaxes(B, -1, -2) + eps * np.eye(d)) + (S - np.swapaxes(S, -1, -2))
    out = {
        "w": p["w"],
        "mu": p["mu"].reshape(K, d),
        "Lx": _chol_from_raw(p["lx"], K, d, floor),
        "B": B,
        "A": A,
    }
    if lay.with_r:
        out["R"] = _chol_from_raw(p["r"], K, d, floor)
    return out


def _pack(w, mu, Lx, B, S, R, reg: float) -> NDArray[np.float64]:
    d = mu.shape[1]
    ti, _ = _tril(d)
    si = _stril(d)
    floor = float(np.sqrt(reg))
    parts = [w, mu.ravel(), _raw_from_chol(Lx, floor), B[:, ti[0], ti[1]].ravel(), S[:, si[0], si[1]].ravel()]
    if R is not None:
        parts.append(_raw_from_chol(R, floor))
    return np.concatenate(parts)


def _outer_sum(a: NDArray[np.float64], b: NDArray[np.float64]) -> NDArray[np.float64]:
    """``sum_n a_nki b_nkj`` -> (K, d, d), as a batched matmul."""
    return np.matmul(a.transpose(1, 2, 0), b.transpose(1, 0, 2))


def _gauss(resid: NDArray[np.float64], L: NDArray[np.float64]):
    """log N(resid; 0, L L^T) (n, K), z = L^-1 resid, u = (L L^T)^-1 resid."""
    d = resid.shape[-1]
    linv = np.linalg.inv(L)
    z = batched_matvec(linv, resid)
    u = batched_matvec(np.swapaxes(linv, -1, -2), z)
    logdet = np.log(np.diagonal(L, axis1=-2, axis2=-1)).sum(-1)
    ll = -0.5 * d * LOG_2PI - logdet[None, :] - 0.5 * np.sum(z * z, axis=-1)
    return ll, z, u


def _chol_grad(W: NDArray[np.float64], u, z, L: NDArray[np.float64], floor: float) -> NDArray[np.float64]:
    """Gradient wrt the raw Cholesky entries of sum_nk W_nk log N(.; L) given u, z.

    d/dL [-log det L - |L^-1 e|^2 / 2] = tril(u z^T) - diag(1 / L_ii); the
    diagonal is then chained through L_ii = exp(raw) + floor.
    """
    K, d, _ = L.shape
    ti, dg = _tril(d)
    G = _outer_sum(W[:, :, None] * u, z)
    diagL = np.diagonal(L, axis1=-2, axis2=-1)
    G[:, np.arange(d), np.arange(d)] -= W.sum(0)[:, None] / diagL
    g = G[:, ti[0], ti[1]]
    g[:, dg] *= diagL - floor
    return g.ravel()


def _objective(
    theta: NDArray[np.float64],
    lay: _Layout,
    X: NDArray[np.float64],
    V: NDArray[np.float64],
    objective: str,
    reg: float,
    eps: float,
) -> tuple[float, NDArray[np.float64]]:
    """Objective value and its analytic gradient wrt ``theta`` (scaled coordinates)."""
    K, d = lay.K, lay.d
    N = X.shape[0]
    floor = float(np.sqrt(reg))
    p = _unpack(theta, lay, reg, eps)
    w, mu, Lx, A, B = p["w"], p["mu"], p["Lx"], p["A"], p["B"]
    logpi = w - _lse(w, axis=0)
    pi = np.exp(logpi)
    lx, zx, ux = _gauss(X[:, None, :] - mu[None], Lx)
    a = logpi[None, :] + lx  # (N, K) gating log-weights
    g = linear_terms(A, X)  # (N, K, d) component velocities A_k x
    grads: dict[str, NDArray[np.float64]] = {}
    if objective == "likelihood":
        R = p["R"]
        lv, zv, uv = _gauss(V[:, None, :] - g, R)
        lj = a + lv
        lse = _lse(lj)
        J = -float(lse.mean())
        W = -np.exp(lj - lse) / N  # dJ/d(log-joint_nk)
        GA = np.matmul((W[:, :, None] * uv).transpose(1, 2, 0), X)
        grads["r"] = _chol_grad(W, uv, zv, R, floor)
    else:
        h = np.exp(a - _lse(a))
        f = np.sum(h[:, :, None] * g, axis=1)
        e = f - V
        J = float(np.mean(e * e))
        df = (2.0 / (N * d)) * e
        GA = np.matmul((h[:, :, None] * df[:, None, :]).transpose(1, 2, 0), X)
        c = np.sum(df[:, None, :] * g, axis=-1)
        W = h * (c - np.sum(h * c, axis=1, keepdims=True))  # dJ/da_nk
    grads["w"] = W.sum(0) - pi * W.sum()
    grads["mu"] = np.sum(W[:, :, None] * ux, axis=0).ravel()
    grads["lx"] = _chol_grad(W, ux, zx, Lx, floor)
    ti, _ = _tril(d)
    si = _stril(d)
    GAs = GA + np.swapaxes(GA, -1, -2)
    grads["b"] = (-(GAs @ B))[:, ti[0], ti[1]].ravel()
    grads["s"] = (GA - np.swapaxes(GA, -1, -2))[:, si[0], si[1]].ravel()
    return J, np.concatenate([grads[name] for name, _ in lay.sizes()])


# --------------------------------------------------------------------------- #
# Initialisation
# --------------------------------------------------------------------------- #


def _project_A(A: NDArray[np.float64], eps: float, margin: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Split A into (B, S) with A_proj = -(B B^T + eps I) + (S - S^T).

    The symmetric part's eigenvalues are clipped to at most ``-margin`` (margin > eps),
    the antisymmetric part is kept.
    """
    d = A.shape[0]
    sym = 0.5 * (A + A.T)
    anti = 0.5 * (A - A.T)
    lam, U = np.linalg.eigh(sym)
    lam = np.minimum(lam, -margin)
    P = -(U * lam) @ U.T - eps * np.eye(d)  # = B B^T, positive definite
    B = np.linalg.cholesky(0.5 * (P + P.T))
    S = np.tril(anti, -1)
    return B, S


def _residual_cov(X, V, A, h, reg):
    """Weighted covariance of xdot - A_k x under weights h (N, K), + reg I. -> (K, d, d)."""
    d = X.shape[1]
    res = V[:, None, :] - linear_terms(A, X)
    wsum = h.sum(0) + 1e-12
    Q = _outer_sum(h[:, :, None] * res, res) / wsum[:, None, None]
    return Q + reg * np.eye(d)


# --------------------------------------------------------------------------- #
# Estimator
# --------------------------------------------------------------------------- #


class SEDS(RegressorMixin, BaseEstimator):
    """Stable dynamical system ``xdot = f(x)`` learned as a constrained Gaussian mixture.

    Parameters
    ----------
    n_components : int, default 3
        Number of Gaussian components K.
    objective : {"likelihood", "mse"}, default "likelihood"
        SEDS objective: joint log-likelihood or MSE of the GMR velocity.
    max_iter : int, default 1000
        Maximum L-BFGS iterations.
    tol : float, default 1e-7
        L-BFGS stopping tolerance (``ftol`` and ``gtol``), on the objective in
        rescaled units.
    reg : float, default 1e-4
        Covariance floor, relative to the squared RMS of the data (the Cholesky
        diagonals are ``>= sqrt(reg)`` in rescaled units); also the
        ``reg_covar`` of the GaussianMixture initialisation.
    eps : float, default 1e-3
        Stability margin: the symmetric part of every ``A_k`` is ``<= -eps I``
        in rescaled units (``-eps s_v / s_x`` in 1/s).
    init : {"gmm", "likelihood"}, default "gmm"
        Starting point: the GaussianMixture (EM) fit projected onto the
        constraints; or, for ``objective="mse"`` only, the likelihood SEDS
        solution from that start (a two-stage fit; ignored for "likelihood").
    n_init : int, default 1
        Number of starts (GaussianMixture initialisations with different seeds
        drawn from ``random_state``, each followed by the full optimisation);
        the fit with the lowest final training objective is kept. The first
        start is the one ``n_init=1`` uses.
    random_state : int, RandomState or None
        Seed of the GaussianMixture (k-means) initialisation.

    Attributes (after ``fit``)
    --------------------------
    priors_ : (K,)
    means_ : (K, 2d) joint means ``[mu_x, mu_xdot]``.
    covariances_ : (K, 2d, 2d) joint covariances.
    A_ : (K, d, d) ``Sigma_xdot,x Sigma_x^-1`` [1/s].
    conditional_covariances_ : (K, d, d) ``Sigma_xdot - Sigma_xdot,x Sigma_x^-1 Sigma_x,xdot``
        (the covariance of xdot given x in each component) [unit^2/s^2].
    n_features_in_ : int, d.
    n_iter_ : int, L-BFGS iterations.
    converged_ : bool, whether L-BFGS reported convergence.
    loglik_ : float, mean joint log-likelihood per training sample (original units).
    mse_ : float, mean squared velocity error per sample and dimension [unit^2/s^2].
    bic_ : float, Bayesian information criterion on the training data.
    n_samples_ : int, number of training samples.
    y_1d_ : bool, whether ``fit`` was given a 1-D y (then ``predict`` returns (n,)).
    fit_time_ : float, wall-clock seconds of ``fit`` (never written to model files).

    A fitted model can be rebuilt from its parameters and fitted attributes
    (what a model file stores) with :meth:`from_fitted_attributes`.
    """

    #: Fitted attributes :meth:`from_fitted_attributes` requires (model files store them).
    REQUIRED_FITTED = ("priors_", "means_", "covariances_", "A_", "conditional_covariances_", "n_features_in_")
    #: Further fitted attributes it accepts.
    OPTIONAL_FITTED = ("y_1d_", "n_samples_", "n_iter_", "converged_", "loglik_", "mse_", "bic_")

    def __init__(
        self,
        n_components: int = 3,
        objective: str = "likelihood",
        max_iter: int = 1000,
        tol: float = 1e-7,
        reg: float = 1e-4,
        eps: float = 1e-3,
        init: str = "gmm",
        n_init: int = 1,
        random_state: int | np.random.RandomState | None = None,
    ) -> None:
        self.n_components = n_components
        self.objective = objective
        self.max_iter = max_iter
        self.tol = tol
        self.reg = reg
        self.eps = eps
        self.init = init
        self.n_init = n_init
        self.random_state = random_state

    # -- scikit-learn plumbing ------------------------------------------------

    def __sklearn_tags__(self):
        tags = super().__sklearn_tags__()
        tags.target_tags.multi_output = True  # Xdot has d columns
        tags.target_tags.single_output = True  # 1-D y allowed when d = 1
        tags.regressor_tags.poor_score = True  # constrained through the origin
        return tags

    def _check_params(self) -> None:
        if self.objective not in OBJECTIVES:
            raise ValueError(f"objective must be one of {OBJECTIVES}, got {self.objective!r}")
        if self.init not in ("gmm", "likelihood"):
            raise ValueError(f"init must be 'gmm' or 'likelihood', got {self.init!r}")
        if not (isinstance(self.n_components, (int, np.integer)) and self.n_components >= 1):
            raise ValueError(f"n_components must be an int >= 1, got {self.n_components!r}")
        if not (isinstance(self.max_iter, (int, np.integer)) and self.max_iter >= 1):
            raise ValueError(f"max_iter must be an int >= 1, got {self.max_iter!r}")
        if not (isinstance(self.n_init, (int, np.integer)) and self.n_init >= 1):
            raise ValueError(f"n_init must be an int >= 1, got {self.n_init!r}")
        for name in ("tol", "reg", "eps"):
            v = getattr(self, name)
            if not (isinstance(v, (float, int, np.floating)) and v > 0):
                raise ValueError(f"{name} must be a positive number, got {v!r}")

    # -- fitting ----------------------------------------------------------------

    def fit(self, X: ArrayLike, y: ArrayLike) -> "SEDS":
        """Fit to states X (n, d) and velocities y = Xdot (n, d), or (n,) when d = 1.

        The target (attractor) is the origin: translate the data beforehand.
        Runs single-threaded (BLAS/OpenMP pools limited to 1: the problems are
        small, and oversubscribed threads are much slower). Returns self.
        """
        with threadpool_limits(limits=1):
            return self._fit(X, y)

    def _fit(self, X: ArrayLike, y: ArrayLike) -> "SEDS":
        self._check_params()
        X, y = validate_data(self, X, y, multi_output=True, y_numeric=True, dtype=np.float64)
        y = np.asarray(y, dtype=np.float64)
        self.y_1d_ = y.ndim == 1
        V = y.reshape(-1, 1) if y.ndim == 1 else y
        n, d = X.shape
        K = int(self.n_components)
        if n < max(2, K):
            raise ValueError(f"n_samples = {n} should be >= max(2, n_components = {K})")
        if V.shape[1] != d:
            raise ValueError(
                f"SEDS needs Xdot with as many columns as X (a velocity per state dimension); "
                f"got X with {d} and Xdot with {V.shape[1]}"
            )
        t0 = time.perf_counter()

        sx = float(np.sqrt(np.mean(X * X))) or 1.0
        sv = float(np.sqrt(np.mean(V * V))) or 1.0
        Xs, Vs = X / sx, V / sv
        reg, eps = float(self.reg), float(self.eps)

        # n_init starts (GaussianMixture seeds drawn from random_state); keep the
        # lowest final training objective
        rs = check_random_state(self.random_state)
        seeds = [int(rs.randint(np.iinfo(np.int32).max)) for _ in range(int(self.n_init))]
        best = None
        n_iter = 0
        for seed in seeds:
            J, th, lay, nit, ok = self._fit_one(Xs, Vs, K, seed, reg, eps)
            n_iter += nit
            if best is None or J < best[0]:
                best = (J, th, lay, ok)
        _, theta, lay, success = best
        with_r = lay.with_r
        p = _unpack(theta, lay, reg, eps)
        logpi = p["w"] - logsumexp(p["w"])
        priors = np.exp(logpi)
        Lx, A = p["Lx"], p["A"]
        Sx = Lx @ np.swapaxes(Lx, -1, -2)
        if with_r:
            Q = p["R"] @ np.swapaxes(p["R"], -1, -2)
        else:
            lx, _, _ = _gauss(Xs[:, None, :] - p["mu"][None], Lx)
            a = logpi[None] + lx
            h = np.exp(a - logsumexp(a, axis=1, keepdims=True))
            Q = _residual_cov(Xs, Vs, A, h, reg)

        # back to original units (scalar rescaling keeps every constraint)
        A_o = (sv / sx) * A
        mu_o = sx * p["mu"]
        Sx_o = (sx * sx) * Sx
        Q_o = (sv * sv) * Q
        self._set_params_from(priors, mu_o, Sx_o, A_o, Q_o)
        self.n_samples_ = int(n)
        self.n_iter_ = int(n_iter)
        self.converged_ = bool(success)
        self.loglik_ = float(np.mean(self.joint_logpdf(X, V)))
        self.mse_ = float(np.mean((self._velocity(X) - V) ** 2))
        self.bic_ = float(-2.0 * self.loglik_ * n + self.n_parameters() * np.log(n))
        self.fit_time_ = time.perf_counter() - t0
        return self

    def _fit_one(self, Xs, Vs, K: int, seed: int, reg: float, eps: float):
        """One start: EM on the joint data, projection onto the constraints, L-BFGS.

        Returns ``(objective value, theta, layout, L-BFGS iterations, converged)``.
        """
        d = Xs.shape[1]
        Z = np.hstack([Xs, Vs])
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", ConvergenceWarning)
            gm = GaussianMixture(K, covariance_type="full", reg_covar=reg, random_state=seed, max_iter=100).fit(Z)
        resp = gm.predict_proba(Z)
        Bs, Ss, As = [], [], []
        margin = max(0.05, 2.0 * eps)
        for k in range(K):
            c = gm.covariances_[k]
            Ak = np.linalg.solve(c[:d, :d], c[:d, d:]).T
            Bk, Sk = _project_A(Ak, eps, margin)
            Bs.append(Bk)
            Ss.append(Sk)
            As.append(-(Bk @ Bk.T + eps * np.eye(d)) + (Sk - Sk.T))
        B0, S0, A0 = np.array(Bs), np.array(Ss), np.array(As)
        mu0 = gm.means_[:, :d].copy()
        Lx0 = cholesky_pd(gm.covariances_[:, :d, :d] + reg * np.eye(d))
        Q0 = _residual_cov(Xs, Vs, A0, resp, reg)
        w0 = np.log(np.maximum(gm.weights_, 1e-12))
        with_r = self.objective == "likelihood"
        opts = {"maxiter": int(self.max_iter), "ftol": float(self.tol), "gtol": float(self.tol)}
        n_iter = 0
        two_stage = self.objective == "mse" and self.init == "likelihood"
        if two_stage:
            # two stages: the likelihood solution is the starting point of the MSE fit
            lay_l = _Layout(K, d, True)
            th_l = _pack(w0, mu0, Lx0, B0, S0, cholesky_pd(Q0), reg)
            r_l = minimize(_objective, th_l, args=(lay_l, Xs, Vs, "likelihood", reg, eps), jac=True,
                           method="L-BFGS-B", options=opts)  # fmt: skip
            if np.all(np.isfinite(r_l.x)):
                th_l = r_l.x
            n_iter += int(r_l.nit)
            theta0 = th_l[: _Layout(K, d, False).size]
        else:
            theta0 = _pack(w0, mu0, Lx0, B0, S0, cholesky_pd(Q0) if with_r else None, reg)
        lay = _Layout(K, d, with_r)
        res = minimize(
            _objective,
            theta0,
            args=(lay, Xs, Vs, self.objective, reg, eps),
            jac=True,
            method="L-BFGS-B",
            options=opts,
        )
        if np.all(np.isfinite(res.x)) and np.isfinite(res.fun):
            return float(res.fun), res.x, lay, n_iter + int(res.nit), bool(res.success)
        J0 = _objective(theta0, lay, Xs, Vs, self.objective, reg, eps)[0]
        return float(J0) if np.isfinite(J0) else np.inf, theta0, lay, n_iter + int(res.nit), False

    def _set_params_from(self, priors, mu_x, Sx, A, Q) -> None:
        """Assemble the joint mixture attributes from the constrained blocks (original units)."""
        K, d = mu_x.shape
        mu_v = np.einsum("kij,kj->ki", A, mu_x)
        Svx = A @ Sx
        Svv = Svx @ np.swapaxes(A, -1, -2) + Q
        cov = np.zeros((K, 2 * d, 2 * d))
        cov[:, :d, :d] = Sx
        cov[:, d:, :d] = Svx
        cov[:, :d, d:] = np.swapaxes(Svx, -1, -2)
        cov[:, d:, d:] = 0.5 * (Svv + np.swapaxes(Svv, -1, -2))
        self.priors_ = priors / priors.sum()
        self.means_ = np.hstack([mu_x, mu_v])
        self.covariances_ = cov
        self.A_ = A
        self.conditional_covariances_ = 0.5 * (Q + np.swapaxes(Q, -1, -2))
        self._derive()

    @classmethod
    def from_fitted_attributes(cls, params: Mapping[str, Any], attributes: Mapping[str, Any]) -> "SEDS":
        """A fitted SEDS rebuilt from constructor ``params`` and fitted ``attributes``.

        ``attributes`` maps names of :data:`REQUIRED_FITTED` (all needed) and
        :data:`OPTIONAL_FITTED` to values (arrays as nested lists or arrays;
        they are stored as float64). The result predicts bit-for-bit like the
        model the attributes came from. Raises ``TypeError`` for an unknown
        parameter, ``ValueError`` for missing, unknown or inconsistent
        attributes (and ``numpy.linalg.LinAlgError`` for a covariance that is
        not positive definite).
        """
        model = cls(**params)
        missing = [k for k in cls.REQUIRED_FITTED if k not in attributes]
        unknown = sorted(set(attributes) - set(cls.REQUIRED_FITTED) - set(cls.OPTIONAL_FITTED))
        if missing or unknown:
            raise ValueError(f"fitted attributes: missing {missing}, unknown {unknown}")
        try:
            arr = {k: np.asarray(attributes[k], dtype=np.float64) for k in cls.REQUIRED_FITTED[:5]}
            d = int(attributes["n_features_in_"])
        except (TypeError, ValueError) as exc:
            raise ValueError(f"fitted attributes are not arrays of numbers ({exc})") from None
        if d < 1:
            raise ValueError(f"n_features_in_ = {d}, expected >= 1")
        if arr["priors_"].ndim != 1 or arr["priors_"].size < 1:
            raise ValueError(f"priors_ has shape {arr['priors_'].shape}, expected (K,) with K >= 1")
        K = arr["priors_"].shape[0]
        shapes = {"means_": (K, 2 * d), "covariances_": (K, 2 * d, 2 * d),
                  "A_": (K, d, d), "conditional_covariances_": (K, d, d)}  # fmt: skip
        for k, shape in shapes.items():
            if arr[k].shape != shape:
                raise ValueError(f"{k} has shape {arr[k].shape}, expected {shape} (K = {K}, d = {d})")
        for k in cls.REQUIRED_FITTED[:5]:
            if not np.all(np.isfinite(arr[k])):
                raise ValueError(f"{k} holds non-finite values")
        model.priors_ = arr["priors_"]
        model.means_ = arr["means_"]
        model.covariances_ = arr["covariances_"]
        model.A_ = arr["A_"]
        model.conditional_covariances_ = arr["conditional_covariances_"]
        model.n_features_in_ = d
        model.y_1d_ = bool(attributes.get("y_1d_", False))
        kinds = {"n_samples_": int, "n_iter_": int, "converged_": bool, "loglik_": float, "mse_": float, "bic_": float}
        for k, kind in kinds.items():
            if attributes.get(k) is not None:
                setattr(model, k, kind(attributes[k]))
        model._derive()
        return model

    def _derive(self) -> None:
        """Cache the quantities prediction needs, computed only from the public attributes.

        Both ``fit`` and :meth:`from_fitted_attributes` call this, so a
        reloaded model predicts bit-for-bit like the original.
        """
        d = self.A_.shape[1]
        self._d = d
        self._mu_x = np.ascontiguousarray(self.means_[:, :d])
        self._chol_x = cholesky_pd(self.covariances_[:, :d, :d])
        self._linv_x = np.linalg.inv(self._chol_x)
        with np.errstate(divide="ignore"):
            self._logpi = np.log(self.priors_)
        logdet = np.sum(np.log(np.diagonal(self._chol_x, axis1=-2, axis2=-1)), axis=-1)
        self._gate_const = self._logpi - 0.5 * d * LOG_2PI - logdet
        # the conditional covariance is kept as its own attribute: recomputing the
        # Schur complement from covariances_ would cancel catastrophically when
        # A Sigma_x A^T dominates Sigma_xdot
        self._chol_q = cholesky_pd(self.conditional_covariances_)

    def n_parameters(self) -> int:
        """Free parameters: prior, mu_x, Sigma_x, A (d^2), conditional covariance, per component, minus 1."""
        check_is_fitted(self)
        d, K = self.A_.shape[1], self.A_.shape[0]
        return K * (1 + d + d * (d + 1) // 2 + d * d + d * (d + 1) // 2) - 1

    # -- prediction ---------------------------------------------------------------

    def _check_X(self, X: ArrayLike) -> NDArray[np.float64]:
        check_is_fitted(self)
        return validate_data(self, X, reset=False, dtype=np.float64)

    def _log_gating(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """log h_k(x) (n, K), normalised with log-sum-exp."""
        z = batched_matvec(self._linv_x, X[:, None, :] - self._mu_x[None])
        a = self._gate_const[None, :] - 0.5 * np.sum(z * z, axis=-1)
        return a - _lse(a)

    def _velocity(self, X: NDArray[np.float64]) -> NDArray[np.float64]:
        """f(x) = sum_k h_k(x) A_k x for validated X (n, d) -> (n, d); no input checks."""
        h = np.exp(self._log_gating(X))
        return np.sum(h[:, :, None] * linear_terms(self.A_, X), axis=1)

    def velocity(self, X: ArrayLike) -> NDArray[np.float64]:
        """GMR velocity f(x) at states X (n, d) -> (n, d), always 2-D [unit/s]."""
        return self._velocity(self._check_X(X))

    def velocity_function(self) -> Callable[[NDArray[np.float64]], NDArray[np.float64]]:
        """``f`` as a fast callable (m, d) -> (m, d) [unit/s], for integrators.

        Checks once that the model is fitted; the callable then skips every
        input check, so give it float64 arrays of shape (m, d). Same numbers
        as :meth:`velocity`.
        """
        check_is_fitted(self)
        self.velocity(np.zeros((1, self.n_features_in_)))
        return self._velocity

    def predict(self, X: ArrayLike) -> NDArray[np.float64]:
        """GMR velocity f(x) at states X (n, d) -> (n, d) [unit/s].

        If the model was fitted with a 1-D y (d = 1), returns (n,) like other
        scikit-learn regressors; ``velocity`` is always (n, d).
        """
        f = self.velocity(X)
        return f[:, 0] if getattr(self, "y_1d_", False) else f

    def gmr_terms(self, X: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Gating weights h (n, K) and component velocities f_k = A_k x (n, K, d); f = sum_k h f_k."""
        X = self._check_X(X)
        h = np.exp(self._log_gating(X))
        return h, linear_terms(self.A_, X)

    def _check_Xdot(self, X, Xdot):
        X = self._check_X(X)
        V = np.asarray(Xdot, dtype=np.float64)
        V = V.reshape(-1, 1) if V.ndim == 1 else V
        if V.shape != X.shape:
            raise ValueError(f"Xdot must have the shape of X {X.shape}, got {np.shape(Xdot)}")
        return X, V

    def conditional_logpdf(self, X: ArrayLike, Xdot: ArrayLike) -> NDArray[np.float64]:
        """log p(xdot | x) (n,): mixture, weights h_k(x), of N(A_k x, Sigma_xdot - Sigma_xdot,x Sigma_x^-1 Sigma_x,xdot)."""
        X, V = self._check_Xdot(X, Xdot)
        g = linear_terms(self.A_, X)
        return logsumexp(self._log_gating(X) + log_gaussian(V[:, None, :] - g, self._chol_q), axis=1)

    def joint_logpdf(self, X: ArrayLike, Xdot: ArrayLike) -> NDArray[np.float64]:
        """log p(x, xdot) (n,) under the joint mixture."""
        X, V = self._check_Xdot(X, Xdot)
        a = self._logpi[None, :] + log_gaussian(X[:, None, :] - self._mu_x[None], self._chol_x)
        g = linear_terms(self.A_, X)
        return logsumexp(a + log_gaussian(V[:, None, :] - g, self._chol_q), axis=1)

    def gmr_params(self) -> GMRParams:
        """1-D only: ``(priors, mu_x, mu_xdot, var_x, A, cond_var)``, each (K,), copies.

        The arrays of the 1-D GMR (:class:`carefulness.ds.gmr.GMRParams`, a
        named tuple; ``carefulness.ds.gmr.GMR1D(model.gmr_params())`` is the
        fast evaluator): ``f(x) = sum_k h_k(x) (mu_xdot_k + A_k (x - mu_x_k))``,
        ``h_k`` from ``priors`` and ``N(x; mu_x, var_x)``; ``cond_var`` the
        variance of xdot given x [unit^2/s^2].
        """
        check_is_fitted(self)
        if self.A_.shape[1] != 1:
            raise ValueError(f"gmr_params() is for 1-D models; this one has d = {self.A_.shape[1]}")
        return GMRParams(
            self.priors_.copy(),
            self.means_[:, 0].copy(),
            self.means_[:, 1].copy(),
            self.covariances_[:, 0, 0].copy(),
            self.A_[:, 0, 0].copy(),
            self.conditional_covariances_[:, 0, 0].copy(),
        )

    def constraint_report(self) -> dict[str, float]:
        """Worst-case constraint values (all must be < 0 / ~0 / > 0 respectively).

        ``max_eig_sym_A``: largest eigenvalue of any A_k + A_k^T (< 0);
        ``max_mu_residual``: max |mu_xdot - A mu_x| (~0);
        ``min_eig_cov``: smallest eigenvalue of any joint covariance (> 0).
        """
        check_is_fitted(self)
        d = self._d
        symA = self.A_ + np.swapaxes(self.A_, -1, -2)
        resid = self.means_[:, d:] - np.einsum("kij,kj->ki", self.A_, self.means_[:, :d])
        return {
            "max_eig_sym_A": float(np.max(np.linalg.eigvalsh(symA))),
            "max_mu_residual": float(np.max(np.abs(resid))),
            "min_eig_cov": float(np.min(np.linalg.eigvalsh(self.covariances_))),
        }


def select_n_components_bic(
    X: ArrayLike,
    Xdot: ArrayLike,
    k_range: Iterable[int] = range(1, 9),
    *,
    criterion_model: str = "seds",
    **kw: Any,
) -> tuple[int, list[dict[str, float]]]:
    """Pick the number of components K by the Bayesian information criterion.

    ``criterion_model="seds"`` fits a SEDS(n_components=K, **kw) for each K and
    uses its BIC; ``"gmm"`` uses the BIC of an unconstrained full-covariance
    GaussianMixture on the jointly rescaled ``(x, xdot)`` (much cheaper; what
    the SEDS toolbox's initial EM would use). Returns ``(best_k, table)`` with
    one row ``{"k", "bic", ...}`` per K (ties: the smaller K).
    """
    X = check_array(X, dtype=np.float64)
    V = np.asarray(Xdot, dtype=np.float64).reshape(len(X), -1)
    table: list[dict[str, float]] = []
    for k in k_range:
        k = int(k)
        if k > len(X):
            continue
        if criterion_model == "seds":
            m = SEDS(n_components=k, **kw).fit(X, V)
            table.append({"k": k, "bic": m.bic_, "loglik": m.loglik_, "mse": m.mse_, "n_iter": m.n_iter_})
        elif criterion_model == "gmm":
            sx = float(np.sqrt(np.mean(X * X))) or 1.0
            sv = float(np.sqrt(np.mean(V * V))) or 1.0
            Z = np.hstack([X / sx, V / sv])
            with warnings.catch_warnings(), threadpool_limits(limits=1):
                warnings.simplefilter("ignore", ConvergenceWarning)
                gm = GaussianMixture(
                    k, covariance_type="full", reg_covar=kw.get("reg", 1e-4), random_state=kw.get("random_state")
                ).fit(Z)
            table.append({"k": k, "bic": float(gm.bic(Z))})
        else:
            raise ValueError(f"criterion_model must be 'seds' or 'gmm', got {criterion_model!r}")
    if not table:
        raise ValueError("no admissible K in k_range")
    best = min(table, key=lambda r: (r["bic"], r["k"]))
    return int(best["k"]), table
