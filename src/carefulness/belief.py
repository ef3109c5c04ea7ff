"""Online classification of a motion as *careful* or *not careful*.

Units throughout: ``x`` [m] (distance to the target), ``xdot`` [m/s], time
[s], step ``dt`` [s]. Labels are ordered ``("not_careful", "careful")``, the
same order as the models; a label is an index into that tuple, ``-1`` meaning
*no leader* (an exact tie, or padding).

Four classifiers with one interface, so the report compares them on the same
trials:

* :class:`PaperClassifier`: Duarte et al. 2020, Eq. 3 (after Khoramshahi and
  Billard 2019), belief adaptation with winner-take-all. Streaming
  (:meth:`PaperClassifier.step`) and batched replay
  (:meth:`PaperClassifier.replay_batch`) over one implementation of the rule.
* :class:`SequentialLLRClassifier`: accumulated log-likelihood ratio of
  ``xdot`` given ``x`` under the two models' conditional densities, with a
  threshold for a sequential decision (beyond the paper).
* :class:`PrefixFeatureBaseline`: logistic regression on features of the
  motion observed so far (beyond the paper).
* Evaluation helpers: :func:`lock_in_step`, :func:`decision_step_distribution`,
  :func:`anticipation_curve`, :func:`brier_score`, :func:`reliability_table`.

Models follow the :class:`DSModel` protocol (``predict`` = the GMR mean
velocity ``f_i(x)``, ``conditional_logpdf`` = ``log p(xdot | x)``). A model
that also has ``gmr_params()`` (see :class:`GMRParams`) gets a fast scalar path
for the streaming face; that path is checked against ``predict`` /
``conditional_logpdf`` when the classifier is built and dropped (with a
warning) if they disagree.

This module does no file I/O.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple, Protocol, runtime_checkable

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted

from carefulness.trial import LABELS

__all__ = [
    "LABELS",
    "DSModel",
    "GMRParams",
    "TrialResult",
    "BatchResult",
    "PaperClassifier",
    "SequentialLLRClassifier",
    "PrefixFeatureBaseline",
    "AnticipationCurve",
    "replay_batch",
    "wta_update",
    "leader_labels",
    "lock_in_step",
    "decision_step_distribution",
    "ess_weight",
    "prefix_features",
    "anticipation_curve",
    "brier_score",
    "reliability_table",
    "calibration",
    "DEFAULT_CORRELATION_TIME_S",
]

FloatArray = NDArray[np.float64]

#: Default correlation time of successive samples [s] for the LLR classifier's
#: effective-sample-size weight. Chosen from the preprocessing, not from data:
#: it is the Savitzky-Golay smoothing window of ``kinematics.savgol_window_s``
#: in workflow/config.yaml (0.1 s), within which smoothed samples share most of
#: their input and are strongly dependent.
DEFAULT_CORRELATION_TIME_S: float = 0.1


# --------------------------------------------------------------------------
# Model protocol and the fast 1-D GMR path
# --------------------------------------------------------------------------


@runtime_checkable
class DSModel(Protocol):
    """A 1-D dynamical-system model ``xdot = f(x)`` with a conditional density.

    Optional fast path: a method ``gmr_params() -> GMRParams | tuple`` giving
    the 1-D GMR's arrays (see :class:`GMRParams`).
    """

    def predict(self, X: FloatArray) -> FloatArray:
        """``f(x)`` [m/s] (GMR mean velocity) at ``X`` [m], shape (n, 1) -> (n, 1)."""
        ...

    def conditional_logpdf(self, X: FloatArray, Xdot: FloatArray) -> FloatArray:
        """``log p(xdot | x)`` [log(s/m)] at ``X``, ``Xdot`` (n, 1) -> (n,)."""
        ...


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
            (K,); optional (a 5-tuple from ``gmr_params()`` is accepted, then
            the LLR classifier calls ``conditional_logpdf`` instead).
    """

    priors: FloatArray
    mu_x: FloatArray
    mu_xdot: FloatArray
    var_x: FloatArray
    A: FloatArray
    cond_var: FloatArray | None = None


class _ModelEval:
    """Evaluates one model's ``f(x)`` and ``log p(xdot|x)``, scalar and vectorised.

    With GMR parameters, the scalar (pure Python ``math``) and vectorised
    (numpy) paths perform the same floating-point operations in the same
    order; they can differ only where ``np.exp``/``np.log`` differ from
    ``math.exp``/``math.log`` (a few ulp with SIMD builds). Without them both
    paths call the model's own methods.
    """

    def __init__(self, model: DSModel, check_points: FloatArray | None = None) -> None:
        self.model = model
        self.fast_f = False
        self.fast_logpdf = False
        self._x11 = np.zeros((1, 1))
        self._xd11 = np.zeros((1, 1))
        getter = getattr(model, "gmr_params", None)
        if getter is None:
            return
        params = GMRParams(*getter())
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
        self.fast_f = True
        if params.cond_var is not None:
            cv = np.asarray(params.cond_var, float).ravel()[keep]
            self._glogc = -0.5 * np.log(2.0 * math.pi * cv)
            self._ghinv = 0.5 / cv
            self._l_glogc = [float(v) for v in self._glogc]
            self._l_ghinv = [float(v) for v in self._ghinv]
            self.fast_logpdf = True
        self._check(check_points)

    # -- checks ------------------------------------------------------------
    def _check(self, pts: FloatArray | None) -> None:
        if pts is None:
            sd = np.sqrt(0.5 / self._hinv)
            pts = np.concatenate([self._mu_x, self._mu_x - 2 * sd, self._mu_x + 2 * sd, [0.0]])
        pts = np.asarray(pts, float).ravel()
        ref = np.asarray(self.model.predict(pts[:, None]), float).ravel()
        mine = self.f_vec(pts)
        if not np.allclose(mine, ref, rtol=1e-9, atol=1e-12):
            warnings.warn(
                "gmr_params() disagrees with predict(); using predict() for f(x)",
                RuntimeWarning,
                stacklevel=3,
            )
            self.fast_f = False
            self.fast_logpdf = False
            return
        if self.fast_logpdf:
            xd = mine + np.linspace(-0.2, 0.2, pts.size)
            ref_l = np.asarray(self.model.conditional_logpdf(pts[:, None], xd[:, None]), float).ravel()
            if not np.allclose(self.logpdf_vec(pts, xd), ref_l, rtol=1e-9, atol=1e-9):
                warnings.warn(
                    "gmr_params() disagrees with conditional_logpdf(); using the model's method",
                    RuntimeWarning,
                    stacklevel=3,
                )
                self.fast_logpdf = False

    # -- f(x) ----------------------------------------------------------------
    def f_scalar(self, x: float) -> float:
        """``f(x)`` at one point [m/s]."""
        if not self.fast_f:
            self._x11[0, 0] = x
            return float(self.model.predict(self._x11)[0, 0])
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

    def f_vec(self, x: FloatArray) -> FloatArray:
        """``f(x)`` at many points [m/s], any shape."""
        x = np.asarray(x, float)
        if not self.fast_f:
            return np.asarray(self.model.predict(x.reshape(-1, 1)), float).reshape(x.shape)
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
    def logpdf_scalar(self, x: float, xdot: float) -> float:
        """``log p(xdot | x)`` at one point."""
        if not self.fast_logpdf:
            self._x11[0, 0] = x
            self._xd11[0, 0] = xdot
            return float(np.asarray(self.model.conditional_logpdf(self._x11, self._xd11)).ravel()[0])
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

    def logpdf_vec(self, x: FloatArray, xdot: FloatArray) -> FloatArray:
        """``log p(xdot | x)`` at many points, any (common) shape."""
        x = np.asarray(x, float)
        xdot = np.asarray(xdot, float)
        if not self.fast_logpdf:
            return np.asarray(
                self.model.conditional_logpdf(x.reshape(-1, 1), xdot.reshape(-1, 1)), float
            ).reshape(x.shape)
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


