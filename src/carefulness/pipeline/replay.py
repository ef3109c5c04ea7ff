"""Replay (``workflow/rules/replay.smk``): every trial of a participant through every classifier, fold and mode.

For the paper's fold and for the participant's leave-one-participant-out fold
(models and classifiers that never saw this participant), in causal mode
(the default: what a robot watching the motion knows at each step) and in
offline mode (the labelled hindsight analysis), every classifier of
:mod:`carefulness.pipeline.classify` with the fold's selected settings
(``selection.json``) and models. Writes:

* ``predictions``: one row per trial, fold, mode and classifier
  (:data:`carefulness.schema.PREDICTIONS`);
* ``anticipation``: the prediction from the motion observed up to each time
  of a grid, and whether the classifier had committed by then
  (:data:`carefulness.schema.ANTICIPATION`);
* one table per trial under ``replay_dir`` for its recording: the causal
  stream of the paper's fold, every step from the recording's start to the
  causal stop, with the paper classifier's beliefs and ``f_i(x)``, the LLR
  and every classifier's P(careful) and leading label.
"""

from __future__ import annotations

import functools
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.config import get
from carefulness.errors import StageError
from carefulness.io.modelfile import load_model
from carefulness.io.tables import polars_schema, read_parquet, require_columns, write_parquet
from carefulness.pipeline.manifest import check_trials, write_no_trials
from carefulness.pipeline.classify import (
    CLASSIFIERS,
    MODES,
    ClassifierOutput,
    Hyperparameters,
    TrialInput,
    inputs_from,
    run_classifiers,
)
from carefulness.progress import warn
from carefulness.schema import ANTICIPATION, PREDICTIONS, STREAM, TRIAL_KEY, TRIALS, names
from carefulness.split import PAPER_FOLD, split_of
from carefulness.trial import LABELS

__all__ = ["FoldFiles", "load_fold", "replay_participant"]

#: Grid of observed times of the anticipation table [s], from 0 to the horizon (every trial, the same grid).
ANTICIPATION_STEP_S = 0.1
ANTICIPATION_HORIZON_S = 2.0


class FoldFiles:
    """The files of one fold's folder: models, selected settings, training tables."""

    def __init__(self, folder: Path) -> None:
        self.folder = Path(folder)
        self.name = self.folder.name

    @functools.cached_property
    def models(self) -> list[Any]:
        """The fold's models (LABELS order), read once."""
        return [load_model(self.folder / "models" / f"{label}.json") for label in LABELS]

    @functools.cached_property
    def _selection(self) -> dict[str, Any]:
        path = self.folder / "selection.json"
        if not path.is_file():
            raise StageError("no such selection file (the models stage writes it)", path=path)
        try:
            doc = json.loads(path.read_text(encoding="utf-8"))
        except json.JSONDecodeError as exc:
            raise StageError(f"not valid JSON ({exc.msg})", path=path, line=exc.lineno) from None
        if not isinstance(doc, dict):
            raise StageError("not a selection file (the JSON is not an object)", path=path)
        return doc

    @property
    def untrained(self) -> str | None:
        """Why the fit stage could not train this fold (its ``selection.json`` says so), or None."""
        why = self._selection.get("untrained")
        return None if why is None else str(why)

    @property
    def hyperparameters(self) -> Hyperparameters:
        return Hyperparameters.from_dict(self._selection)

    def training(self, mode: str) -> list[TrialInput]:
        if mode == "causal":
            return inputs_from(read_parquet(self.folder / "train_stream.parquet", names(STREAM)), "causal")
        return inputs_from(read_parquet(self.folder / "train.parquet", names(TRIALS)), "offline")


def load_fold(folder: Path) -> FoldFiles:
    """A fold's folder, checked to hold what a replay reads (models, selected settings, training tables)."""
    folder = Path(folder)
    if not folder.is_dir():
        raise StageError("no such fold folder (the models stage writes results/folds/<fold>)", path=folder)
    ff = FoldFiles(folder)
    if (folder / "selection.json").is_file() and ff.untrained is not None:
        return ff  # a fold the fit stage could not train: replays skip it, saying why
    ff.models  # noqa: B018 - raises ModelFileError, naming the file, when a model is missing or unreadable
    ff.hyperparameters  # noqa: B018 - raises, naming the file, when the selection is missing
    return ff


