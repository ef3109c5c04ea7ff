"""A fold's training data (the ``fold_data`` rule of ``workflow/rules/models.smk``).

The labelled trials of the fold's training participants, offline steps and
causal streams, read from their own tables only. Kept apart from
:mod:`carefulness.pipeline.models` so that its jobs, one per fold, start
without importing the model and classifier libraries.
"""

from __future__ import annotations

from pathlib import Path

import polars as pl

from carefulness.errors import StageError
from carefulness.io.tables import concat_parquet, empty_frame, write_parquet
from carefulness.progress import warn
from carefulness.schema import STREAM, TRIAL_KEY, TRIALS, names
from carefulness.split import PAPER_FOLD, Fold
from carefulness.trial import LABELS

__all__ = ["fold_data", "missing_labels", "untrainable"]


def _fold_filter(df: pl.DataFrame, fold: Fold) -> pl.DataFrame:
    sel = pl.col("participant").is_in(list(fold.participants)) & pl.col("label").is_in(list(LABELS))
    if fold.objects is not None:
        sel = sel & pl.col("object").is_in(list(fold.objects))
    if fold.name == "paper":  # the paper trains on handovers only; pick and place is its own test
        sel = sel & (pl.col("task") == "handover")
    return df.filter(sel)



def missing_labels(steps: pl.DataFrame) -> list[str]:
    """The labels (LABELS order) without a trial in the offline steps ``steps``."""
    have = set(steps["label"].unique().to_list()) if steps.height else set()
    return [label for label in LABELS if label not in have]


def untrainable(fold: Fold, steps: pl.DataFrame) -> str | None:
    """Why the fold's training trials ``steps`` cannot train its models (a label without a trial), or None."""
    missing = missing_labels(steps)
    if not missing:
        return None
    return (f"no training trial with label {', '.join(repr(m) for m in missing)} among participants "
            f"{', '.join(fold.participants) or '(none)'}"
            + (f" and objects {', '.join(fold.objects)}" if fold.objects else ""))


def fold_data(fold: Fold, steps: list[Path], streams: list[Path], out_steps: Path, out_stream: Path) -> int:
    """The fold's training trials: offline steps and causal streams of its participants' labelled trials.

    Reading only the training participants' tables keeps the fold (and every
    job that uses it) untouched when another participant is added. Returns
    the number of training trials.

    A leave-one-participant-out fold may lack a label (its other participants'
    files all rejected): its tables are written as they are and the fit stage
    marks it untrained, so the rest of the workflow runs.

    Raises:
        StageError: the paper's fold has no training trial of a label.
    """
    st = concat_parquet(steps, empty=empty_frame(TRIALS), required=names(TRIALS))
    sm = concat_parquet(streams, empty=empty_frame(STREAM), required=names(STREAM))
    st = _fold_filter(st, fold) if st.height else st
    sm = _fold_filter(sm, fold) if sm.height else sm
    why = untrainable(fold, st)
    if why is not None:
        if fold.name == PAPER_FOLD:
            raise StageError(f"fold {fold.name}: {why} (their files rejected? results/ingest/rejected.tsv "
                             "lists each with its reason)")
        warn(f"fold {fold.name} cannot be trained ({why}); the fit stage marks it untrained")
    write_parquet(st, out_steps)
    write_parquet(sm, out_stream)
    return st.select(*TRIAL_KEY).unique().height if st.height else 0