# --------------------------------------------------------------------------
# Results
# --------------------------------------------------------------------------


@dataclass
class TrialResult:
    """One trial through one classifier.

    Attributes:
        classifier: name of the classifier.
        labels: label names, in model order.
        time: time since motion onset of each step [s], (T,).
        proba: per-step probability (the paper's classifier: belief) of each
            label, (T, n_labels).
        label: per-step prediction, (T,), index into ``labels``, -1 = none.
        final_label: prediction after the last step (-1 = exact tie).
        decision_step: step index from which the prediction never changes
            (:func:`lock_in_step`), or the LLR's threshold crossing.
        decision_time: ``time[decision_step]`` [s] since onset.
        f: per-step ``f_i(x)`` [m/s], (T, n_labels) (paper classifier only).
        error: per-step ``e = xdot - sum_i b_i f_i(x)`` [m/s], (T,) (paper only;
            the ``b`` used is the belief *before* the step's update).
        llr: per-step log-likelihood ratio careful vs not careful (LLR only).
        committed: whether the LLR crossed its threshold (LLR only).
    """

    classifier: str
    labels: tuple[str, ...]
    time: FloatArray
    proba: FloatArray
    label: NDArray[np.int8]
    final_label: int
    decision_step: int
    decision_time: float
    f: FloatArray | None = None
    error: FloatArray | None = None
    llr: FloatArray | None = None
    committed: bool | None = None

    @property
    def final_proba(self) -> FloatArray:
        """Per-label probability after the last step, (n_labels,)."""
        return self.proba[-1]

    @property
    def final_label_name(self) -> str | None:
        """Name of the final label, or None on a tie."""
        return None if self.final_label < 0 else self.labels[self.final_label]


@dataclass
class BatchResult:
    """Many trials through one classifier, padded to ``(n_trials, T_max)``.

    Padding (``~mask``) holds NaN in float arrays and -1 in ``label``. Fields
    as in :class:`TrialResult`, with a leading trial axis; ``lengths`` (N,)
    gives each trial's number of steps.
    """

    classifier: str
    labels: tuple[str, ...]
    lengths: NDArray[np.int64]
    mask: NDArray[np.bool_]
    time: FloatArray
    proba: FloatArray
    label: NDArray[np.int8]
    final_label: NDArray[np.int64]
    final_proba: FloatArray
    decision_step: NDArray[np.int64]
    decision_time: FloatArray
    f: FloatArray | None = None
    error: FloatArray | None = None
    llr: FloatArray | None = None
    committed: NDArray[np.bool_] | None = None
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def n_trials(self) -> int:
        """Number of trials."""
        return int(self.lengths.size)

    @property
    def p_careful(self) -> FloatArray:
        """Final probability of ``careful`` per trial, (N,)."""
        return self.final_proba[:, self.labels.index("careful")]

    def trial(self, i: int) -> TrialResult:
        """Trial ``i`` as a :class:`TrialResult` (copies, padding removed)."""
        n = int(self.lengths[i])
        sl = slice(0, n)
        return TrialResult(
            classifier=self.classifier,
            labels=self.labels,
            time=self.time[i, sl].copy(),
            proba=self.proba[i, sl].copy(),
            label=self.label[i, sl].copy(),
            final_label=int(self.final_label[i]),
            decision_step=int(self.decision_step[i]),
            decision_time=float(self.decision_time[i]),
            f=None if self.f is None else self.f[i, sl].copy(),
            error=None if self.error is None else self.error[i, sl].copy(),
            llr=None if self.llr is None else self.llr[i, sl].copy(),
            committed=None if self.committed is None else bool(self.committed[i]),
        )


# --------------------------------------------------------------------------
# Shared helpers
# --------------------------------------------------------------------------


def _pad(
    xs: Sequence[ArrayLike] | FloatArray,
    xdots: Sequence[ArrayLike] | FloatArray,
    times: Sequence[ArrayLike] | FloatArray | None,
    dt: float,
    lengths: ArrayLike | None = None,
) -> tuple[FloatArray, FloatArray, FloatArray, NDArray[np.bool_], NDArray[np.int64]]:
    """Pad ragged trials to ``(N, T_max)``; return x, xdot, time since onset, mask, lengths.

    ``xs``/``xdots``: a sequence of 1-D arrays, or 2-D arrays ``(N, T_max)``
    with ``lengths`` (default: all ``T_max``). ``times``: per-step timestamps
    [s] in the same layout (only differences from the trial's first sample are
    used), or None for ``k * dt``. Padding is filled with 0 (x, xdot) and NaN
    (time).
    """
    if isinstance(xs, np.ndarray) and xs.ndim == 2:
        n, tmax = xs.shape
        lens = np.full(n, tmax, np.int64) if lengths is None else np.asarray(lengths, np.int64)
        xs_l = [xs[i, : lens[i]] for i in range(n)]
        xd_l = [np.asarray(xdots)[i, : lens[i]] for i in range(n)]
        t_l = None if times is None else [np.asarray(times)[i, : lens[i]] for i in range(n)]
    else:
        xs_l = [np.asarray(a, float).ravel() for a in xs]
        xd_l = [np.asarray(a, float).ravel() for a in xdots]
        t_l = None if times is None else [np.asarray(a, float).ravel() for a in times]
        lens = np.array([a.size for a in xs_l], np.int64)
    n = len(xs_l)
    if len(xd_l) != n or (t_l is not None and len(t_l) != n):
        raise ValueError("xs, xdots (and times) must hold the same number of trials")
    if n == 0:
        raise ValueError("no trials")
    if np.any(lens < 1):
        raise ValueError("every trial needs at least one sample")
    tmax = int(lens.max())
    X = np.zeros((n, tmax))
    XD = np.zeros((n, tmax))
    TT = np.full((n, tmax), np.nan)
    mask = np.arange(tmax)[None, :] < lens[:, None]
    for i in range(n):
        L = int(lens[i])
        if xd_l[i].size != L or (t_l is not None and t_l[i].size != L):
            raise ValueError(f"trial {i}: x, xdot (and t) must have equal lengths")
        X[i, :L] = xs_l[i]
        XD[i, :L] = xd_l[i]
        TT[i, :L] = (t_l[i] - t_l[i][0]) if t_l is not None else np.arange(L) * dt
    if not (np.all(np.isfinite(X[mask])) and np.all(np.isfinite(XD[mask]))):
        raise ValueError("x and xdot must be finite (gaps are handled in kinematics)")
    return X, XD, TT, mask, lens


