"""A classifier that transfers to people it has never seen: 3-D prefix features, calibrated per participant.

The paper's 1-D model sees only the distance to the target; real captures
carry much of the condition's signal in the speed, the deceleration and the
vertical component (a full cup is lifted more), and people differ more than
the conditions do. This classifier is a logistic regression on the causal
prefix features of the 3-D motion (:func:`carefulness.features.prefix_features`:
elapsed time, first, peak and mean speed, peak deceleration, vertical range,
travel, current speed), with an explicit calibration protocol:

* ``calibration="none"``: each feature as it is;
* ``calibration="participant"``: each feature standardised with the
  participant's *other* trials, unlabelled: at step ``k``, minus the mean and
  over the standard deviation of the same feature at step ``k`` of the
  participant's other trials (each held at its last value once it ended).
  A robot can watch a few handovers of a new person before it must decide;
  no label of that person is used. In the workflow "other" means every other
  trial of the participant, recorded before or after this one (the recordings
  carry no order); a deployed robot would use the handovers it has seen so far.

Training rows are every training trial's prefixes at ``step_s`` spacing
(each with its trial's label), standardised the same way within each
training participant; classes are weighted to balance. The output is a
probability fitted by maximum likelihood (logistic regression), causal at
every step: row ``k`` uses steps ``0..k`` of the trial (and other trials of
the participant). Streaming (:meth:`TransferClassifier.stream`) and batch
(:meth:`TransferClassifier.predict_proba_trials`) give the same numbers.

scikit-learn manner: ``__init__`` only stores parameters; ``fit`` returns
self and sets trailing-underscore attributes. No file I/O.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike
from sklearn.base import BaseEstimator
from sklearn.linear_model import LogisticRegression
from sklearn.preprocessing import StandardScaler
from sklearn.utils.validation import check_is_fitted

from carefulness.belief.results import FloatArray, label_index
from carefulness.trial import LABELS

__all__ = ["CALIBRATIONS", "TransferClassifier", "TransferStream", "reference_stats"]

#: Calibration protocols.
CALIBRATIONS = ("none", "participant")
#: Smallest standard deviation a participant's reference is divided by, as a
#: fraction of the training set's (a participant whose trials agree exactly).
SD_FLOOR = 0.1


def reference_stats(others: Sequence[FloatArray], n_steps: int) -> tuple[FloatArray, FloatArray] | None:
    """Per step ``k < n_steps``: mean and s.d. over ``others`` (each (T_j, F)) of their row ``min(k, T_j - 1)``.

    None when there are fewer than two other trials (no spread to standardise by).
    """
    if len(others) < 2:
        return None
    idx = np.arange(n_steps)
    stack = np.stack([o[np.minimum(idx, o.shape[0] - 1)] for o in others])  # (m, n_steps, F)
    return stack.mean(axis=0), stack.std(axis=0)


class TransferClassifier(BaseEstimator):
    """Logistic regression on causal 3-D prefix features, with a per-participant calibration protocol.

    Args:
        C: inverse regularisation strength of the logistic regression.
        calibration: ``none`` or ``participant`` (see the module docstring).
        step_s: spacing of training prefixes [s] (as steps at ``rate_hz``).
        rate_hz: the streams' rate [Hz].
        max_iter: solver iterations.
        labels: label names (index order of the probabilities).

    Attributes (after fit):
        scaler_: the global StandardScaler (after the participant standardisation).
        logreg_: the fitted LogisticRegression.
        sd_floor_: (F,) the smallest s.d. a participant's reference divides by.
        n_features_in_: number of prefix features.
        n_training_rows_: number of prefix rows used.
    """

    name = "transfer"

    def __init__(
        self,
        C: float = 1.0,
        calibration: str = "participant",
        step_s: float = 0.1,
        rate_hz: float = 120.0,
        max_iter: int = 2000,
        labels: tuple[str, ...] = LABELS,
    ) -> None:
        self.C = C
        self.calibration = calibration
        self.step_s = step_s
        self.rate_hz = rate_hz
        self.max_iter = max_iter
        self.labels = labels

    # -- standardisation --------------------------------------------------------
    def _standardise(self, F: FloatArray, ref: tuple[FloatArray, FloatArray] | None) -> FloatArray:
        if self.calibration == "none" or ref is None:
            return F
        mean, sd = ref
        return (F - mean[: F.shape[0]]) / np.maximum(sd[: F.shape[0]], self.sd_floor_)

    def _by_group(self, features: Sequence[FloatArray], groups: Sequence[str] | None) -> list[FloatArray]:
        """Each trial's features, standardised with its participant's other trials (leave this one out)."""
        if self.calibration == "none":
            return [np.asarray(f, float) for f in features]
        groups = ["" for _ in features] if groups is None else list(groups)
        out = []
        for i, f in enumerate(features):
            others = [np.asarray(features[j], float) for j in range(len(features)) if j != i and groups[j] == groups[i]]
            out.append(self._standardise(np.asarray(f, float), reference_stats(others, f.shape[0])))
        return out

    def _check(self) -> None:
        if self.calibration not in CALIBRATIONS:
            raise ValueError(f"calibration must be one of {CALIBRATIONS}, got {self.calibration!r}")

    # -- fit and predict ----------------------------------------------------------
    def fit(self, features: Sequence[ArrayLike], y: ArrayLike, groups: Sequence[str]) -> TransferClassifier:
        """Fit on training trials: their prefix features (each (T_i, F)), labels and participants."""
        self._check()
        feats = [np.asarray(f, float) for f in features]
        yi = label_index(y, tuple(self.labels))
        if len(feats) != yi.size or len(groups) != yi.size:
            raise ValueError("one label and one participant per trial")
        if len(set(yi.tolist())) < 2:
            raise ValueError("training trials of both labels are needed")
        every = max(1, int(round(self.step_s * self.rate_hz)))
        pooled = np.concatenate(feats)
        self.sd_floor_ = SD_FLOOR * np.maximum(pooled.std(axis=0), 1e-12)
        rows, ys = [], []
        for f, lab in zip(self._by_group(feats, groups), yi):
            pick = np.unique(np.r_[np.arange(0, f.shape[0], every), f.shape[0] - 1])
            rows.append(f[pick])
            ys.append(np.full(pick.size, lab))
        X, Y = np.concatenate(rows), np.concatenate(ys)
        self.scaler_ = StandardScaler().fit(X)
        self.logreg_ = LogisticRegression(C=self.C, max_iter=self.max_iter, class_weight="balanced").fit(
            self.scaler_.transform(X), Y)
        self.n_features_in_ = X.shape[1]
        self.n_training_rows_ = int(X.shape[0])
        return self

    def _p_careful(self, Z: FloatArray) -> FloatArray:
        pr = self.logreg_.predict_proba(self.scaler_.transform(Z))
        return pr[:, list(self.logreg_.classes_).index(1)]

    def predict_proba_trials(self, features: Sequence[ArrayLike], groups: Sequence[str] | None = None) -> list[FloatArray]:
        """Per trial, P(careful) after each step (causal), calibrated with its participant's other trials."""
        check_is_fitted(self, "logreg_")
        return [self._p_careful(z) for z in self._by_group([np.asarray(f, float) for f in features], groups)]

    def stream(self, reference: Sequence[ArrayLike] = (), max_steps: int = 100_000) -> TransferStream:
        """A streaming face for one new trial, calibrated with the participant's other trials ``reference``."""
        check_is_fitted(self, "logreg_")
        refs = [np.asarray(r, float) for r in reference]
        stats = reference_stats(refs, max(1, max((r.shape[0] for r in refs), default=1))) if refs else None
        return TransferStream(self, stats)


class TransferStream:
    """One trial through a fitted :class:`TransferClassifier`, one step at a time."""

    def __init__(self, model: TransferClassifier, stats: tuple[FloatArray, FloatArray] | None) -> None:
        self.model = model
        self.stats = stats
        self.k = 0

    def step(self, row: ArrayLike) -> float:
        """P(careful) after one more step, from its prefix-feature row."""
        f = np.asarray(row, float)[None, :]
        if self.model.calibration == "participant" and self.stats is not None:
            mean, sd = self.stats
            j = min(self.k, mean.shape[0] - 1)
            f = (f - mean[j]) / np.maximum(sd[j], self.model.sd_floor_)
        self.k += 1
        return float(self.model._p_careful(f)[0])


