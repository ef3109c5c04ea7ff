"""Evaluating classifiers on the same trials: decision steps, anticipation, calibration.

* :func:`decision_step_distribution`: how early a classifier commits.
* :func:`anticipation_curve` (:class:`AnticipationCurve`): accuracy against
  the time observed since motion onset.
* :func:`brier_score`, :func:`reliability_table`, :func:`calibration`: how
  well the final ``P(careful)`` is calibrated.

No file I/O.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from carefulness.belief.results import BatchResult, FloatArray, label_index
from carefulness.trial import LABELS

__all__ = [
    "AnticipationCurve",
    "anticipation_curve",
    "brier_score",
    "calibration",
    "decision_step_distribution",
    "reliability_table",
]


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
    fin = result.final_label
    at = {}
    for k in at_steps:
        ok = result.lengths > k
        at[int(k)] = float(np.mean(lab[ok, k] == fin[ok])) if ok.any() else math.nan
    changes = ((lab[:, 1:] != lab[:, :-1]) & result.mask[:, 1:]).sum(axis=1)
    hist = np.bincount(np.minimum(result.decision_step, max_hist), minlength=max_hist + 1)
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
    y = label_index(true_labels, first.labels)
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
    yi = (label_index(y, labels) == labels.index("careful")).astype(float)
    return float(np.mean((p - yi) ** 2))


def reliability_table(
    p_careful: ArrayLike, y: ArrayLike, n_bins: int = 10, labels: tuple[str, ...] = LABELS,
) -> list[dict[str, float]]:
    """Reliability of ``P(careful)``: equal-width bins on [0, 1].

    Rows: ``bin_lo``, ``bin_hi``, ``n``, ``mean_predicted``,
    ``observed_frac_careful`` (NaN for empty bins). The last bin includes 1.
    """
    p = np.asarray(p_careful, float)
    yi = (label_index(y, labels) == labels.index("careful")).astype(float)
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