def leader_labels(proba: FloatArray) -> NDArray[np.int8]:
    """Per-step leading label: argmax over the last axis, -1 on an exact tie or NaN.

    Args:
        proba: (..., n_labels) beliefs or probabilities.
    """
    proba = np.asarray(proba, float)
    am = np.argmax(np.nan_to_num(proba, nan=-np.inf), axis=-1)
    mx = np.take_along_axis(proba, am[..., None], axis=-1)
    ties = np.sum(proba == mx, axis=-1) > 1
    out = am.astype(np.int8)
    out[ties | np.isnan(mx[..., 0])] = -1
    return out


def lock_in_step(labels: ArrayLike, lengths: ArrayLike | None = None) -> NDArray[np.int64]:
    """First step after which the per-step label never changes (0-based).

    ``s`` is the smallest index with ``labels[t] == labels[L-1]`` for every
    ``s <= t < L``. A leader sequence ``[-1, 1, 0, 0, 1, 1]`` gives 4; a
    constant one gives 0. Steps labelled -1 (no leader) count as a different
    label, so a trial that ends in a tie locks in at its last run of ties.

    Args:
        labels: per-step labels, (T,) or (N, T_max).
        lengths: (N,) steps per trial (default: all of T_max).

    Returns:
        (N,) int64 (or a 0-d array for 1-D input).
    """
    lab = np.asarray(labels)
    one = lab.ndim == 1
    lab = np.atleast_2d(lab)
    n, tmax = lab.shape
    lens = np.full(n, tmax, np.int64) if lengths is None else np.asarray(lengths, np.int64)
    final = lab[np.arange(n), lens - 1]
    valid = np.arange(tmax)[None, :] < lens[:, None]
    diff = (lab != final[:, None]) & valid
    anyd = diff.any(axis=1)
    last = tmax - 1 - np.argmax(diff[:, ::-1], axis=1)
    out = np.where(anyd, last + 1, 0).astype(np.int64)
    return out[0] if one else out


def _finish(
    name: str,
    labels: tuple[str, ...],
    proba: FloatArray,
    label: NDArray[np.int8],
    TT: FloatArray,
    mask: NDArray[np.bool_],
    lens: NDArray[np.int64],
    decision_step: NDArray[np.int64] | None = None,
    **extras: Any,
) -> BatchResult:
    """Assemble a :class:`BatchResult`; pad with NaN / -1; decisions by lock-in if not given."""
    n = lens.size
    proba = np.where(mask[..., None], proba, np.nan)
    label = np.where(mask, label, -1).astype(np.int8)
    last = lens - 1
    rows = np.arange(n)
    ds = lock_in_step(label, lens) if decision_step is None else decision_step
    return BatchResult(
        classifier=name,
        labels=tuple(labels),
        lengths=lens,
        mask=mask,
        time=TT,
        proba=proba,
        label=label,
        final_label=label[rows, last].astype(np.int64),
        final_proba=proba[rows, last].copy(),
        decision_step=ds.astype(np.int64),
        decision_time=TT[rows, ds],
        **extras,
    )


def wta_update(bhat: Sequence[float], b: Sequence[float]) -> list[float]:
    """Winner-take-all on raw belief updates (reference implementation, pure Python).

    The rule (see :class:`PaperClassifier`): winner ``w = argmax_i bhat_i``
    (first on ties); centre ``u_i = bhat_i - mean(bhat)``; for ``i != w``:
    ``u_i = min(u_i, 0)``, and ``u_i = 0`` if ``b_i <= 0`` (an exhausted belief
    gives nothing); ``u_w = -sum_{i != w} u_i``. So ``sum u = 0`` and only the
    winner rises.
    """
    n = len(bhat)
    w = 0
    for i in range(1, n):
        if bhat[i] > bhat[w]:
            w = i
    s = 0.0
    for i in range(n):
        s = s + bhat[i]
    mean = s / n
    u = [0.0] * n
    tot = 0.0
    for i in range(n):
        if i == w:
            continue
        ui = bhat[i] - mean
        if ui > 0.0 or (b[i] <= 0.0 and ui < 0.0):
            ui = 0.0
        u[i] = ui
        tot = tot + ui
    u[w] = -tot
    return u


# --------------------------------------------------------------------------
# The paper's classifier
# --------------------------------------------------------------------------


