"""Constructed predictions, anticipation tables and replays shared by the report and figure tests (no file I/O).

Rows follow :data:`carefulness.schema.PREDICTIONS` and :data:`carefulness.schema.ANTICIPATION`: one per trial,
fold (``paper`` or ``lopo``), mode (``causal`` or ``offline``) and classifier.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import polars as pl

from carefulness.io.tables import polars_schema
from carefulness.report.tables import CLASSIFIER_NAMES
from carefulness.schema import ANTICIPATION, PREDICTIONS
from carefulness.trial import LABELS

NC, C = LABELS  # not_careful, careful
TRUE_OF = {"empty": NC, "full": C}
RATE = 120.0


def pred_row(participant, obj, condition, trial, classifier, predicted, *, split, task="handover",
             synthetic=False, decision_time=0.5, true=None, fold="paper", mode="causal", decided=None,
             decision_label=None, p_careful=None, motion_s=0.8, lock_in_time=None):
    """One prediction row. By default the classifier decided ``predicted`` at ``decision_time`` [s]
    (undecided when ``predicted`` is None), and locked in then too."""
    decided = predicted is not None if decided is None else decided
    decision_label = (predicted if decided else None) if decision_label is None else decision_label
    lock_in_time = decision_time if lock_in_time is None else lock_in_time
    return {
        "participant": participant, "object": obj, "condition": condition, "trial": str(trial),
        "task": task, "synthetic": synthetic, "fold": fold, "mode": mode, "split": split,
        "true_label": true if true is not None else TRUE_OF.get(condition),
        "classifier": classifier, "predicted_label": predicted,
        "p_careful": (0.9 if predicted == C else 0.1 if predicted == NC else 0.5) if p_careful is None else p_careful,
        "decided": decided, "decision_label": decision_label,
        "first_step": 0,
        "decision_step": int(round(decision_time * RATE)) if decided else None,
        "decision_time_s": float(decision_time) if decided else None,
        "decision_p": (0.9 if decision_label == C else 0.1) if decided else None,
        "lock_in_step": int(round(lock_in_time * RATE)), "lock_in_time_s": float(lock_in_time),
        "n_steps": int(round(motion_s * RATE)) + 1, "motion_s": float(motion_s),
    }


def frame(rows) -> pl.DataFrame:
    return pl.DataFrame(rows, schema=polars_schema(PREDICTIONS))


def anticipation_frame(rows) -> pl.DataFrame:
    return pl.DataFrame(rows, schema=polars_schema(ANTICIPATION))


def make_pred() -> pl.DataFrame:
    """Paper's fold, causal: paper classifier, training split: empty 5 trials (3 right, 1 wrong, 1 tie), full 4
    (all right). Test split: empty 2 (both wrong), full 2 (1 right, 1 wrong). LLR: all training trials right.
    A 'half' trial (no true label) and a pick-place trial are thrown in.

    Beside them, rows that a causal paper-fold table must never count: the offline mode (every paper prediction
    right) and the leave-one-participant-out fold (every paper prediction ``careful``, split ``lopo``).
    """
    rows = []
    emp = [NC, NC, NC, C, None]
    for i, p in enumerate(emp):
        rows.append(pred_row("p01", "red-cup", "empty", i, "paper", p, split="train", decision_time=0.1 * (i + 1)))
        rows.append(pred_row("p01", "red-cup", "empty", i, "llr", NC, split="train"))
    for i in range(4):
        rows.append(pred_row("p02", "red-cup", "full", i, "paper", C, split="train", decision_time=1.0))
        rows.append(pred_row("p02", "red-cup", "full", i, "llr", C, split="train"))
    rows += [
        pred_row("p04", "mug", "empty", 0, "paper", C, split="test"),
        pred_row("p04", "mug", "empty", 1, "paper", C, split="test"),
        pred_row("p04", "mug", "full", 0, "paper", C, split="test"),
        pred_row("p05", "red-cup", "full", 1, "paper", NC, split="test"),
        pred_row("p05", "red-cup", "half", 0, "paper", C, split="test"),
        pred_row("p07", "blue-mug", "full", 0, "paper", C, split="pick-place", task="pick-place"),
    ]
    causal = list(rows)
    for r in causal:
        if r["classifier"] != "paper":
            continue
        right = r["true_label"] if r["true_label"] is not None else C
        rows.append({**pred_row(r["participant"], r["object"], r["condition"], r["trial"], "paper", right,
                                split=r["split"], task=r["task"]), "mode": "offline"})
        if r["task"] == "handover":
            rows.append(pred_row(r["participant"], r["object"], r["condition"], r["trial"], "paper", C,
                                 split="lopo" if r["true_label"] is not None else "unlabelled", fold="lopo"))
    return frame(rows)


def anticipation_rows(key, classifier, t, p, decision_step, *, true=None, fold="paper", mode="causal",
                      split="test", grid=None) -> list[dict]:
    """The anticipation rows of one trial as the replay builds them: on the grid ``grid`` [s] (default 0, 0.1, ...
    up to the trial's end or 2 s), the label from the last step with ``t <= t_s`` (none before the first step),
    and whether the decision (at ``decision_step``, -1 none) was made by then."""
    t, p = np.asarray(t, float), np.asarray(p, float)
    participant, obj, condition, trial = key
    true = TRUE_OF.get(condition) if true is None else true
    if grid is None:
        grid = np.round(np.arange(0.0, max(2.0, float(t[-1])) + 1e-9, 0.1), 6)
    labels = np.where(p > 0.5, 1, np.where(p < 0.5, 0, -1))
    dlabel = LABELS[int(labels[decision_step])] if decision_step >= 0 and labels[decision_step] >= 0 else None
    rows = []
    for tq in grid:
        k = int(np.searchsorted(t, tq + 1e-9, side="right")) - 1
        decided = 0 <= decision_step <= k
        rows.append({
            "participant": participant, "object": obj, "condition": condition, "trial": str(trial), "fold": fold,
            "mode": mode, "split": split, "true_label": true, "classifier": classifier, "t_s": float(tq),
            "predicted_label": (LABELS[int(labels[k])] if labels[k] >= 0 else None) if k >= 0 else None,
            "decided_by_t": decided, "decision_label": dlabel if decided else None,
            "still_moving": k < t.size - 1,
        })
    return rows


def replay_table(t, labels_by_clf, b_careful: Sequence[float] | None = None) -> pl.DataFrame:
    """A per-trial replay table: times, the paper's belief and every classifier's per-step label."""
    t = np.asarray(t, float)
    b = np.linspace(0.5, 0.9, t.size) if b_careful is None else np.asarray(b_careful, float)
    cols = {"t": t, "b_careful": b}
    for clf in CLASSIFIER_NAMES:
        cols[f"label_{clf}"] = np.asarray(labels_by_clf.get(clf, labels_by_clf["paper"]), np.int8)
    return pl.DataFrame(cols)


def make_small_replays() -> tuple[dict, pl.DataFrame]:
    """Train: empty trial A (4 steps) and full trial B (2 steps); test: full trial D (3 steps); every classifier,
    the paper's fold, causal."""
    A = ("p01", "red-cup", "empty", "1")
    B = ("p01", "red-cup", "full", "1")
    D = ("p04", "mug", "full", "1")
    replays = {
        A: replay_table([0.0, 0.1, 0.2, 0.3], {"paper": [-1, 1, 0, 0], "llr": [0, 0, 0, 0], "baseline": [1, 1, 1, 1]}),
        B: replay_table([0.0, 0.1], {"paper": [0, 1], "llr": [-1, -1], "baseline": [1, 1]}),
        D: replay_table([0.0, 0.1, 0.2], {"paper": [1, 1, 1], "llr": [0, 1, 1], "baseline": [0, 0, 0]}),
    }
    rows = []
    for key, split in ((A, "train"), (B, "train"), (D, "test")):
        for clf in CLASSIFIER_NAMES:
            rows.append(pred_row(*key, clf, None, split=split))
    # In the predictions but without a replay: ignored, not a crash.
    rows.append(pred_row("p09", "mug", "full", "9", "paper", C, split="test"))
    # A 'half' trial has a replay but no true label: left out.
    H = ("p04", "mug", "half", "1")
    replays[H] = replay_table([0.0, 0.1], {"paper": [1, 1]})
    rows.append(pred_row(*H, "paper", C, split="unlabelled"))
    return replays, frame(rows)


def small_anticipation() -> pl.DataFrame:
    """Anticipation rows of :func:`make_small_replays`' labelled trials (paper, llr, baseline), causal, the paper's
    fold and, for the same trials, the leave-one-participant-out fold (split ``lopo``)."""
    replays, pred = make_small_replays()
    split = {tuple(r[:4]): r[4] for r in pred.select("participant", "object", "condition", "trial", "split")
             .iter_rows()}
    rows = []
    for key, g in sorted(replays.items()):
        if TRUE_OF.get(key[2]) is None:
            continue
        for clf in ("paper", "llr", "baseline"):
            lab = g[f"label_{clf}"].to_numpy()
            p = np.where(lab == 1, 0.9, np.where(lab == 0, 0.1, 0.5))
            rows += anticipation_rows(key, clf, g["t"].to_numpy(), p, 0, split=split[key])
            rows += anticipation_rows(key, clf, g["t"].to_numpy(), p, -1, split="lopo", fold="lopo")
    return anticipation_frame(rows)
