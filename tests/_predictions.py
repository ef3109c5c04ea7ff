"""Constructed predictions and replays shared by the report and figure tests (no file I/O)."""

from __future__ import annotations

import numpy as np
import polars as pl

from carefulness.io.tables import polars_schema
from carefulness.report.tables import CLASSIFIER_NAMES
from carefulness.schema import PREDICTIONS
from carefulness.trial import LABELS

NC, C = LABELS  # not_careful, careful
TRUE_OF = {"empty": NC, "full": C}


def pred_row(participant, obj, condition, trial, classifier, predicted, *, split, task="handover",
             synthetic=False, decision_time=0.5, true=None):
    return {
        "participant": participant, "object": obj, "condition": condition, "trial": str(trial),
        "task": task, "synthetic": synthetic, "split": split,
        "true_label": true if true is not None else TRUE_OF.get(condition),
        "classifier": classifier, "predicted_label": predicted,
        "decision_step": int(decision_time * 120), "decision_time_s": float(decision_time),
        "p_careful": 0.9 if predicted == C else 0.1, "committed": None, "n_steps": 100, "duration_s": 0.8,
    }


def frame(rows) -> pl.DataFrame:
    return pl.DataFrame(rows, schema=polars_schema(PREDICTIONS))


def make_pred() -> pl.DataFrame:
    """Paper classifier, training split: empty 5 trials (3 right, 1 wrong, 1 tie), full 4 (all right).

    Test split: empty 2 (both wrong), full 2 (1 right, 1 wrong). LLR: all training trials right.
    A 'half' trial (no true label) and a pick-place trial are thrown in.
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
    return frame(rows)


def replay_table(t, labels_by_clf) -> pl.DataFrame:
    t = np.asarray(t, float)
    cols = {"t": t, "b_careful": np.linspace(0.5, 0.9, t.size)}
    for clf in CLASSIFIER_NAMES:
        cols[f"label_{clf}"] = np.asarray(labels_by_clf.get(clf, labels_by_clf["paper"]), np.int8)
    return pl.DataFrame(cols)


def make_small_replays() -> tuple[dict, pl.DataFrame]:
    """Train: empty trial A (4 steps) and full trial B (2 steps); test: full trial D (3 steps)."""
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
    rows.append(pred_row(*H, "paper", C, split="test"))
    return replays, frame(rows)