class PaperClassifier:
    """Belief adaptation of Duarte et al. 2020, Eq. 3 (after Khoramshahi and Billard 2019).

    State: beliefs ``b = (b_not_careful, b_careful)``, initially ``b0``
    (default uniform, (0.5, 0.5)). At each step, given ``x`` [m], ``xdot``
    [m/s], with ``b`` the belief before the update::

        f_i     = f_i(x)                                       [m/s]
        xdot_d  = sum_i b_i f_i                                [m/s]
        e       = xdot - xdot_d                                [m/s]
        bhat_i  = eps * (e * f_i + (b_i - 0.5) * f_i**2)       [1/s]

    Winner-take-all (WTA), as implemented by :func:`wta_update`::

        w       = argmax_i bhat_i            (first index on an exact tie)
        u_i     = bhat_i - (1/n) sum_j bhat_j                      (centring)
        u_i     = 0  if i != w and (u_i > 0 or (b_i <= 0 and u_i < 0))
        u_w     = - sum_{i != w} u_i         (sum u = 0; only the winner rises)

    then ``b_i <- clip(b_i + u_i * dt, 0, 1)`` and ``b <- b / sum(b)``.

    For the two labels used here the WTA reduces to plain centring,
    ``u_careful = -u_not_careful = (bhat_careful - bhat_not_careful) / 2``
    (up to rounding: computed as ``-(bhat_loser - mean)``); the other clauses
    matter only for more than two models or an exhausted loser. "The winner" is
    the label with the largest raw update, not the label with the largest
    belief: the belief leader is favoured through the ``(b_i - 0.5) f_i^2``
    term of ``bhat``, which makes Eq. 3 lock in early (see
    :func:`decision_step_distribution`).

    Args:
        models: one :class:`DSModel` per label, in ``labels`` order.
        eps: adaptation rate ``eps`` [s/m^2] (config ``classifier.eps``).
        dt: step [s] (config ``classifier.dt``).
        labels: label names, default ``("not_careful", "careful")``.
        b0: initial beliefs, default uniform.
    """

    name = "paper_eq3"

    def __init__(
        self,
        models: Sequence[DSModel],
        eps: float,
        dt: float,
        labels: Sequence[str] = LABELS,
        b0: Sequence[float] | None = None,
    ) -> None:
        if len(models) != len(labels) or len(models) < 2:
            raise ValueError("need one model per label, at least two")
        if not (eps > 0 and dt > 0):
            raise ValueError("eps and dt must be positive")
        self.models = list(models)
        self.labels = tuple(labels)
        self.eps = float(eps)
        self.dt = float(dt)
        self.n = len(models)
        self._evals = [_ModelEval(m) for m in self.models]
        b0 = [1.0 / self.n] * self.n if b0 is None else [float(v) for v in b0]
        if len(b0) != self.n or abs(sum(b0) - 1.0) > 1e-12 or min(b0) < 0:
            raise ValueError("b0 must be n non-negative beliefs summing to 1")
        self.b0 = b0
        self._fs = [ev.f_scalar for ev in self._evals]
        self._rng = range(self.n)
        self._out = np.empty(self.n)
        self._f_out = np.empty(self.n)
        self.reset()

    # -- streaming -------------------------------------------------------------
    def reset(self) -> None:
        """Back to the initial beliefs, before the first step."""
        self._b = list(self.b0)
        self._f = [0.0] * self.n
        self._bh = [0.0] * self.n
        self._u = [0.0] * self.n
        self.error = math.nan
        self.n_steps = 0
        self._out[:] = self._b

    @property
    def beliefs(self) -> FloatArray:
        """Current beliefs (n,) (a buffer overwritten by the next step)."""
        return self._out

    @property
    def f(self) -> FloatArray:
        """``f_i(x)`` of the last step [m/s], (n,) (a buffer, overwritten)."""
        self._f_out[:] = self._f
        return self._f_out

    def step(self, x: float, xdot: float) -> FloatArray:
        """One update with the sample ``(x [m], xdot [m/s])``; returns the beliefs.

        The returned array is an internal buffer, overwritten by the next step
        (copy it to keep it). The step's ``f_i(x)`` and ``e`` are available as
        :attr:`f` and :attr:`error`.
        """
        b, f, bh, u, rng = self._b, self._f, self._bh, self._u, self._rng
        fs = self._fs
        eps, dt, n = self.eps, self.dt, self.n
        xd = 0.0
        for i in rng:
            fi = fs[i](x)
            f[i] = fi
            xd = xd + b[i] * fi
        e = xdot - xd
        self.error = e
        # Raw updates and the winner.
        w = 0
        s = 0.0
        for i in rng:
            fi = f[i]
            v = eps * (e * fi + (b[i] - 0.5) * fi * fi)
            bh[i] = v
            s = s + v
            if v > bh[w]:
                w = i
        mean = s / n
        tot = 0.0
        for i in rng:
            if i == w:
                continue
            ui = bh[i] - mean
            if ui > 0.0 or (b[i] <= 0.0 and ui < 0.0):
                ui = 0.0
            u[i] = ui
            tot = tot + ui
        u[w] = -tot
        s = 0.0
        for i in rng:
            v = b[i] + u[i] * dt
            if v < 0.0:
                v = 0.0
            elif v > 1.0:
                v = 1.0
            b[i] = v
            s = s + v
        out = self._out
        for i in rng:
            v = b[i] / s
            b[i] = v
            out[i] = v
        self.n_steps += 1
        return out

    def run_trial(self, x: ArrayLike, xdot: ArrayLike, t: ArrayLike | None = None) -> TrialResult:
        """One trial through the streaming face (``reset`` then ``step`` per sample)."""
        x = np.asarray(x, float).ravel()
        xdot = np.asarray(xdot, float).ravel()
        T = x.size
        P = np.empty((T, self.n))
        F = np.empty((T, self.n))
        E = np.empty(T)
        self.reset()
        for k in range(T):
            P[k] = self.step(float(x[k]), float(xdot[k]))
            F[k] = self._f
            E[k] = self.error
        _, _, TT, mask, lens = _pad([x], [xdot], None if t is None else [t], self.dt)
        res = _finish(self.name, self.labels, P[None], leader_labels(P)[None], TT, mask, lens,
                      f=F[None], error=E[None])
        return res.trial(0)

    # -- batch -----------------------------------------------------------------
    def replay_batch(
        self,
        xs: Sequence[ArrayLike] | FloatArray,
        xdots: Sequence[ArrayLike] | FloatArray,
        times: Sequence[ArrayLike] | FloatArray | None = None,
        lengths: ArrayLike | None = None,
    ) -> BatchResult:
        """Replay many trials at once, vectorised over trials.

        Same floating-point operations, in the same order, as :meth:`step`
        (``f_i(x)`` is evaluated for all samples up front, since it does not
        depend on the beliefs). Results equal the streaming face's to ~1e-15;
        bitwise where ``np.exp`` and ``math.exp`` agree.

        Args:
            xs, xdots: per-trial x [m] and xdot [m/s]: a sequence of 1-D arrays,
                or 2-D ``(N, T_max)`` with ``lengths``.
            times: per-trial timestamps [s] (default ``k * dt``); decision times
                are measured from each trial's first sample (motion onset).
            lengths: steps per trial for 2-D input.
        """
        X, XD, TT, mask, lens = _pad(xs, xdots, times, self.dt, lengths)
        N, Tm = X.shape
        n, eps, dt = self.n, self.eps, self.dt
        F = np.stack([ev.f_vec(X) for ev in self._evals], axis=-1)  # (N, Tm, n)
        F = np.ascontiguousarray(F.transpose(1, 2, 0))  # (Tm, n, N)
        P = np.empty((Tm, n, N))
        E = np.empty((Tm, N))
        M = np.ascontiguousarray(mask.T)
        XDT = np.ascontiguousarray(XD.T)
        if n == 2:
            P = self._batch2(F, XDT, M)
            return self._batch_result(P, F, _errors_from_beliefs(F, P, XDT, self.b0), TT, mask, lens)
        b = [np.full(N, v) for v in self.b0]
        for k in range(Tm):
            f = F[k]
            xd = np.zeros(N)
            for i in range(n):
                xd = xd + b[i] * f[i]
            e = XDT[k] - xd
            E[k] = e
            bh = [eps * (e * f[i] + (b[i] - 0.5) * f[i] * f[i]) for i in range(n)]
            s = np.zeros(N)
            for i in range(n):
                s = s + bh[i]
            mean = s / n
            w = np.argmax(np.stack(bh), axis=0)
            tot = np.zeros(N)
            u = [None] * n
            for i in range(n):
                ui = bh[i] - mean
                ui = np.where((ui > 0.0) | ((b[i] <= 0.0) & (ui < 0.0)), 0.0, ui)
                ui = np.where(w == i, 0.0, ui)
                u[i] = ui
                tot = tot + ui
            s = np.zeros(N)
            nb = []
            for i in range(n):
                ui = np.where(w == i, -tot, u[i])
                v = np.clip(b[i] + ui * dt, 0.0, 1.0)
                nb.append(v)
                s = s + v
            m = M[k]
            for i in range(n):
                b[i] = np.where(m, nb[i] / s, b[i])
                P[k, i] = b[i]
        return self._batch_result(P, F, E, TT, mask, lens)

    def _batch_result(self, P, F, E, TT, mask, lens) -> BatchResult:
        """(Tm, n, N) beliefs and f, (Tm, N) errors -> :class:`BatchResult`."""
        P = P.transpose(2, 0, 1)
        Fo = F.transpose(2, 0, 1)
        Eo = E.T
        return _finish(
            self.name, self.labels, P, leader_labels(P), TT, mask, lens,
            f=np.where(mask[..., None], Fo, np.nan), error=np.where(mask, Eo, np.nan),
        )

    def _batch2(self, F: FloatArray, XDT: FloatArray, M: NDArray[np.bool_]) -> FloatArray:
        """Two-label batch recursion with preallocated buffers; returns beliefs (Tm, 2, N).

        Performs, per element, exactly the operations of :meth:`step` for
        n = 2 (where ``0.0 + a`` is ``a``): ``xd = b0 f0 + b1 f1``;
        ``e = xdot - xd``; ``bhat_i``; ``mean = (bhat0 + bhat1) / 2``; winner 1
        iff ``bhat1 > bhat0``; loser's ``u = bhat_lo - mean`` (zeroed if > 0, or
        if < 0 with ``b_lo <= 0``); winner's ``-u``; clip; divide by the sum.
        """
        Tm, _, N = F.shape
        eps, dt = self.eps, self.dt
        P = np.empty((Tm, 2, N))
        b0 = np.full(N, self.b0[0])
        b1 = np.full(N, self.b0[1])
        full = M.all(axis=1)
        xd, e, t0, t1, bh0, bh1, mean, uo, bo, c = (np.empty(N) for _ in range(10))
        w1 = np.empty(N, bool)
        z = np.empty(N, bool)
        z2 = np.empty(N, bool)
        for k in range(Tm):
            f0 = F[k, 0]
            f1 = F[k, 1]
            np.multiply(b0, f0, out=xd)
            np.multiply(b1, f1, out=t0)
            np.add(xd, t0, out=xd)
            np.subtract(XDT[k], xd, out=e)
            # bhat_i = eps * (e * f_i + (b_i - 0.5) * f_i * f_i)
            np.multiply(e, f0, out=t0)
            np.subtract(b0, 0.5, out=t1)
            np.multiply(t1, f0, out=t1)
            np.multiply(t1, f0, out=t1)
            np.add(t0, t1, out=t0)
            np.multiply(eps, t0, out=bh0)
            np.multiply(e, f1, out=t0)
            np.subtract(b1, 0.5, out=t1)
            np.multiply(t1, f1, out=t1)
            np.multiply(t1, f1, out=t1)
            np.add(t0, t1, out=t0)
            np.multiply(eps, t0, out=bh1)
            np.add(bh0, bh1, out=mean)
            np.divide(mean, 2, out=mean)
            np.greater(bh1, bh0, out=w1)
            # loser's centred update
            np.copyto(uo, bh1)
            np.copyto(uo, bh0, where=w1)
            np.subtract(uo, mean, out=uo)
            np.copyto(bo, b1)
            np.copyto(bo, b0, where=w1)
            np.greater(uo, 0.0, out=z)
            np.less_equal(bo, 0.0, out=z2)
            np.logical_or(z, z2 & (uo < 0.0), out=z)
            uo[z] = 0.0
            # u0 = uo if winner is 1 else -uo; u1 the other way round.
            np.negative(uo, out=c)
            np.copyto(t0, c)
            np.copyto(t0, uo, where=w1)  # u0
            np.copyto(t1, uo)
            np.copyto(t1, c, where=w1)  # u1
            np.multiply(t0, dt, out=t0)
            np.add(b0, t0, out=t0)
            np.multiply(t1, dt, out=t1)
            np.add(b1, t1, out=t1)
            np.maximum(t0, 0.0, out=t0)
            np.minimum(t0, 1.0, out=t0)
            np.maximum(t1, 0.0, out=t1)
            np.minimum(t1, 1.0, out=t1)
            np.add(t0, t1, out=c)
            if full[k]:
                np.divide(t0, c, out=b0)
                np.divide(t1, c, out=b1)
            else:
                m = M[k]
                np.divide(t0, c, out=b0, where=m)
                np.divide(t1, c, out=b1, where=m)
            P[k, 0] = b0
            P[k, 1] = b1
        return P


