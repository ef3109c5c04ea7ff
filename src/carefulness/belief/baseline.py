"""The prefix-feature baseline (beyond the paper): logistic regression on the motion so far.

No file I/O.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray
from sklearn.base import BaseEstimator
from sklearn.linear_model import LogisticRegression
from sklearn.pipeline import Pipeline
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted

from carefulness.belief.results import (
    BatchResult,
    FloatArray,
    assemble_batch,
    label_index,
    leader_labels,
    pad_trials,
)
from carefulness.trial import LABELS

__all__ = ["PREFIX_FEATURES", "PrefixFeatureBaseline", "prefix_features"]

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
        X, XD, TT, mask, lens = pad_trials(xs, xdots, times, self.dt, lengths)
        yi = label_index(y, tuple(self.labels))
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
        X, XD, TT, mask, lens = pad_trials(xs, xdots, times, self.dt, lengths)
        N, Tm = X.shape
        P = np.full((N, Tm, len(self.labels)), np.nan)
        for i in range(N):
            L = int(lens[i])
            P[i, :L] = self.predict_proba_trial(X[i, :L], XD[i, :L], TT[i, :L])
        return assemble_batch(self.name, tuple(self.labels), P, leader_labels(P), TT, mask, lens)

