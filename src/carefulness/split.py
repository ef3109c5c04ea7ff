"""The train/test split of the paper, from the config.

Training set: the handover trials of ``split.train.participants`` with
``split.train.objects`` (paper: 3 participants with the red cup). Every other
handover trial is the test set (paper Fig. 6: new participants and new cups).
Pick-and-place trials are their own set (paper Table I), never trained on.
Trials of an unlabelled condition (``half``) are ``unlabelled``: replayed, never
trained on or scored, and listed as such.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

TRAIN, TEST, PICK_PLACE, UNLABELLED = "train", "test", "pick-place", "unlabelled"
#: Every split name, in report order.
SPLITS = (TRAIN, TEST, PICK_PLACE, UNLABELLED)


def split_of(participant: str, obj: str, task: str, label: str | None, cfg: dict[str, Any]) -> str:
    """``train``, ``test``, ``pick-place`` or ``unlabelled`` for one trial."""
    if label is None:
        return UNLABELLED
    if task == "pick-place":
        return PICK_PLACE
    train = cfg["split"]["train"]
    if participant in train["participants"] and obj in train["objects"]:
        return TRAIN
    return TEST


def split_expr(cfg: dict[str, Any]):  # -> polars.Expr
    """A polars expression giving the split column from participant, object, task and label."""
    import polars as pl

    train = cfg["split"]["train"]
    return (
        pl.when(pl.col("label").is_null())
        .then(pl.lit(UNLABELLED))
        .when(pl.col("task") == "pick-place")
        .then(pl.lit(PICK_PLACE))
        .when(pl.col("participant").is_in(train["participants"]) & pl.col("object").is_in(train["objects"]))
        .then(pl.lit(TRAIN))
        .otherwise(pl.lit(TEST))
        .alias("split")
    )


#: The paper's split as a fold name; leave-one-participant-out folds are ``lopo-<participant>`` and ``pool``.
PAPER_FOLD = "paper"
LOPO_ALL = "pool"  # never a "lopo-<participant>" name, whatever the participants are called


@dataclass(frozen=True)
class Fold:
    """Who trains a fold's models and classifiers: participants, and (paper split only) objects.

    ``objects`` None means every object. ``held_out`` is the participant the
    fold leaves out (None for the paper's split and for ``pool``, which
    predicts the participants outside the training pool, e.g. pick and place).
    """

    name: str
    participants: tuple[str, ...]
    objects: tuple[str, ...] | None
    held_out: str | None


def folds(cfg: dict[str, Any], tasks: dict[str, str]) -> dict[str, Fold]:
    """Every fold the workflow runs: the paper's split and, with ``evaluation.lopo``, leave-one-participant-out.

    ``tasks``: participant -> task (participants.tsv). The LOPO pool is the
    participants of the tasks ``evaluation.lopo_train_tasks``: fold
    ``lopo-<p>`` trains on the pool without ``p``; ``pool`` on the whole
    pool, for the participants outside it. So every trial is predicted by
    models and classifiers that never saw its participant.
    """
    train = cfg["split"]["train"]
    out = {PAPER_FOLD: Fold(PAPER_FOLD, tuple(p for p in train["participants"] if p in tasks),
                            tuple(train["objects"]), None)}
    ev = cfg.get("evaluation", {})
    if not ev.get("lopo", False):
        return out
    pool = tuple(sorted(p for p, t in tasks.items() if t in ev["lopo_train_tasks"]))
    for p in pool:
        out[f"lopo-{p}"] = Fold(f"lopo-{p}", tuple(q for q in pool if q != p), None, p)
    if any(p not in pool for p in tasks):
        out[LOPO_ALL] = Fold(LOPO_ALL, pool, None, None)
    return out


def lopo_fold_of(participant: str, fold_names: Any) -> str | None:
    """The leave-one-participant-out fold that predicts ``participant`` (None without LOPO)."""
    name = f"lopo-{participant}"
    if name in fold_names:
        return name
    return LOPO_ALL if LOPO_ALL in fold_names else None