# --------------------------------------------------------------------------
# Sequential likelihood ratio
# --------------------------------------------------------------------------


def ess_weight(rate_hz: float, correlation_time_s: float = DEFAULT_CORRELATION_TIME_S) -> float:
    """Per-step weight ``1 / max(1, rate_hz * correlation_time_s)`` for summed log-likelihoods.

    Samples closer than about ``correlation_time_s`` [s] are treated as one
    observation: at 120 Hz with 0.1 s, twelve samples count as one (weight
    1/12). Summing weighted log-likelihood ratios is then a tempered
    (composite-likelihood) ratio with the effective sample size of the trial.
    """
    return 1.0 / max(1.0, float(rate_hz) * float(correlation_time_s))


class SequentialLLRClassifier:
    """Accumulated, weighted log-likelihood ratio of ``xdot`` given ``x``.

    ``LLR_t = log(prior / (1 - prior)) + weight * sum_{s <= t} [log p_c(xdot_s | x_s) - log p_nc(xdot_s | x_s)]``
    with ``p_c``, ``p_nc`` the careful / not-careful models' conditional
    densities (``conditional_logpdf``). ``P(careful)_t = sigmoid(LLR_t)``.

    Decision (a sequential test): the first step with ``|LLR_t| >= threshold``
    commits to ``careful`` (LLR > 0) or ``not_careful``; that step is the
    decision step and the per-step label stays at the committed one. A trial
    that never crosses is decided at its last step by the sign of the LLR. Per
    step before commitment, the label is the current sign (-1 at exactly 0).
    After commitment the probability keeps accumulating (for calibration).

    Args:
        models: (not_careful, careful) models (label order).
        threshold: on ``|LLR|`` (config ``classifier.llr_threshold``; 4.6 =
            log 99, i.e. P >= 0.99).
        prior: prior P(careful).
        dt: step [s], for decision times when trials carry no timestamps.
        weight: per-step weight on the log-likelihood ratio; default
            ``ess_weight(1/dt, correlation_time_s)``.
        correlation_time_s: see :func:`ess_weight` and
            :data:`DEFAULT_CORRELATION_TIME_S` (not chosen on any data).
        labels: label names.
    """

    name = "sequential_llr"

    def __init__(
        self,
        models: Sequence[DSModel],
        threshold: float,
        prior: float = 0.5,
        dt: float = 1.0 / 120.0,
        weight: float | None = None,
        correlation_time_s: float = DEFAULT_CORRELATION_TIME_S,
        labels: Sequence[str] = LABELS,
    ) -> None:
        if len(models) != 2 or len(labels) != 2:
            raise ValueError("the LLR classifier takes exactly two models")
        if not 0.0 < prior < 1.0:
            raise ValueError("prior must be in (0, 1)")
        if threshold <= 0:
            raise ValueError("threshold must be positive")
        self.models = list(models)
        self.labels = tuple(labels)
        self.threshold = float(threshold)
        self.prior = float(prior)
        self.dt = float(dt)
        self.correlation_time_s = float(correlation_time_s)
        self.weight = ess_weight(1.0 / self.dt, correlation_time_s) if weight is None else float(weight)
        self._evals = [_ModelEval(m) for m in self.models]
        self._lp_nc = self._evals[0].logpdf_scalar
        self._lp_c = self._evals[1].logpdf_scalar
        self.llr0 = math.log(self.prior) - math.log1p(-self.prior)
        self._out = np.empty(2)
        self.reset()

    def reset(self) -> None:
        """Back to the prior, before the first step."""
        self.llr = self.llr0
        self.committed_label = -1
        self.decision_step = -1
        self.n_steps = 0
        self._set_out()

    def _set_out(self) -> None:
        p = _sigmoid(self.llr)
        self._out[0] = 1.0 - p
        self._out[1] = p

    @property
    def beliefs(self) -> FloatArray:
        """Current (P(not_careful), P(careful)), a buffer overwritten by the next step."""
        return self._out

    @property
    def label(self) -> int:
        """Committed label, else the current sign of the LLR (-1 at 0)."""
        if self.committed_label >= 0:
            return self.committed_label
        return 1 if self.llr > 0 else (0 if self.llr < 0 else -1)

    def step(self, x: float, xdot: float) -> FloatArray:
        """One sample ``(x [m], xdot [m/s])``; returns (P(not_careful), P(careful)) (a buffer)."""
        inc = self.weight * (self._lp_c(x, xdot) - self._lp_nc(x, xdot))
        llr = self.llr + inc
        self.llr = llr
        if self.committed_label < 0 and abs(llr) >= self.threshold:
            self.committed_label = 1 if llr > 0 else 0
            self.decision_step = self.n_steps
        self.n_steps += 1
        p = _sigmoid(llr)
        out = self._out
        out[0] = 1.0 - p
        out[1] = p
        return out

    def run_trial(self, x: ArrayLike, xdot: ArrayLike, t: ArrayLike | None = None) -> TrialResult:
        """One trial through the streaming face."""
        x = np.asarray(x, float).ravel()
        xdot = np.asarray(xdot, float).ravel()
        T = x.size
        P = np.empty((T, 2))
        LL = np.empty(T)
        lab = np.empty(T, np.int8)
        self.reset()
        for k in range(T):
            P[k] = self.step(float(x[k]), float(xdot[k]))
            LL[k] = self.llr
            lab[k] = self.label
        _, _, TT, mask, lens = _pad([x], [xdot], None if t is None else [t], self.dt)
        committed = self.committed_label >= 0
        ds = np.array([self.decision_step if committed else T - 1])
        res = _finish(self.name, self.labels, P[None], lab[None], TT, mask, lens, decision_step=ds,
                      llr=LL[None], committed=np.array([committed]))
        return res.trial(0)

    def replay_batch(
        self,
        xs: Sequence[ArrayLike] | FloatArray,
        xdots: Sequence[ArrayLike] | FloatArray,
        times: Sequence[ArrayLike] | FloatArray | None = None,
        lengths: ArrayLike | None = None,
    ) -> BatchResult:
        """Replay many trials at once (arguments as :meth:`PaperClassifier.replay_batch`)."""
        X, XD, TT, mask, lens = _pad(xs, xdots, times, self.dt, lengths)
        N, Tm = X.shape
        inc = self.weight * (self._evals[1].logpdf_vec(X, XD) - self._evals[0].logpdf_vec(X, XD))
        inc = np.where(mask, inc, 0.0)
        inc[:, 0] = self.llr0 + inc[:, 0]
        LL = np.cumsum(inc, axis=1)
        p = _sigmoid_vec(LL)
        P = np.stack([1.0 - p, p], axis=-1)
        cross = (np.abs(LL) >= self.threshold) & mask
        committed = cross.any(axis=1)
        first = np.argmax(cross, axis=1)
        ds = np.where(committed, first, lens - 1).astype(np.int64)
        sign = np.where(LL > 0, 1, np.where(LL < 0, 0, -1)).astype(np.int8)
        clab = sign[np.arange(N), first]
        after = np.arange(Tm)[None, :] >= first[:, None]
        lab = np.where(committed[:, None] & after, clab[:, None], sign).astype(np.int8)
        return _finish(self.name, self.labels, P, lab, TT, mask, lens, decision_step=ds,
                       llr=np.where(mask, LL, np.nan), committed=committed)