def _label_name(i: int) -> str | None:
    return LABELS[i] if i >= 0 else None


def _rows(
    trials: Sequence[TrialInput], outs: dict[str, ClassifierOutput], fold: str, mode: str, split: dict[tuple, str],
    synthetic: dict[tuple, bool],
) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    pred, ant = [], []
    for name in CLASSIFIERS:
        o = outs.get(name)
        if o is None:
            continue
        for i, tr in enumerate(trials):
            ds, li = int(o.decision_step[i]), int(o.lock_in[i])
            p, o_, c, t = tr.key
            pred.append({
                "participant": p, "object": o_, "condition": c, "trial": t, "task": tr.task,
                "synthetic": synthetic[tr.key], "fold": "paper" if fold == PAPER_FOLD else "lopo", "mode": mode,
                "split": split[tr.key], "true_label": tr.label, "classifier": name,
                "predicted_label": _label_name(int(o.final_label[i])), "p_careful": float(o.p[i][-1]),
                "decided": ds >= 0, "decision_label": _label_name(int(o.decision_label[i])) if ds >= 0 else None,
                # steps are rows of the mode's table (the stream's step column in causal mode)
                "decision_step": tr.step0 + ds if ds >= 0 else None,
                "decision_time_s": float(tr.t[ds]) if ds >= 0 else None,
                "decision_p": float(o.decision_p[i]) if ds >= 0 else None,
                "lock_in_step": tr.step0 + li, "lock_in_time_s": float(tr.t[li]), "first_step": tr.step0,
                "n_steps": tr.n_steps,
                "motion_s": float(tr.t[-1]),
            })
            # one grid for every trial: after its motion ends, a trial keeps its last prediction
            grid = np.arange(0.0, ANTICIPATION_HORIZON_S + 1e-9, ANTICIPATION_STEP_S)
            labels = np.where(o.p[i] > 0.5, 1, np.where(o.p[i] < 0.5, 0, -1))
            for tq in np.round(grid, 6):
                k = int(np.searchsorted(tr.t, tq + 1e-9, side="right")) - 1
                ant.append({
                    "participant": p, "object": o_, "condition": c, "trial": t,
                    "fold": "paper" if fold == PAPER_FOLD else "lopo", "mode": mode, "split": split[tr.key],
                    "true_label": tr.label, "classifier": name, "t_s": float(tq),
                    "predicted_label": _label_name(int(labels[k])) if k >= 0 else None,
                    "decided_by_t": 0 <= ds <= k, "decision_label": _label_name(int(o.decision_label[i]))
                    if 0 <= ds <= k else None, "still_moving": k < tr.n_steps - 1,
                })
    return pred, ant


def _replay_table(g: pl.DataFrame, tr: TrialInput | None, outs: dict[str, ClassifierOutput], i: int) -> pl.DataFrame:
    """One trial's recording table: its causal stream with every classifier's per-step outputs (NaN before onset)."""
    n = g.height
    cols: dict[str, Any] = {}

    def full(values: np.ndarray | None, fill: float = np.nan) -> np.ndarray:
        a = np.full(n, fill)
        if values is not None and tr is not None:
            a[tr.step0 : tr.step0 + values.size] = values
        return a

    paper = outs.get("paper")
    b = full(paper.p[i] if paper else None)
    cols["f_not_careful"] = full(paper.extra["f_not_careful"][i] if paper else None)
    cols["f_careful"] = full(paper.extra["f_careful"][i] if paper else None)
    cols["b_careful"] = b
    cols["b_not_careful"] = 1.0 - b
    llr = outs.get("llr")
    cols["llr"] = full(llr.extra["llr"][i] if llr else None)
    for name in CLASSIFIERS:
        o = outs.get(name)
        p = full(o.p[i] if o else None)
        if name != "paper":
            cols[f"p_careful_{name}"] = p
        cols[f"label_{name}"] = np.where(p > 0.5, 1, np.where(p < 0.5, 0, -1)).astype(np.int8)
    return g.select(*TRIAL_KEY, "label", "task", "synthetic", "step", "t", "x", "xdot", "px", "py", "pz", "speed",
                    "active").with_columns(**{k: pl.Series(k, v) for k, v in cols.items()})


