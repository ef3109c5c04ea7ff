"""How well each classifier does, with its uncertainty: balanced accuracies and their bootstrap intervals.

From the predictions (one row per trial, fold, mode and classifier) and the
anticipation table (the prediction from the motion observed up to each time):

* at the end of the motion: the balanced accuracy of the final label (a tie
  counts as wrong);
* early: the balanced share of trials *correct and decided within*
  ``early_s`` of the recording's start (causal mode; offline mode measures
  from the reach's onset, in hindsight);
* against time: the balanced accuracy of the prediction from the motion
  observed so far.

Every figure carries a 95 % bootstrap interval: participants resampled with
replacement, then trials within each. Sets: for the paper's fold its test
set and pick and place; for leave-one-participant-out every labelled
handover trial (``lopo``) and pick and place. No I/O here.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
import polars as pl

from carefulness.trial import LABELS

__all__ = ["EVAL_SETS", "balanced", "bootstrap_interval", "by_group", "curve", "headline"]

#: (fold, split) pairs reported, in report order.
EVAL_SETS: tuple[tuple[str, str], ...] = (("paper", "test"), ("lopo", "lopo"), ("paper", "pick-place"),
                                          ("lopo", "pick-place"))


def balanced(right: np.ndarray, truth: np.ndarray) -> float:
    """Mean over the two labels of the share of ``right`` trials (NaN without labels)."""
    rates = [float(np.mean(right[truth == c])) for c in (0, 1) if np.any(truth == c)]
    return float(np.mean(rates)) if rates else math.nan


def bootstrap_interval(
    groups: np.ndarray, right: np.ndarray, truth: np.ndarray, n: int, seed: int,
    stat: Callable[[np.ndarray, np.ndarray], float] = balanced,
) -> tuple[float, float]:
    """95 % interval of ``stat`` by resampling participants (``groups``), then trials within each."""
    rng = np.random.default_rng(seed)
    people = np.unique(groups)
    if people.size == 0:
        return math.nan, math.nan
    idx_by = [np.flatnonzero(groups == g) for g in people]
    vals = []
    for _ in range(n):
        picks = [idx_by[i] for i in rng.integers(0, len(people), len(people))]
        take = np.concatenate([rng.choice(ix, ix.size, replace=True) for ix in picks])
        v = stat(right[take], truth[take])
        if np.isfinite(v):
            vals.append(v)
    if not vals:
        return math.nan, math.nan
    lo, hi = np.percentile(vals, [2.5, 97.5])
    return float(lo), float(hi)


def _arrays(d: pl.DataFrame, early_s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    truth = d["true_label"].replace_strict({LABELS[0]: 0, LABELS[1]: 1}, return_dtype=pl.Int8).to_numpy()
    end = (d["predicted_label"] == d["true_label"]).fill_null(False).to_numpy()
    early = (d["decided"] & (d["decision_time_s"] <= early_s + 1e-9)
             & (d["decision_label"] == d["true_label"])).fill_null(False).to_numpy()
    return d["participant"].to_numpy(), truth, end, early


def headline(pred: pl.DataFrame, early_s: float, n_boot: int, seed: int) -> pl.DataFrame:
    """Per fold, set, mode and classifier: balanced accuracy at the end and early, with 95 % intervals."""
    rows = []
    labelled = pred.filter(pl.col("true_label").is_in(list(LABELS)))
    for fold, split in EVAL_SETS:
        for mode in ("causal", "offline"):
            s = labelled.filter((pl.col("fold") == fold) & (pl.col("split") == split) & (pl.col("mode") == mode))
            for clf in s["classifier"].unique(maintain_order=True).to_list():
                d = s.filter(pl.col("classifier") == clf).sort("participant", "object", "condition", "trial")
                g, truth, end, early = _arrays(d, early_s)
                e_lo, e_hi = bootstrap_interval(g, end, truth, n_boot, seed)
                a_lo, a_hi = bootstrap_interval(g, early, truth, n_boot, seed + 1)
                dec = d.filter(pl.col("decided"))
                rows.append({
                    "fold": fold, "set": split, "mode": mode, "classifier": clf, "n_trials": d.height,
                    "n_participants": int(np.unique(g).size),
                    "balanced_accuracy_end": balanced(end, truth), "end_lo": e_lo, "end_hi": e_hi,
                    "correct_decided_early": balanced(early, truth), "early_lo": a_lo, "early_hi": a_hi,
                    "share_decided": d["decided"].mean(),
                    "median_decision_s": float(dec["decision_time_s"].median()) if dec.height else None,
                })
    out = pl.DataFrame(rows) if rows else pl.DataFrame()
    if out.height:
        out = out.with_columns(pl.col(pl.Float64).round(4))
    return out


def by_group(pred: pl.DataFrame, by: str) -> pl.DataFrame:
    """Balanced accuracy at the end of the motion per ``by`` (participant or object), fold, set, mode and classifier."""
    labelled = pred.filter(pl.col("true_label").is_in(list(LABELS)))
    rows = []
    for fold, split in EVAL_SETS:
        s = labelled.filter((pl.col("fold") == fold) & (pl.col("split") == split))
        for key, d in s.group_by([by, "mode", "classifier"], maintain_order=True):
            _, truth, end, early = _arrays(d, math.inf)
            rows.append({by: key[0], "fold": fold, "set": split, "mode": key[1], "classifier": key[2],
                         "n_trials": d.height, "balanced_accuracy_end": round(balanced(end, truth), 4),
                         "accuracy_end": round(float(end.mean()), 4)})
    out = pl.DataFrame(rows) if rows else pl.DataFrame()
    return out.sort(by, "fold", "set", "mode", "classifier") if out.height else out


def curve(anticipation: pl.DataFrame) -> pl.DataFrame:
    """Against observed time: balanced accuracy of the prediction so far and balanced share decided and right, per set.

    A trial whose motion ended before ``t`` keeps its last prediction (the
    decision the robot acts on); ``n_still_moving`` says how many are still
    being observed at ``t``.
    """
    labelled = anticipation.filter(pl.col("true_label").is_in(list(LABELS)))
    rows = []
    for fold, split in EVAL_SETS:
        s = labelled.filter((pl.col("fold") == fold) & (pl.col("split") == split))
        for key, d in s.group_by(["mode", "classifier", "t_s"], maintain_order=True):
            truth = d["true_label"].replace_strict({LABELS[0]: 0, LABELS[1]: 1}, return_dtype=pl.Int8).to_numpy()
            right = (d["predicted_label"] == d["true_label"]).fill_null(False).to_numpy()
            dec = (d["decided_by_t"] & (d["decision_label"] == d["true_label"])).fill_null(False).to_numpy()
            rows.append({"fold": fold, "set": split, "mode": key[0], "classifier": key[1], "t_s": key[2],
                         "n_trials": d.height, "n_still_moving": int(d["still_moving"].sum()),
                         "balanced_accuracy": round(balanced(right, truth), 4),
                         "decided_and_right": round(balanced(dec, truth), 4)})
    out = pl.DataFrame(rows) if rows else pl.DataFrame()
    return out.sort("fold", "set", "mode", "classifier", "t_s") if out.height else out
