"""SEDS: Stable Estimator of Dynamical Systems (Khansari-Zadeh and Billard, T-RO 2011).

A Gaussian mixture over ``(x, xdot)``, ``x`` in R^d, whose GMR conditional mean
``xdot = f(x)`` is globally asymptotically stable at the origin *by
construction*. For every component ``k`` the fitted parameters satisfy

* ``A_k + A_k^T`` negative definite, with ``A_k = Sigma_xdot,x,k Sigma_x,k^-1``;
* ``mu_xdot,k = A_k mu_x,k`` (so the component's GMR term is ``A_k x``);
* ``Sigma_k`` (the joint ``2d x 2d`` covariance) positive definite;

hence ``f(x) = sum_k h_k(x) A_k x`` and ``V(x) = |x|^2`` has
``dV/dt = 2 sum_k h_k(x) x^T A_k x < 0`` for every ``x != 0``.

With ``lyapunov="data"`` the same holds for ``V(x) = x^T P x``, a P (det 1,
bounded condition number) chosen from the training data before the fit: SEDS
is fitted to ``(y, ydot) = (T x, T xdot)``, ``T = P^(1/2)``, and mapped back, so
``A_k^T P + P A_k = T (A_y,k + A_y,k^T) T`` is negative definite. (On LASA the
training velocities carry 23 % of samples with ``x . xdot > 0``, which no model
stable under ``|x|^2`` can follow; under the fitted P, 10 %.)

Parameterisation (a flat vector for L-BFGS-B), per component, in the rescaled
coordinates below:

* prior logit ``w_k`` (priors = softmax(w)), in ``[-LOGIT_CAP, LOGIT_CAP]``;
* ``mu_x,k`` (d), in the data's bounding box widened by its extent on each side;
* ``Sigma_x,k = reg I + c M / (1 + tr M)``, ``M = L L^T`` with ``L`` lower
  triangular (diagonal ``exp(.)``), ``c = VAR_CAP d``: every eigenvalue lies in ``[reg, reg + c)``, so
  ``Sigma_x,k`` is bounded and its condition number is below ``1 + c / reg``
  whatever the objective (with an unconstrained Cholesky factor the MSE
  objective, which leaves a near-empty component's covariance free, let one
  grow to ~1e30);
* ``A_k = -(B B^T + eps I) + (S - S^T)``, ``B`` lower triangular, ``S`` strictly
  lower triangular (any matrix with symmetric part ``<= -eps I`` is reachable
  within the bounds), with box bounds on the entries of ``B`` and ``S`` that
  keep ``|A_k| <= eps + 2 max_rate``;
* ``Sigma_xdot,x,k = A_k Sigma_x,k`` and ``Sigma_xdot,k = A_k Sigma_x,k A_k^T + Q_k``
  where ``Q_k = reg I + c M_r / (1 + tr M_r)`` (bounded like ``Sigma_x,k``) is
  the conditional covariance of ``xdot`` given ``x``;
* ``mu_xdot,k = A_k mu_x,k``.

So every joint covariance ``Sigma_k = T diag(Sigma_x,k, Q_k) T^T``,
``T = [[I, 0], [A_k, I]]``, has its eigenvalues in
``[reg / (1 + |A_k|)^2, (reg + c) (1 + |A_k|)^2]``.

Objectives (both with analytic gradients):

* ``"likelihood"``: minus the mean log-likelihood of the joint samples;
* ``"mse"``: the mean squared error of the GMR velocity ``f(x_n) - xdot_n``
  (averaged over samples and dimensions). ``Q_k`` does not enter it; after the
  fit each ``Q_k`` is set in closed form to the gating-weighted covariance of
  the residuals ``xdot - A_k x`` (plus ``reg``, eigenvalues clipped into the
  range above), so that ``conditional_logpdf`` is meaningful.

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

OBJECTIVES = ("likelihood", "mse", "mixed")
LYAPUNOV = ("identity", "data")


# --------------------------------------------------------------------------- #
# Parameter vector <-> constrained matrices
# --------------------------------------------------------------------------- #

#: Bounds of the fit, in the rescaled coordinates (data RMS 1 in x and in xdot):
#: every Sigma_x,k and every conditional covariance Q_k has its eigenvalues in
#: [reg, reg + VAR_CAP * d) (its trace below d * reg + VAR_CAP * d);
VAR_CAP = 4.0
#: the symmetric part of every A_k has eigenvalues in [-(eps + max_rate), -eps]
#: and its antisymmetric part a spectral norm of at most max_rate, so |A_k| <= eps + 2 max_rate
#: (max_rate, a parameter of SEDS, is RATE_CAP by default);
RATE_CAP = 100.0
#: every mu_x,k lies in the data's bounding box widened by MEAN_MARGIN times its extent;
MEAN_MARGIN = 1.0
#: and the prior logits lie in [-LOGIT_CAP, LOGIT_CAP] (every prior >= exp(-2 LOGIT_CAP) / K).
LOGIT_CAP = 30.0
#: Box of the log-diagonal entries of the factors L (only keeps exp() finite; the covariances saturate far inside).
RAW_DIAG_BOUNDS = (-25.0, 10.0)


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

    def bounds(
        self, lo: NDArray[np.float64], hi: NDArray[np.float64], rate: float = RATE_CAP
    ) -> list[tuple[float | None, float | None]]:
        """L-BFGS-B box bounds: logits, means within [lo, hi] (d,), entries of B and S (``rate``: see RATE_CAP)."""
        K, d = self.K, self.d
        b = float(np.sqrt(rate / self.nt))  # |B B^T| <= |B|_F^2 <= nt b^2
        s = rate / np.sqrt(2.0 * self.ns) if self.ns else 0.0  # |S - S^T|_2 <= sqrt(2) |S|_F
        out: list[tuple[float | None, float | None]] = [(-LOGIT_CAP, LOGIT_CAP)] * K
        out += [(float(lo[j]), float(hi[j])) for _ in range(K) for j in range(d)]
        dg = np.tril_indices(d)[0] == np.tril_indices(d)[1]
        chol = [RAW_DIAG_BOUNDS if diag else (None, None) for diag in dg] * K
        out += chol
        out += [(-b, b)] * (K * self.nt) + [(-s, s)] * (K * self.ns)
        if self.with_r:
            out += chol
        return out


@functools.lru_cache(maxsize=None)
def _tril(d: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    return np.tril_indices(d)


@functools.lru_cache(maxsize=None)
def _stril(d: int) -> tuple[NDArray[np.intp], NDArray[np.intp]]:
    return np.tril_indices(d, -1)


def _lse(a: NDArray[np.float64], axis: int = 1) -> NDArray[np.float64]:
    """Log-sum-exp along ``axis`` (keeps the dimension); finite inputs assumed."""
    m = np.max(a, axis=axis, keepdims=True)
    return m + np.log(np.sum(np.exp(a - m), axis=axis, keepdims=True))


def _T(M: NDArray[np.float64]) -> NDArray[np.float64]:
    return np.swapaxes(M, -1, -2)


def _tril_from(raw: NDArray[np.float64], K: int, d: int) -> NDArray[np.float64]:
    ti = _tril(d)
    L = np.zeros((K, d, d))
    L[:, ti[0], ti[1]] = raw.reshape(K, -1)
    return L


@functools.lru_cache(maxsize=None)
def _diag_pos(d: int) -> NDArray[np.bool_]:
    ti = _tril(d)
    return ti[0] == ti[1]


def _chol_from(raw: NDArray[np.float64], K: int, d: int) -> NDArray[np.float64]:
    """(K * nt,) raw entries -> (K, d, d) lower-triangular factors with diagonal exp(raw)."""
    vals = raw.reshape(K, -1).copy()
    dg = _diag_pos(d)
    vals[:, dg] = np.exp(vals[:, dg])
    ti = _tril(d)
    L = np.zeros((K, d, d))
    L[:, ti[0], ti[1]] = vals
    return L


def _bounded_cov(L: NDArray[np.float64], reg: float, cap: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """``Sigma = reg I + cap M / (1 + tr M)``, ``M = L L^T``: eigenvalues in [reg, reg + cap). Returns (Sigma, M)."""
    d = L.shape[-1]
    M = L @ _T(L)
    t = np.trace(M, axis1=-2, axis2=-1)
    return reg * np.eye(d) + (cap / (1.0 + t))[:, None, None] * M, M


def _bounded_cov_grad(G: NDArray[np.float64], L, M, cap: float) -> NDArray[np.float64]:
    """Gradient wrt the lower-triangular entries of L, given G = dJ/dSigma (symmetric) -> (K * nt,)."""
    d = L.shape[-1]
    s = 1.0 / (1.0 + np.trace(M, axis1=-2, axis2=-1))
    gm = np.sum(G * M, axis=(-2, -1))
    GM = (cap * s)[:, None, None] * G - (cap * s * s * gm)[:, None, None] * np.eye(d)
    GL = 2.0 * GM @ L
    ti = _tril(d)
    g = GL[:, ti[0], ti[1]]
    g[:, _diag_pos(d)] *= np.diagonal(L, axis1=-2, axis2=-1)  # L_ii = exp(raw_ii)
    return g.ravel()


def _raw_from_cov(Sigma: NDArray[np.float64], reg: float, cap: float) -> NDArray[np.float64]:
    """Inverse of :func:`_bounded_cov` (after clipping Sigma into its range): raw entries (K * nt,)."""
    K, d, _ = Sigma.shape
    N = (0.5 * (Sigma + _T(Sigma)) - reg * np.eye(d)) / cap
    lam, U = np.linalg.eigh(N)
    lam = np.maximum(lam, 1e-6 / cap)
    tr = lam.sum(-1, keepdims=True)
    lam = np.where(tr > 0.99, lam * (0.99 / tr), lam)
    N = (U * lam[:, None, :]) @ _T(U)
    M = N / (1.0 - lam.sum(-1))[:, None, None]
    L = np.linalg.cholesky(0.5 * (M + _T(M)))
    ti = _tril(d)
    vals = L[:, ti[0], ti[1]].copy()
    vals[:, _diag_pos(d)] = np.clip(np.log(vals[:, _diag_pos(d)]), RAW_DIAG_BOUNDS[0] + 1.0, RAW_DIAG_BOUNDS[1] - 1.0)
    return vals.ravel()


def _unpack(theta: NDArray[np.float64], lay: _Layout, reg: float, eps: float) -> dict[str, NDArray[np.float64]]:
    """The constrained blocks (rescaled units) of a parameter vector."""
    K, d = lay.K, lay.d
    p = lay.split(theta)
    B = _tril_from(p["b"], K, d)
    S = np.zeros((K, d, d))
    if lay.ns:
        si = _stril(d)
        S[:, si[0], si[1]] = p["s"].reshape(K, -1)
    A = -(B @ _T(B) + eps * np.eye(d)) + (S - _T(S))
    Lx = _chol_from(p["lx"], K, d)
    Sx, Mx = _bounded_cov(Lx, reg, VAR_CAP * d)
    out = {"w": p["w"], "mu": p["mu"].reshape(K, d), "Lx": Lx, "Mx": Mx, "Sx": Sx, "B": B, "A": A}
    if lay.with_r:
        Lr = _chol_from(p["r"], K, d)
        out["Lr"] = Lr
        out["Q"], out["Mr"] = _bounded_cov(Lr, reg, VAR_CAP * d)
    return out


def _pack(w, mu, Sx, B, S, Q, reg: float) -> NDArray[np.float64]:
    """Parameter vector of priors' logits ``w``, means, covariances ``Sx``, ``Q`` (or None), and A's factors B, S."""
    d = mu.shape[1]
    ti, si = _tril(d), _stril(d)
    cap = VAR_CAP * d
    parts = [w, mu.ravel(), _raw_from_cov(Sx, reg, cap), B[:, ti[0], ti[1]].ravel(), S[:, si[0], si[1]].ravel()]
    if Q is not None:
        parts.append(_raw_from_cov(Q, reg, cap))
    return np.concatenate(parts)


def _gauss_t(R: NDArray[np.float64], Sigma: NDArray[np.float64]):
    """log N(r; 0, Sigma) for residuals R (K, d, N) -> (log-density (K, N), U = Sigma^-1 r (K, d, N), Sigma^-1)."""
    d = R.shape[1]
    C = np.linalg.cholesky(Sigma)
    Ci = np.linalg.inv(C)
    Z = Ci @ R
    U = _T(Ci) @ Z
    logdet = np.log(np.diagonal(C, axis1=-2, axis2=-1)).sum(-1)
    ll = (-0.5 * d * LOG_2PI) - logdet[:, None] - 0.5 * np.einsum("kdn,kdn->kn", Z, Z)
    return ll, U, _T(Ci) @ Ci


def _cov_grad(W: NDArray[np.float64], U: NDArray[np.float64], Sinv: NDArray[np.float64]) -> NDArray[np.float64]:
    """dJ/dSigma of sum_kn W_kn log N(r_kn; 0, Sigma_k), with U = Sigma^-1 r: -(W-sum Sigma^-1 - sum W u u^T) / 2."""
    WU = W[:, None, :] * U
    return -0.5 * (W.sum(1)[:, None, None] * Sinv - WU @ _T(U))


def _objective(
    theta: NDArray[np.float64],
    lay: _Layout,
    XT: NDArray[np.float64],
    VT: NDArray[np.float64],
    w_mse: float,
    w_nll: float,
    reg: float,
    eps: float,
) -> tuple[float, NDArray[np.float64]]:
    """``w_mse * MSE + w_nll * NLL`` and its analytic gradient wrt ``theta`` (rescaled coordinates).

    ``XT``, ``VT``: states and velocities as (d, N) arrays. MSE: mean over
    samples and dimensions of ``|f(x_n) - xdot_n|^2``; NLL: minus the mean
    joint log-likelihood (needs ``lay.with_r``).
    """
    K, d = lay.K, lay.d
    N = XT.shape[1]
    p = _unpack(theta, lay, reg, eps)
    w, mu, A, B = p["w"], p["mu"], p["A"], p["B"]
    logpi = w - _lse(w, axis=0)
    pi = np.exp(logpi)
    lx, Ux, Sxi = _gauss_t(XT[None] - mu[:, :, None], p["Sx"])
    a = logpi[:, None] + lx  # (K, N) gating log-weights
    G = A @ XT  # (K, d, N) component velocities A_k x
    J = 0.0
    W = np.zeros((K, N))  # dJ / da_kn
    GA = np.zeros((K, d, d))
    grads: dict[str, NDArray[np.float64]] = {}
    if w_nll:
        lv, Uv, Qi = _gauss_t(VT[None] - G, p["Q"])
        lj = a + lv
        lse = _lse(lj, axis=0)
        J += -w_nll * float(lse.mean())
        Wl = (-w_nll / N) * np.exp(lj - lse)
        W += Wl
        GA += (Wl[:, None, :] * Uv) @ XT.T
        grads["r"] = _bounded_cov_grad(_cov_grad(Wl, Uv, Qi), p["Lr"], p["Mr"], VAR_CAP * d)
    if w_mse:
        h = np.exp(a - _lse(a, axis=0))
        F = np.einsum("kn,kdn->dn", h, G)
        E = F - VT
        J += w_mse * float(np.einsum("dn,dn->", E, E)) / (N * d)
        dF = (2.0 * w_mse / (N * d)) * E
        GA += (h[:, None, :] * dF[None]) @ XT.T
        c = np.einsum("dn,kdn->kn", dF, G)
        W += h * (c - np.sum(h * c, axis=0, keepdims=True))
    grads["w"] = W.sum(1) - pi * W.sum()
    grads["mu"] = np.einsum("kn,kdn->kd", W, Ux).ravel()
    grads["lx"] = _bounded_cov_grad(_cov_grad(W, Ux, Sxi), p["Lx"], p["Mx"], VAR_CAP * d)
    ti, si = _tril(d), _stril(d)
    grads["b"] = (-(GA + _T(GA)) @ B)[:, ti[0], ti[1]].ravel()
    grads["s"] = (GA - _T(GA))[:, si[0], si[1]].ravel()
    return J, np.concatenate([grads[name] for name, _ in lay.sizes()])


# --------------------------------------------------------------------------- #
# Initialisation
# --------------------------------------------------------------------------- #


def _project_A(
    A: NDArray[np.float64], eps: float, margin: float, rate: float = RATE_CAP
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Split A into (B, S) with A_proj = -(B B^T + eps I) + (S - S^T), within the bounds of the fit.

    The symmetric part's eigenvalues are clipped into [-(eps + 0.9 rate / nt), -margin]
    (margin > eps) and the antisymmetric part's norm below rate / 2, so that
    B and S are inside the fit's box bounds.
    """
    d = A.shape[0]
    sym = 0.5 * (A + A.T)
    anti = 0.5 * (A - A.T)
    lam, U = np.linalg.eigh(sym)
    margin = min(margin, eps + 0.45 * rate / (d * (d + 1) / 2))
    lam = np.clip(lam, -(eps + 0.9 * rate / (d * (d + 1) / 2)), -margin)
    P = -(U * lam) @ U.T - eps * np.eye(d)  # = B B^T, positive definite
    B = np.linalg.cholesky(0.5 * (P + P.T))
    S = np.tril(anti, -1)
    nS = np.linalg.norm(S)
    if d > 1 and nS > 0.45 * rate / np.sqrt(d * (d - 1) / 2):
        S = S * (0.45 * rate / np.sqrt(d * (d - 1) / 2) / nS)
    return B, S


