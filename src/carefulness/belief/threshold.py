"""Baselines that say how much a simple rule gets: the majority class, and one-feature thresholds.

* :class:`MajorityClassifier`: the training set's more frequent label,
  announced at the first step.
* :class:`ThresholdClassifier`: one whole-trial figure (the time elapsed
  since the recording's start, or the peak speed so far) against a threshold
  fitted on the training trials. Both figures only grow as the motion goes
  on, so the rule is causal: the label that crossing the threshold reveals is
  announced the step it is crossed; if the motion ends without crossing, the
  other label is announced at its last step.

Both emit per-step P(careful) in {0, 0.5, 1} (0.5: not yet decided), so the
commitment rule of :mod:`carefulness.belief.decision` with threshold 1 gives
their decisions. scikit-learn manner: ``__init__`` stores, ``fit`` returns
self and sets trailing-underscore attributes. No file I/O.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from sklearn.base import BaseEstimator
from sklearn.utils.validation import check_is_fitted

from carefulness.belief.results import FloatArray, label_index
from carefulness.trial import LABELS

__all__ = ["MajorityClassifier", "ThresholdClassifier", "fit_threshold"]


def _balanced_accuracy(pred: np.ndarray, y: np.ndarray) -> float:
    rates = [float(np.mean(pred[y == c] == c)) for c in (0, 1) if np.any(y == c)]
    return float(np.mean(rates)) if rates else 0.0


def fit_threshold(values: ArrayLike, y: ArrayLike) -> tuple[float, bool, float]:
    """The cut and direction with the best balanced accuracy: ``(cut, careful_above, balanced_accuracy)``.

    ``careful_above``: values above the cut are careful (label 1). Candidate
    cuts: midpoints between sorted distinct values, and beyond both ends.
    Ties: the first best cut (lowest), careful above before careful below.
    """
    v = np.asarray(values, float)
    y = np.asarray(y, np.int64)
    u = np.unique(v)
    if u.size == 0:
        raise ValueError("no training values")
    cuts = np.concatenate([[u[0] - 1.0], (u[:-1] + u[1:]) / 2, [u[-1] + 1.0]])
    best = (float(cuts[0]), True, -1.0)
    for c in cuts:
        for above in (True, False):
            pred = (v > c) if above else (v <= c)
            ba = _balanced_accuracy(pred.astype(np.int64), y)
            if ba > best[2] + 1e-12:
                best = (float(c), above, ba)
    return best


class MajorityClassifier(BaseEstimator):
    """The training set's more frequent label (careful on a tie), at every step.

    Attributes (after fit): ``label_`` (1 careful, 0 not careful), ``share_careful_``.
    """

    name = "majority"

    def __init__(self, labels: tuple[str, ...] = LABELS) -> None:
        self.labels = labels

    def fit(self, y: ArrayLike) -> MajorityClassifier:
        yi = label_index(y, tuple(self.labels))
        if yi.size == 0:
            raise ValueError("no training trials")
        self.share_careful_ = float(np.mean(yi == 1))
        self.label_ = 1 if self.share_careful_ >= 0.5 else 0
        return self

    def predict_proba_trials(self, lengths: Sequence[int]) -> list[FloatArray]:
        """Per trial, P(careful) at each of its steps (0 or 1)."""
        check_is_fitted(self, "label_")
        return [np.full(int(n), float(self.label_)) for n in lengths]


class ThresholdClassifier(BaseEstimator):
    """One growing figure of the motion so far against a threshold fitted on training trials.

    Args:
        feature: a name for the figure (``elapsed`` or ``peak_speed``), for reports.

    Attributes (after fit): ``cut_`` (in the figure's unit), ``careful_above_``,
    ``training_balanced_accuracy_``.
    """

    def __init__(self, feature: str = "elapsed", labels: tuple[str, ...] = LABELS) -> None:
        self.feature = feature
        self.labels = labels

    @property
    def name(self) -> str:
        return f"{self.feature}_threshold"

    def fit(self, final_values: ArrayLike, y: ArrayLike) -> ThresholdClassifier:
        """Fit on each training trial's figure at the end of its motion (whole-trial value)."""
        yi = label_index(y, tuple(self.labels))
        self.cut_, self.careful_above_, self.training_balanced_accuracy_ = fit_threshold(final_values, yi)
        return self

    def predict_proba_trials(self, running: Sequence[ArrayLike]) -> list[FloatArray]:
        """Per trial, P(careful) after each step from the figure's running value at each step.

        0.5 until the figure crosses the cut (then the label above the cut),
        and at the last step, if it never crossed, the label below the cut.
        """
        check_is_fitted(self, "cut_")
        up = 1.0 if self.careful_above_ else 0.0
        out = []
        for r in running:
            r = np.asarray(r, float)
            p = np.full(r.size, 0.5)
            crossed = np.maximum.accumulate(r) > self.cut_
            p[crossed] = up
            if r.size and not crossed[-1]:
                p[-1] = 1.0 - up
            out.append(p)
        return out
