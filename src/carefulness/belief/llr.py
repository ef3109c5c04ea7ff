"""The sequential likelihood-ratio classifier (beyond the paper).

Accumulates the weighted log-likelihood ratio of ``xdot`` given ``x`` under
the two models' conditional densities and commits when it crosses a
threshold. Streaming (:meth:`SequentialLLRClassifier.step`) and batched
replay (:meth:`SequentialLLRClassifier.replay_batch`). No file I/O.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from carefulness.belief.model import DSModel, ModelEvaluator
from carefulness.belief.results import BatchResult, FloatArray, TrialResult, assemble_batch, pad_trials
from carefulness.trial import LABELS

__all__ = ["DEFAULT_CORRELATION_TIME_S", "SequentialLLRClassifier", "ess_weight"]

#: Default correlation time of successive samples [s] for the LLR classifier's
#: effective-sample-size weight. Chosen from the preprocessing, not from data:
#: it is the Savitzky-Golay smoothing window of ``kinematics.savgol_window_s``
#: in workflow/config.yaml (0.1 s), within which smoothed samples share most of
#: their input and are strongly dependent.
DEFAULT_CORRELATION_TIME_S: float = 0.1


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
        threshold: on ``|LLR|`` (``log(c / (1 - c))`` of the selected ``selection.llr_commit`` c; 4.6 =
            log 99, i.e. P >= 0.99).
        prior: prior P(careful).
        dt: step [s], for decision times when trials carry no timestamps.
        weight: per-step weight on the log-likelihood ratio; default
            ``ess_weight(1/dt, correlation_time_s)``.
        correlation_time_s: see :func:`ess_weight` and
            :data:`DEFAULT_CORRELATION_TIME_S` (not chosen on any data).
        labels: label names.

    Attributes:
        evaluators: one :class:`~carefulness.belief.model.ModelEvaluator` per
            model (``fast_logpdf`` tells whether the fast 1-D GMR is used).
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
        self.evaluators = tuple(ModelEvaluator(m) for m in self.models)
        self._lp_nc = self.evaluators[0].logpdf_scalar
        self._lp_c = self.evaluators[1].logpdf_scalar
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
        _, _, TT, mask, lens = pad_trials([x], [xdot], None if t is None else [t], self.dt)
        committed = self.committed_label >= 0
        ds = np.array([self.decision_step if committed else T - 1])
        res = assemble_batch(self.name, self.labels, P[None], lab[None], TT, mask, lens, decision_step=ds,
                             llr=LL[None], committed=np.array([committed]))
        return res.trial(0)

    def replay_batch(
        self,
        xs: Sequence[ArrayLike] | FloatArray,
        xdots: Sequence[ArrayLike] | FloatArray,
        times: Sequence[ArrayLike] | FloatArray | None = None,
        lengths: ArrayLike | None = None,
    ) -> BatchResult:
        """Replay many trials at once (arguments as :meth:`carefulness.belief.paper.PaperClassifier.replay_batch`)."""
        X, XD, TT, mask, lens = pad_trials(xs, xdots, times, self.dt, lengths)
        N, Tm = X.shape
        ev_nc, ev_c = self.evaluators
        inc = self.weight * (ev_c.logpdf_vec(X, XD) - ev_nc.logpdf_vec(X, XD))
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
        return assemble_batch(self.name, self.labels, P, lab, TT, mask, lens, decision_step=ds,
                              llr=np.where(mask, LL, np.nan), committed=committed)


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