def _errors_from_beliefs(F: FloatArray, P: FloatArray, XDT: FloatArray, b0: Sequence[float]) -> FloatArray:
    """Per-step error ``e_k = xdot_k - sum_i b_i(k-1) f_i(x_k)`` from beliefs (Tm, n, N) [m/s].

    Same operations as the recursion (``b(-1) = b0``); used by the batch path.
    """
    Tm, n, N = F.shape
    prev = np.empty_like(P)
    prev[0] = np.asarray(b0, float)[:, None]
    prev[1:] = P[:-1]
    xd = prev[:, 0] * F[:, 0]
    for i in range(1, n):
        xd = xd + prev[:, i] * F[:, i]
    return XDT - xd


def _sigmoid(z: float) -> float:
    """Numerically safe logistic function."""
    if z >= 0:
        return 1.0 / (1.0 + math.exp(-z))
    ez = math.exp(z)
    return ez / (1.0 + ez)


def _sigmoid_vec(z: FloatArray) -> FloatArray:
    """Vectorised :func:`_sigmoid` (same operations)."""
    z = np.asarray(z, float)
    with np.errstate(over="ignore"):
        pos = 1.0 / (1.0 + np.exp(-np.where(z >= 0, z, 0.0)))
        ez = np.exp(np.where(z < 0, z, 0.0))
        neg = ez / (1.0 + ez)
    return np.where(z >= 0, pos, neg)


