"""Replay (``workflow/rules/replay.smk``): every trial of a participant through the three classifiers.

Writes one table per trial (every step: x, xdot, position, both ``f_i(x)``,
beliefs, error, LLR and probabilities) and one prediction row per trial and
classifier (columns :data:`carefulness.schema.PREDICTIONS`).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.belief import PaperClassifier, PrefixFeatureBaseline, SequentialLLRClassifier
from carefulness.config import get
from carefulness.io.modelfile import load_model
from carefulness.io.tables import polars_schema, read_parquet, require_columns, write_parquet
from carefulness.pipeline.manifest import check_trials, write_no_trials
from carefulness.schema import PREDICTIONS, TRIAL_KEY, TRIALS, names
from carefulness.split import split_of
from carefulness.trial import CONDITION_LABELS, LABELS

__all__ = ["CLASSIFIERS", "build_classifiers", "replay_participant", "trial_arrays"]

#: The classifiers of the report, in the order of the prediction rows.
CLASSIFIERS = ("paper", "llr", "baseline")

TrialArrays = tuple[list[np.ndarray], list[np.ndarray], list[np.ndarray], list[tuple[str, str, str, str]]]


def trial_arrays(df: pl.DataFrame) -> TrialArrays:
    """Split a step table into per-trial x [m], xdot [m/s], t [s] arrays and keys (sorted by key, then step)."""
    keys = list(TRIAL_KEY)
    df = df.sort(keys + ["step"])
    xs, xds, ts, ids = [], [], [], []
    for key, g in df.group_by(keys, maintain_order=True):
        xs.append(g["x"].to_numpy())
        xds.append(g["xdot"].to_numpy())
        ts.append(g["t"].to_numpy())
        ids.append(tuple(str(k) for k in key))
    return xs, xds, ts, ids


def build_classifiers(models_dir: Path, train: Path, cfg: dict[str, Any]) -> dict[str, Any]:
    """The three classifiers of the report, built from the fitted models and the config.

    Returns ``{"paper", "llr", "baseline", "models"}``; the baseline is fitted
    on the training steps ``train``.
    """
    models = [load_model(Path(models_dir) / f"{label}.json") for label in LABELS]
    dt = float(get(cfg, "classifier.dt"))
    paper = PaperClassifier(models, eps=float(get(cfg, "classifier.eps")), dt=dt)
    llr = SequentialLLRClassifier(
        models,
        threshold=float(get(cfg, "classifier.llr_threshold")),
        dt=dt,
        correlation_time_s=float(get(cfg, "classifier.llr_correlation_time_s")),
    )
    tr = read_parquet(train, names(TRIALS))
    xs, xds, ts, ids = trial_arrays(tr)
    y = [CONDITION_LABELS[i[2]] for i in ids]
    baseline = PrefixFeatureBaseline(C=float(get(cfg, "classifier.baseline_C")), dt=dt).fit(xs, xds, y, times=ts)
    return {"paper": paper, "llr": llr, "baseline": baseline, "models": models}


def replay_participant(
    steps: Path,
    models_dir: Path,
    train: Path,
    cfg: dict[str, Any],
    replay_dir: Path,
    predictions: Path,
    manifests: list[Path] | None = None,
) -> int:
    """Every trial of one participant through the three classifiers.

    Writes ``<replay_dir>/<object>/<condition>/<trial>.parquet`` (one row per
    step: x, xdot, position, both f_i(x), beliefs, error, LLR and the
    probabilities) and ``predictions`` (one row per trial and classifier).
    Returns the number of trials.

    When the manifests show every file rejected, the empty replay folder
    says so (:data:`~carefulness.pipeline.manifest.NO_TRIALS`).

    Raises:
        StageError: the steps table holds no trial and the participant's
            ``manifests`` (ingest, kinematics) do not show every file rejected,
            or it holds other trials than they accepted (:func:`check_trials`).
    """
    df = read_parquet(steps)
    if df.height:
        require_columns(df, steps, names(TRIALS))
    found = set(df.select(*TRIAL_KEY).unique().iter_rows()) if df.height else set()
    check_trials(found, steps, manifests, "replay")
    replay_dir = Path(replay_dir)
    replay_dir.mkdir(parents=True, exist_ok=True)
    if not found and manifests is not None:  # every file rejected: the robot stage may take an empty folder
        write_no_trials(replay_dir, manifests)
    rows: list[dict[str, Any]] = []
    if df.height:
        clf = build_classifiers(models_dir, train, cfg)
        keys = list(TRIAL_KEY)
        require_columns(df, steps, names(TRIALS))
        df = df.sort(keys + ["step"])
        xs, xds, ts, ids = trial_arrays(df)
        res = {name: clf[name].replay_batch(xs, xds, times=ts) for name in CLASSIFIERS}
        ic = LABELS.index("careful")
        groups = df.partition_by(keys, maintain_order=True)
        for i, (ident, g) in enumerate(zip(ids, groups)):
            n = g.height
            p, o, c, t = ident
            task = g["task"][0]
            r_paper, r_llr, r_base = (res[k].trial(i) for k in CLASSIFIERS)
            table = g.select(
                *TRIAL_KEY, "label", "task", "synthetic",
                "step", "t", "x", "xdot", "px", "py", "pz", "speed",
            ).with_columns(
                pl.Series("f_not_careful", r_paper.f[:, 0]),
                pl.Series("f_careful", r_paper.f[:, 1]),
                pl.Series("b_not_careful", r_paper.proba[:, 0]),
                pl.Series("b_careful", r_paper.proba[:, 1]),
                pl.Series("error", r_paper.error),
                pl.Series("llr", r_llr.llr),
                pl.Series("p_careful_llr", r_llr.proba[:, ic]),
                pl.Series("p_careful_baseline", r_base.proba[:, ic]),
                pl.Series("label_paper", r_paper.label.astype(np.int8)),
                pl.Series("label_llr", r_llr.label.astype(np.int8)),
                pl.Series("label_baseline", r_base.label.astype(np.int8)),
            )
            write_parquet(table, replay_dir / o / c / f"{t}.parquet")
            for name, r in zip(CLASSIFIERS, (r_paper, r_llr, r_base)):
                rows.append(
                    {
                        "participant": p,
                        "object": o,
                        "condition": c,
                        "trial": t,
                        "task": task,
                        "synthetic": bool(g["synthetic"][0]),
                        "split": split_of(p, o, task, cfg),
                        "true_label": CONDITION_LABELS.get(c),
                        "classifier": name,
                        "predicted_label": r.final_label_name,
                        "decision_step": int(r.decision_step),
                        "decision_time_s": float(r.decision_time),
                        "p_careful": float(r.final_proba[ic]),
                        "committed": bool(r.committed) if r.committed is not None else None,
                        "n_steps": n,
                        "duration_s": float(g["t"][-1]),
                    }
                )
    schema = polars_schema(PREDICTIONS)
    frame = pl.DataFrame(rows, schema=schema) if rows else pl.DataFrame(schema=schema)
    write_parquet(frame, predictions)
    return len(rows) // len(CLASSIFIERS)