def replay_participant(
    steps: Path,
    stream: Path,
    folds: Sequence[Path],
    cfg: dict[str, Any],
    replay_dir: Path,
    predictions: Path,
    anticipation: Path,
    manifests: list[Path] | None = None,
) -> int:
    """Every trial of one participant through every fold in ``folds``, both modes, every classifier.

    ``folds``: the fold folders that predict this participant (the paper's
    first). Returns the number of trials. When the participant's manifests
    show every file rejected, the empty replay folder says so
    (:data:`~carefulness.pipeline.manifest.NO_TRIALS`).

    Raises:
        StageError: the tables hold no trial and the participant's
            ``manifests`` (ingest, kinematics) do not show every file rejected,
            or they hold other trials than the manifests accepted
            (:func:`~carefulness.pipeline.manifest.check_trials`).
    """
    offline = read_parquet(steps)
    causal = read_parquet(stream)
    if offline.height:
        require_columns(offline, steps, names(TRIALS))
        require_columns(causal, stream, names(STREAM))
    if not folds:
        raise StageError("no fold to replay with (the paper's fold at least)")
    fold_files = [load_fold(f) for f in folds]
    found = set(offline.select(*TRIAL_KEY).unique().iter_rows()) if offline.height else set()
    check_trials(found, steps, manifests, "replay")
    streamed = set(causal.select(*TRIAL_KEY).unique().iter_rows()) if causal.height else set()
    if streamed != found:
        raise StageError(f"holds the streams of {len(streamed)} trials, {steps} the steps of {len(found)}; "
                         "rerun the kinematics stage", path=stream)
    replay_dir = Path(replay_dir)
    replay_dir.mkdir(parents=True, exist_ok=True)
    if not found and manifests is not None:  # every file rejected: the robot stage may take an empty folder
        write_no_trials(replay_dir, manifests)
    dt = float(get(cfg, "classifier.dt"))
    ct = float(get(cfg, "classifier.llr_correlation_time_s"))
    pred_rows: list[dict[str, Any]] = []
    ant_rows: list[dict[str, Any]] = []
    tests = {"causal": inputs_from(causal, "causal"), "offline": inputs_from(offline, "offline")}
    meta = offline.group_by(list(TRIAL_KEY)).agg(pl.col("synthetic").first(), pl.col("task").first(),
                                                 pl.col("label").first()) if offline.height else None
    synthetic = {tuple(r[:4]): bool(r[4]) for r in meta.iter_rows()} if meta is not None else {}
    paper_split = {tuple(r[:4]): split_of(r[0], r[1], r[5], r[6], cfg) for r in meta.iter_rows()} if meta is not None else {}
    recording_outs: dict[str, ClassifierOutput] = {}
    for ff in fold_files:
        if ff.untrained is not None:
            warn(f"fold {ff.name} was not trained ({ff.untrained}): its trials here have no prediction from it")
            continue
        models, hp = ff.models, ff.hyperparameters
        split = paper_split if ff.name == PAPER_FOLD else {
            k: ("unlabelled" if v == "unlabelled" else "pick-place" if v == "pick-place" else "lopo")
            for k, v in paper_split.items()}
        for mode in MODES:
            test = tests[mode]
            if not test:
                continue
            outs = run_classifiers(models, hp, ff.training(mode), test, dt=dt, correlation_time_s=ct)
            a, b = _rows(test, outs, ff.name, mode, split, synthetic)
            pred_rows += a
            ant_rows += b
            if ff.name == PAPER_FOLD and mode == "causal":
                recording_outs = outs
    by_key = {t.key: (i, t) for i, t in enumerate(tests["causal"])}
    if causal.height:
        for key, g in causal.sort([*TRIAL_KEY, "step"]).group_by(list(TRIAL_KEY), maintain_order=True):
            key = tuple(str(k) for k in key)
            i, tr = by_key.get(key, (0, None))
            table = _replay_table(g, tr, recording_outs if tr is not None else {}, i)
            write_parquet(table, replay_dir / key[1] / key[2] / f"{key[3]}.parquet")
    pschema, aschema = polars_schema(PREDICTIONS), polars_schema(ANTICIPATION)
    write_parquet(pl.DataFrame(pred_rows, schema=pschema) if pred_rows else pl.DataFrame(schema=pschema), predictions)
    write_parquet(pl.DataFrame(ant_rows, schema=aschema) if ant_rows else pl.DataFrame(schema=aschema), anticipation)
    return len(tests["offline"])