def replay_batch(
    classifier: PaperClassifier | SequentialLLRClassifier | PrefixFeatureBaseline,
    xs: Sequence[ArrayLike] | FloatArray,
    xdots: Sequence[ArrayLike] | FloatArray,
    times: Sequence[ArrayLike] | FloatArray | None = None,
    lengths: ArrayLike | None = None,
) -> BatchResult:
    """``classifier.replay_batch(xs, xdots, times, lengths)``: any classifier, same trials."""
    return classifier.replay_batch(xs, xdots, times, lengths)


# --------------------------------------------------------------------------
# Prefix-feature baseline
# --------------------------------------------------------------------------

#: Names of the columns of :func:`prefix_features`.
PREFIX_FEATURES: tuple[str, ...] = (
    "mean_speed", "max_speed", "time_since_onset", "distance_covered", "x", "xdot",
)


def prefix_features(x: ArrayLike, xdot: ArrayLike, t: ArrayLike) -> FloatArray:
    """Features of the motion observed up to each step, (T, 6).

    Columns (:data:`PREFIX_FEATURES`): mean and max of ``|xdot|`` over samples
    ``0..k`` [m/s], time since onset ``t_k - t_0`` [s], distance covered
    ``x_0 - x_k`` [m], current ``x_k`` [m], current ``xdot_k`` [m/s]. Row ``k``
    uses only samples ``0..k``.
    """
    x = np.asarray(x, float).ravel()
    xdot = np.asarray(xdot, float).ravel()
    t = np.asarray(t, float).ravel()
    sp = np.abs(xdot)
    cnt = np.arange(1, x.size + 1)
    return np.column_stack([
        np.cumsum(sp) / cnt, np.maximum.accumulate(sp), t - t[0], x[0] - x, x, xdot,
    ])


def _label_index(y: ArrayLike, labels: tuple[str, ...]) -> NDArray[np.int64]:
    """Labels as indices into ``labels`` (accepts names or indices)."""
    arr = np.asarray(y)
    if arr.dtype.kind in "USO":
        return np.array([labels.index(str(v)) for v in arr], np.int64)
    return arr.astype(np.int64)


class PrefixFeatureBaseline(BaseEstimator):
    """Logistic regression on :func:`prefix_features` of the motion so far.

    Trained on every training trial's prefixes at ``step_s`` steps from onset
    (0, 0.1, 0.2 s ... up to the trial's end; each prefix is one row with its
    trial's label); predicts ``P(label)`` at every step of a trial from the
    prefix up to that step.

    Args:
        C: inverse regularisation strength of the logistic regression.
        step_s: spacing of training prefixes [s].
        dt: step [s] for trials without timestamps.
        max_iter: solver iterations.
        labels: label names (index order of the probabilities).

    Attributes (after fit):
        pipeline_: the fitted ``StandardScaler -> LogisticRegression``.
        classes_: label indices (0, 1).
        n_features_in_: 6.
        n_training_rows_: number of prefix rows used.
    """

    name = "prefix_logreg"

    def __init__(
        self,
        C: float = 1.0,
        step_s: float = 0.1,
        dt: float = 1.0 / 120.0,
        max_iter: int = 1000,
        labels: tuple[str, ...] = LABELS,
    ) -> None:
        self.C = C
        self.step_s = step_s
        self.dt = dt
        self.max_iter = max_iter
        self.labels = labels

    def _rows(self, TT: FloatArray, L: int) -> NDArray[np.int64]:
        tt = TT[:L]
        grid = np.arange(0.0, tt[-1] + 1e-9, self.step_s)
        idx = np.searchsorted(tt, grid - 1e-9, side="left")
        return np.unique(idx[idx < L])

    def fit(
        self,
        xs: Sequence[ArrayLike] | FloatArray,
        xdots: Sequence[ArrayLike] | FloatArray,
        y: ArrayLike,
        times: Sequence[ArrayLike] | FloatArray | None = None,
        lengths: ArrayLike | None = None,
    ) -> PrefixFeatureBaseline:
        """Fit on training trials (x [m], xdot [m/s], per-trial label ``y``)."""
        X, XD, TT, mask, lens = _pad(xs, xdots, times, self.dt, lengths)
        yi = _label_index(y, tuple(self.labels))
        if yi.size != lens.size:
            raise ValueError("one label per trial")
        feats, ys = [], []
        for i in range(lens.size):
            L = int(lens[i])
            Fi = prefix_features(X[i, :L], XD[i, :L], TT[i, :L])
            r = self._rows(TT[i], L)
            feats.append(Fi[r])
            ys.append(np.full(r.size, yi[i]))
        F = np.concatenate(feats)
        Y = np.concatenate(ys)
        self.pipeline_ = Pipeline([
            ("scale", StandardScaler()),
            ("logreg", LogisticRegression(C=self.C, max_iter=self.max_iter)),
        ]).fit(F, Y)
        self.classes_ = self.pipeline_.classes_
        self.n_features_in_ = F.shape[1]
        self.n_training_rows_ = int(F.shape[0])
        return self

    def predict_proba_trial(self, x: ArrayLike, xdot: ArrayLike, t: ArrayLike | None = None) -> FloatArray:
        """Per-step ``P(label)`` for one trial, (T, n_labels), columns in label order."""
        check_is_fitted(self, "pipeline_")
        x = np.asarray(x, float).ravel()
        t = np.arange(x.size) * self.dt if t is None else np.asarray(t, float)
        pr = self.pipeline_.predict_proba(prefix_features(x, xdot, t))
        out = np.zeros((x.size, len(self.labels)))
        out[:, self.classes_.astype(int)] = pr
        return out

    def replay_batch(
        self,
        xs: Sequence[ArrayLike] | FloatArray,
        xdots: Sequence[ArrayLike] | FloatArray,
        times: Sequence[ArrayLike] | FloatArray | None = None,
        lengths: ArrayLike | None = None,
    ) -> BatchResult:
        """Per-step probabilities for many trials; decision step by :func:`lock_in_step`."""
        check_is_fitted(self, "pipeline_")
        X, XD, TT, mask, lens = _pad(xs, xdots, times, self.dt, lengths)
        N, Tm = X.shape
        P = np.full((N, Tm, len(self.labels)), np.nan)
        for i in range(N):
            L = int(lens[i])
            P[i, :L] = self.predict_proba_trial(X[i, :L], XD[i, :L], TT[i, :L])
        return _finish(self.name, tuple(self.labels), P, leader_labels(P), TT, mask, lens)


# --------------------------------------------------------------------------
# Evaluation
# --------------------------------------------------------------------------


