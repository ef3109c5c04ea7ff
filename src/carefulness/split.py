"""The train/test split of the paper, from the config.

Training set: the handover trials of ``split.train.participants`` with
``split.train.objects`` (paper: 3 participants with the red cup). Every other
handover trial is the test set (paper Fig. 6: new participants and new cups).
Pick-and-place trials are their own set (paper Table I), never trained on.
Trials of an unlabelled condition (``half``) are ``unlabelled``: replayed, never
trained on or scored, and listed as such.
"""

from __future__ import annotations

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