def _residual_cov(X, V, A, h, reg):
    """Weighted covariance of xdot - A_k x under weights h (N, K), + reg I. -> (K, d, d)."""
    d = X.shape[1]
    res = V[:, None, :] - linear_terms(A, X)
    wsum = h.sum(0) + 1e-12
    Q = np.matmul((h[:, :, None] * res).transpose(1, 2, 0), res.transpose(1, 0, 2)) / wsum[:, None, None]
    return Q + reg * np.eye(d)



def _bounded_residual_cov(X, V, A, h, reg):
    """:func:`_residual_cov` brought into the range of the fit's conditional covariances (eigenvalues clipped)."""
    Q = _residual_cov(X, V, A, h, reg)
    d = X.shape[1]
    lam, U = np.linalg.eigh(Q)
    lam = np.clip(lam, reg, reg + VAR_CAP)  # eigenvalues in [reg, reg + cap) with trace < d reg + cap d
    return (U * lam[:, None, :]) @ _T(U)


def _mean_box(Xs: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The box the component means stay in: the data's bounding box widened by MEAN_MARGIN times its extent."""
    lo, hi = Xs.min(0), Xs.max(0)
    ext = np.maximum(hi - lo, 1e-3)
    return lo - MEAN_MARGIN * ext, hi + MEAN_MARGIN * ext


# --------------------------------------------------------------------------- #
# Lyapunov matrix from the data
# --------------------------------------------------------------------------- #


def _spd_from(v: NDArray[np.float64], d: int, kappa: float) -> NDArray[np.float64]:
    """``expm(H)``, H symmetric trace-free from its upper entries ``v``, eigenvalues squashed into [-kappa, kappa] (then re-centred)."""
    H = np.zeros((d, d))
    H[np.triu_indices(d)] = v
    H = H + H.T - np.diag(np.diag(H))
    H -= (np.trace(H) / d) * np.eye(d)
    lam, U = np.linalg.eigh(H)
    lam = kappa * np.tanh(lam / kappa)
    return (U * np.exp(lam - lam.mean())) @ U.T  # det 1, eigenvalue ratio <= exp(2 kappa)


def lyapunov_violation(P: ArrayLike, X: ArrayLike, Xdot: ArrayLike) -> float:
    """Share of the velocities' energy that no model stable under ``V(x) = x^T P x`` can fit.

    A velocity field with ``dV/dt = 2 (P x)^T f(x) <= 0`` is, at each sample,
    at least ``max(0, (P x)^T xdot) / |P x|`` away from the demonstrated
    ``xdot``: the returned value is the sum of these squared distances over
    the sum of ``|xdot|^2`` (0: every sample decreases V; samples at x = 0
    count 0). X, Xdot (n, d); P (d, d) symmetric positive definite.
    """
    P, X, V = (np.asarray(a, dtype=np.float64) for a in (P, X, Xdot))
    PX = X @ P
    num = np.maximum(0.0, np.sum(PX * V, axis=1))
    den = np.sum(PX * PX, axis=1)
    lost = np.where(den > 0, num * num / np.where(den > 0, den, 1.0), 0.0)
    return float(lost.sum() / max(float(np.sum(V * V)), 1e-300))


def lyapunov_from_data(
    X: ArrayLike, Xdot: ArrayLike, max_cond: float = 100.0, penalty: float = 0.0, n_starts: int = 8
) -> NDArray[np.float64]:
    """The quadratic Lyapunov matrix P (det 1, eigenvalue ratio <= ``max_cond``) the data violate least.

    Minimises :func:`lyapunov_violation` ``+ penalty * |log P|_F^2`` (the
    penalty shrinks P towards I where little is gained) over ``P = expm(H)``,
    H symmetric and trace-free with eigenvalues squashed into
    ``[-log(max_cond) / 2, log(max_cond) / 2]``, from ``n_starts``
    deterministic starts (the first is P = I), by L-BFGS-B; returns the best
    P (d, d). For d = 1, P = [[1]].
    """
    X = np.asarray(X, dtype=np.float64)
    V = np.asarray(Xdot, dtype=np.float64)
    d = X.shape[1]
    if d == 1 or max_cond <= 1.0:
        return np.eye(d)
    kappa = 0.5 * float(np.log(max_cond))
    nv = d * (d + 1) // 2
    rng = np.random.default_rng(0)
    starts = [np.zeros(nv)] + [kappa * rng.normal(size=nv) for _ in range(n_starts - 1)]

    def loss(v: NDArray[np.float64]) -> float:
        P = _spd_from(v, d, kappa)
        out = lyapunov_violation(P, X, V)
        if penalty:
            out += penalty * float(np.sum(np.log(np.linalg.eigvalsh(P)) ** 2))
        return out

    best = (loss(starts[0]), starts[0])
    for v0 in starts:
        r = minimize(loss, v0, method="L-BFGS-B")
        if np.isfinite(r.fun) and r.fun < best[0]:
            best = (float(r.fun), r.x)
    return _spd_from(best[1], d, kappa)


def _sqrtm_spd(P: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Symmetric square root of an SPD matrix and its inverse."""
    lam, U = np.linalg.eigh(0.5 * (P + P.T))
    r = np.sqrt(lam)
    return (U * r) @ U.T, (U / r) @ U.T


# --------------------------------------------------------------------------- #
# Estimator
# --------------------------------------------------------------------------- #


class SEDS(RegressorMixin, BaseEstimator):
    """Stable dynamical system ``xdot = f(x)`` learned as a constrained Gaussian mixture.

    Parameters
    ----------
    n_components : int, default 3
        Number of Gaussian components K.
    objective : {"likelihood", "mse", "mixed"}, default "likelihood"
        SEDS objective: joint log-likelihood, MSE of the GMR velocity, or
        ``MSE + likelihood_weight * NLL`` (both in the rescaled units).
    max_iter : int, default 1000
        Maximum L-BFGS iterations.
    tol : float, default 1e-7
        L-BFGS stopping tolerance (``ftol`` and ``gtol``), on the objective in
        rescaled units.
    reg : float, default 1e-4
        Covariance floor, relative to the squared RMS of the data: every
        eigenvalue of every ``Sigma_x,k`` and ``Q_k`` is ``>= reg`` (and
        ``< reg + VAR_CAP d``) in rescaled units; also the ``reg_covar`` of the
        GaussianMixture initialisation.
    eps : float, default 1e-3
        Stability margin: the symmetric part of every ``A_k`` is ``<= -eps I``
        in rescaled units (``-eps s_v / s_x`` in 1/s).
    init : {"gmm", "likelihood"}, default "gmm"
        Starting point: the GaussianMixture (EM) fit projected onto the
        constraints; or, for ``objective="mse"`` and ``"mixed"``, the likelihood
        SEDS solution from that start (a two-stage fit; ignored for "likelihood").
    n_init : int, default 1
        Number of starts (GaussianMixture initialisations with different seeds
        drawn from ``random_state``, each followed by the full optimisation);
        the fit with the lowest final training objective is kept. The first
        start is the one ``n_init=1`` uses.
    random_state : int, RandomState or None
        Seed of the GaussianMixture (k-means) initialisation.
    likelihood_weight : float, default 0.1
        Weight of the negative mean log-likelihood in ``objective="mixed"``
        (ignored otherwise).
    lyapunov : {"identity", "data"}, default "identity"
        The Lyapunov function ``V(x) = x^T P x`` the constraints certify:
        ``"identity"`` is the original SEDS (``P = I``); ``"data"`` takes the P
        (det 1) that the training velocities violate least
        (:func:`lyapunov_from_data`) and fits SEDS in ``y = P^(1/2) x``, so
        that ``A_k^T P + P A_k`` is negative definite instead of
        ``A_k + A_k^T`` (same global asymptotic stability, a larger class of
        motions). For d = 1 both are the same.
    lyapunov_max_cond : float, default 100
        Largest eigenvalue ratio of P with ``lyapunov="data"``.
    max_rate : float, default RATE_CAP (100)
        Bound on the gains, in rescaled units (velocity RMS over position RMS):
        the symmetric part of every ``A_k`` has eigenvalues in
        ``[-(eps + max_rate), -eps]`` and its antisymmetric part a norm of at
        most ``max_rate``. A small bound keeps a near-empty component from
        carrying a huge gain into regions without data.
    lyapunov_penalty : float, default 0
        Shrinkage of P towards I with ``lyapunov="data"``: the weight of
        ``|log P|_F^2`` beside the violation share (:func:`lyapunov_from_data`).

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
    lyapunov_ : (d, d) the matrix P of the certified ``V(x) = x^T P x`` (identity unless ``lyapunov="data"``).

    A fitted model can be rebuilt from its parameters and fitted attributes
    (what a model file stores) with :meth:`from_fitted_attributes`.
    """

    #: Fitted attributes :meth:`from_fitted_attributes` requires (model files store them).
    REQUIRED_FITTED = ("priors_", "means_", "covariances_", "A_", "conditional_covariances_", "n_features_in_")
    #: Further fitted attributes it accepts.
    OPTIONAL_FITTED = ("y_1d_", "n_samples_", "n_iter_", "converged_", "loglik_", "mse_", "bic_", "lyapunov_")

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
        likelihood_weight: float = 0.1,
        lyapunov: str = "identity",
        lyapunov_max_cond: float = 100.0,
        lyapunov_penalty: float = 0.0,
        max_rate: float = RATE_CAP,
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
        self.likelihood_weight = likelihood_weight
        self.lyapunov = lyapunov
        self.lyapunov_max_cond = lyapunov_max_cond
        self.lyapunov_penalty = lyapunov_penalty
        self.max_rate = max_rate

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
        if self.lyapunov not in LYAPUNOV:
            raise ValueError(f"lyapunov must be one of {LYAPUNOV}, got {self.lyapunov!r}")
        if not (isinstance(self.lyapunov_max_cond, (float, int, np.floating)) and self.lyapunov_max_cond >= 1):
            raise ValueError(f"lyapunov_max_cond must be a number >= 1, got {self.lyapunov_max_cond!r}")
        if not (isinstance(self.lyapunov_penalty, (float, int, np.floating)) and self.lyapunov_penalty >= 0):
            raise ValueError(f"lyapunov_penalty must be a number >= 0, got {self.lyapunov_penalty!r}")
        if self.init not in ("gmm", "likelihood"):
            raise ValueError(f"init must be 'gmm' or 'likelihood', got {self.init!r}")
        if not (isinstance(self.n_components, (int, np.integer)) and self.n_components >= 1):
            raise ValueError(f"n_components must be an int >= 1, got {self.n_components!r}")
        if not (isinstance(self.max_iter, (int, np.integer)) and self.max_iter >= 1):
            raise ValueError(f"max_iter must be an int >= 1, got {self.max_iter!r}")
        if not (isinstance(self.n_init, (int, np.integer)) and self.n_init >= 1):
            raise ValueError(f"n_init must be an int >= 1, got {self.n_init!r}")
        for name in ("tol", "reg", "eps", "likelihood_weight", "max_rate"):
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

        # the fit runs in y = T x, T = P^(1/2): SEDS there is stable under |y|^2 = x^T P x
        if self.lyapunov == "data":
            P = lyapunov_from_data(X, V, float(self.lyapunov_max_cond), float(self.lyapunov_penalty))
        else:
            P = np.eye(d)
        T, Ti = _sqrtm_spd(P)
        Y, W = X @ T, V @ T
        sx = float(np.sqrt(np.mean(Y * Y))) or 1.0
        sv = float(np.sqrt(np.mean(W * W))) or 1.0
        Xs, Vs = Y / sx, W / sv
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
        p = _unpack(theta, lay, reg, eps)
        logpi = p["w"] - logsumexp(p["w"])
        priors = np.exp(logpi)
        A, Sx = p["A"], p["Sx"]
        if lay.with_r:
            Q = p["Q"]
        else:
            lx, _, _ = _gauss_t(Xs.T[None] - p["mu"][:, :, None], Sx)
            a = logpi[:, None] + lx
            h = np.exp(a - logsumexp(a, axis=0, keepdims=True)).T
            Q = _bounded_residual_cov(Xs, Vs, A, h, reg)

        # back to original units (scalar rescaling keeps every constraint), then to x = T^-1 y
        A_o = Ti @ ((sv / sx) * A) @ T
        mu_o = (sx * p["mu"]) @ Ti
        Sx_o = Ti @ ((sx * sx) * Sx) @ Ti
        Q_o = Ti @ ((sv * sv) * Q) @ Ti
        self.lyapunov_ = P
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
        """One start: EM on the joint data, projection onto the constraints, L-BFGS-B.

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
            Bk, Sk = _project_A(Ak, eps, margin, float(self.max_rate))
            Bs.append(Bk)
            Ss.append(Sk)
            As.append(-(Bk @ Bk.T + eps * np.eye(d)) + (Sk - Sk.T))
        B0, S0, A0 = np.array(Bs), np.array(Ss), np.array(As)
        lo, hi = _mean_box(Xs)
        mu0 = np.clip(gm.means_[:, :d], lo, hi)
        Sx0 = gm.covariances_[:, :d, :d]
        Q0 = _residual_cov(Xs, Vs, A0, resp, reg)
        w0 = np.clip(np.log(np.maximum(gm.weights_, 1e-300)), -LOGIT_CAP, LOGIT_CAP)
        XT, VT = np.ascontiguousarray(Xs.T), np.ascontiguousarray(Vs.T)
        opts = {"maxiter": int(self.max_iter), "ftol": float(self.tol), "gtol": float(self.tol)}
        n_iter = 0
        w_mse, w_nll = {"likelihood": (0.0, 1.0), "mse": (1.0, 0.0), "mixed": (1.0, float(self.likelihood_weight))}[
            self.objective
        ]
        lay = _Layout(K, d, w_nll > 0)
        if self.objective != "likelihood" and self.init == "likelihood":
            # two stages: the likelihood solution is the starting point of the MSE fit
            lay_l = _Layout(K, d, True)
            th_l = _pack(w0, mu0, Sx0, B0, S0, Q0, reg)
            r_l = minimize(_objective, th_l, args=(lay_l, XT, VT, 0.0, 1.0, reg, eps), jac=True,
                           method="L-BFGS-B", bounds=lay_l.bounds(lo, hi, float(self.max_rate)), options=opts)  # fmt: skip
            if np.all(np.isfinite(r_l.x)):
                th_l = r_l.x
            n_iter += int(r_l.nit)
            theta0 = th_l[: lay.size]
        else:
            theta0 = _pack(w0, mu0, Sx0, B0, S0, Q0 if lay.with_r else None, reg)
        args = (lay, XT, VT, w_mse, w_nll, reg, eps)
        res = minimize(_objective, theta0, args=args, jac=True, method="L-BFGS-B", bounds=lay.bounds(lo, hi, float(self.max_rate)),
                       options=opts)  # fmt: skip
        if np.all(np.isfinite(res.x)) and np.isfinite(res.fun):
            return float(res.fun), res.x, lay, n_iter + int(res.nit), bool(res.success)
        J0 = _objective(theta0, *args)[0]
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
        if attributes.get("lyapunov_") is None:
            model.lyapunov_ = np.eye(d)
        else:
            try:
                P = np.asarray(attributes["lyapunov_"], dtype=np.float64)
            except (TypeError, ValueError) as exc:
                raise ValueError(f"lyapunov_ is not an array of numbers ({exc})") from None
            if P.shape != (d, d) or not np.all(np.isfinite(P)) or not np.allclose(P, P.T, rtol=0, atol=1e-12 * np.abs(P).max()):
                raise ValueError(f"lyapunov_ must be a finite symmetric ({d}, {d}) matrix")
            cholesky_pd(P[None])  # LinAlgError if not positive definite
            model.lyapunov_ = P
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

        ``max_eig_sym_A``: largest eigenvalue of any ``T A_k T^-1 + (T A_k T^-1)^T``,
        ``T = lyapunov_^(1/2)`` (< 0; with ``lyapunov="identity"``, of
        ``A_k + A_k^T``), i.e. ``A_k^T P + P A_k`` negative definite;
        ``max_mu_residual``: max |mu_xdot - A mu_x| (~0);
        ``min_eig_cov``: smallest eigenvalue of any joint covariance (> 0).
        """
        check_is_fitted(self)
        d = self._d
        T, Ti = _sqrtm_spd(getattr(self, "lyapunov_", np.eye(d)))
        At = T @ self.A_ @ Ti
        symA = At + np.swapaxes(At, -1, -2)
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