def decision_step_distribution(
    result: BatchResult,
    within: Sequence[int] = (1, 2, 3, 5, 10, 20, 40),
    at_steps: Sequence[int] = (0, 1, 2, 4, 9, 19, 39),
    max_hist: int = 60,
) -> dict[str, Any]:
    """How early a classifier commits: the distribution of decision steps.

    Returns a dict:
        ``n``; ``quantiles`` of the decision step (min, p10, p25, median, p75,
        p90, max) and ``mean``; ``decision_time_s`` quantiles (same keys);
        ``frac_within``: {k: fraction of trials decided at a step < k};
        ``frac_leader_is_final_at``: {k: fraction of trials (at least k+1
        steps long) whose label at step k already equals the final label};
        ``n_leader_changes``: mean number of changes of the per-step label;
        ``hist``: counts of decision steps 0..max_hist-1, then one bin for
        ``>= max_hist``.
    """
    ds = result.decision_step.astype(float)
    qk = {"min": 0, "p10": 10, "p25": 25, "median": 50, "p75": 75, "p90": 90, "max": 100}
    dt_ = result.decision_time
    lab = result.label
    rows = np.arange(result.n_trials)
    fin = result.final_label
    at = {}
    for k in at_steps:
        ok = result.lengths > k
        at[int(k)] = float(np.mean(lab[ok, k] == fin[ok])) if ok.any() else math.nan
    changes = ((lab[:, 1:] != lab[:, :-1]) & result.mask[:, 1:]).sum(axis=1)
    hist = np.bincount(np.minimum(result.decision_step, max_hist), minlength=max_hist + 1)
    del rows
    return {
        "classifier": result.classifier,
        "n": result.n_trials,
        "mean": float(ds.mean()),
        "quantiles": {k: float(np.percentile(ds, q)) for k, q in qk.items()},
        "decision_time_s": {k: float(np.percentile(dt_, q)) for k, q in qk.items()},
        "frac_within": {int(k): float(np.mean(result.decision_step < k)) for k in within},
        "frac_leader_is_final_at": at,
        "n_leader_changes": float(changes.mean()),
        "hist": hist.tolist(),
    }


@dataclass
class AnticipationCurve:
    """Accuracy against observed time since onset.

    Attributes:
        times: observed times [s], (M,).
        accuracy: classifier name -> (M,) fraction of trials whose prediction
            from data up to ``t`` equals the true label.
        n_still_moving: (M,) trials with at least one sample after ``t``.
        n_trials: number of trials.
    """

    times: FloatArray
    accuracy: dict[str, FloatArray]
    n_still_moving: NDArray[np.int64]
    n_trials: int

    def rows(self) -> list[dict[str, float]]:
        """As table rows: ``{"t_s", "n_still_moving", <classifier>: accuracy, ...}``."""
        out = []
        for j, t in enumerate(self.times):
            r: dict[str, float] = {"t_s": float(t), "n_still_moving": int(self.n_still_moving[j])}
            for k, v in self.accuracy.items():
                r[k] = float(v[j])
            out.append(r)
        return out


def anticipation_curve(
    results: Mapping[str, BatchResult],
    true_labels: ArrayLike,
    times: ArrayLike | None = None,
    step_s: float = 0.1,
) -> AnticipationCurve:
    """Accuracy vs observed time, every classifier on the same trials.

    At time ``t`` [s] since onset, a trial's prediction is its per-step label at
    the last sample with ``time <= t`` (1e-9 s tolerance), i.e. using only data
    up to ``t``. A trial that ended before ``t`` keeps its final prediction
    (the decision the robot would act on). A label of -1 (no leader) counts as
    wrong.

    Args:
        results: name -> :class:`BatchResult` on the same trials (same lengths).
        true_labels: (N,) label names or indices.
        times: observed times [s]; default ``0, step_s, ...`` up to the longest
            trial.
        step_s: grid spacing when ``times`` is None [s].
    """
    if not results:
        raise ValueError("no results")
    first = next(iter(results.values()))
    lens = first.lengths
    for k, r in results.items():
        if not np.array_equal(r.lengths, lens):
            raise ValueError(f"{k}: results must be on the same trials")
    y = _label_index(true_labels, first.labels)
    TT = first.time
    if times is None:
        tmax = float(np.nanmax(TT))
        times = np.arange(0.0, tmax + step_s * 0.5 + 1e-9, step_s)
    times = np.asarray(times, float)
    N = lens.size
    idx = np.empty((N, times.size), np.int64)
    for i in range(N):
        tt = TT[i, : lens[i]]
        idx[i] = np.clip(np.searchsorted(tt, times + 1e-9, side="right") - 1, 0, lens[i] - 1)
    still = (idx < (lens[:, None] - 1)).sum(axis=0)
    rows = np.arange(N)[:, None]
    acc = {k: np.mean(r.label[rows, idx] == y[:, None], axis=0) for k, r in results.items()}
    return AnticipationCurve(times=times, accuracy=acc, n_still_moving=still, n_trials=int(N))


def brier_score(p_careful: ArrayLike, y: ArrayLike, labels: tuple[str, ...] = LABELS) -> float:
    """Mean of ``(P(careful) - [y == careful])**2`` over trials."""
    p = np.asarray(p_careful, float)
    yi = (_label_index(y, labels) == labels.index("careful")).astype(float)
    return float(np.mean((p - yi) ** 2))


def reliability_table(
    p_careful: ArrayLike, y: ArrayLike, n_bins: int = 10, labels: tuple[str, ...] = LABELS,
) -> list[dict[str, float]]:
    """Reliability of ``P(careful)``: equal-width bins on [0, 1].

    Rows: ``bin_lo``, ``bin_hi``, ``n``, ``mean_predicted``,
    ``observed_frac_careful`` (NaN for empty bins). The last bin includes 1.
    """
    p = np.asarray(p_careful, float)
    yi = (_label_index(y, labels) == labels.index("careful")).astype(float)
    edges = np.linspace(0.0, 1.0, n_bins + 1)
    b = np.clip(np.digitize(p, edges[1:-1], right=False), 0, n_bins - 1)
    out = []
    for j in range(n_bins):
        sel = b == j
        n = int(sel.sum())
        out.append({
            "bin_lo": float(edges[j]), "bin_hi": float(edges[j + 1]), "n": n,
            "mean_predicted": float(p[sel].mean()) if n else math.nan,
            "observed_frac_careful": float(yi[sel].mean()) if n else math.nan,
        })
    return out


def calibration(result: BatchResult, y: ArrayLike, n_bins: int = 10) -> dict[str, Any]:
    """Brier score and reliability table of a result's final ``P(careful)``.

    For the paper's classifier the "probability" is the final belief
    ``b_careful``.
    """
    p = result.p_careful
    return {
        "classifier": result.classifier,
        "brier": brier_score(p, y, result.labels),
        "reliability": reliability_table(p, y, n_bins, result.labels),
    }
