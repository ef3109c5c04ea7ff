"""Models (``workflow/rules/models.smk``): per fold, the training set, the selected settings and the SEDS models.

A *fold* (:func:`carefulness.split.folds`) is who trains: the paper's split
(3 participants with the red cup) or, for leave-one-participant-out, every
participant of the pool but one. Per fold:

* :func:`~carefulness.pipeline.folds.fold_data` (its own module, so its
  jobs start without the model libraries): the labelled trials of the fold's
  participants (offline steps and causal streams), from their own tables only;
* :func:`select_and_fit`: every setting chosen by leave-one-participant-out
  over the fold's training participants only (the SEDS objective and K by
  the held-out conditional log-density; then, with the inner models, the
  paper's eps and commitment, the LLR's commitment, the baselines'
  regularisation, the transfer classifier's regularisation, calibration and
  commitment, by the inner folds' causal predictions), then one SEDS model
  per label fitted on all the fold's trials with the chosen K and objective.
  The chosen values go to ``selection.json`` and are used from there; every
  inner score goes to ``selection.csv``.

Nothing here ever reads a trial of a participant the fold holds out.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.config import get
from carefulness.ds import SEDS
from carefulness.io import atomic
from carefulness.io.modelfile import save_model, save_untrained
from carefulness.io.tables import read_parquet, write_csv
from carefulness.pipeline.classify import (
    ClassifierOutput,
    Hyperparameters,
    TrialInput,
    balanced_accuracy,
    inputs_from,
    output_of,
    run_classifiers,
)
from carefulness.pipeline.folds import fold_data, missing_labels, untrainable
from carefulness.progress import progress
from carefulness.schema import STREAM, TRIAL_KEY, TRIALS, names
from carefulness.split import Fold
from carefulness.trial import LABELS

__all__ = ["fit_sedss", "fold_data", "select_and_fit"]


def _data_sha256(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    return h.hexdigest()


#: ``selection.csv``: every inner score of a fold's selection (the setting's value given the ones chosen before).
SELECTION_SCORES = {"fold": pl.String, "setting": pl.String, "value": pl.String, "given": pl.String,
                    "score": pl.String, "result": pl.Float64}


def fit_sedss(train: pl.DataFrame, n_components: int, objective: str, seed: int, subsample: int) -> list[SEDS]:
    """One SEDS model per label (LABELS order) on the offline steps ``train``, every ``subsample``-th sample of each trial."""
    models = []
    for label in LABELS:
        d = train.filter((pl.col("label") == label) & ((pl.col("step") % subsample) == 0)).sort([*TRIAL_KEY, "step"])
        X, Xd = d["x"].to_numpy()[:, None], d["xdot"].to_numpy()[:, None]
        models.append(SEDS(n_components=n_components, objective=objective, random_state=seed).fit(X, Xd))
    return models


def _heldout_logdensity(models: list[SEDS], test: pl.DataFrame) -> tuple[float, int]:
    total, n = 0.0, 0
    for label, m in zip(LABELS, models):
        d = test.filter(pl.col("label") == label)
        if d.height:
            total += float(np.sum(m.conditional_logpdf(d["x"].to_numpy()[:, None], d["xdot"].to_numpy()[:, None])))
            n += d.height
    return total, n


def _truth(trials: list[TrialInput]) -> np.ndarray:
    return np.array([LABELS.index(t.label) for t in trials])


def _scores(out: Any, truth: np.ndarray) -> tuple[float, float]:
    """(balanced accuracy of the final label, balanced share decided and right) of one classifier output."""
    decided_right = np.where(out.decision_step >= 0, out.decision_label, -1)
    return balanced_accuracy(out.final_label, truth), balanced_accuracy(decided_right, truth)


def _grid(cfg: dict[str, Any], key: str) -> list[Any]:
    return list(get(cfg, f"selection.{key}"))


def select_and_fit(
    fold: Fold, train_steps: Path, train_stream: Path, cfg: dict[str, Any], out_dir: Path
) -> dict[str, Any]:
    """Choose every setting by leave-one-participant-out over the fold's training participants; fit the models.

    Writes ``<out_dir>/models/{not_careful,careful}.json``,
    ``<out_dir>/selection.json`` (the chosen values) and
    ``<out_dir>/selection.csv`` (every inner score). Returns the chosen values.
    """
    out_dir = Path(out_dir)
    steps = read_parquet(train_steps, names(TRIALS))
    stream = read_parquet(train_stream, names(STREAM))
    seed = int(get(cfg, "seed"))
    sub = int(get(cfg, "models.subsample"))
    dt = float(get(cfg, "classifier.dt"))
    ct = float(get(cfg, "classifier.llr_correlation_time_s"))
    why = untrainable(fold, steps)
    if why is not None:
        return _write_untrained(fold, why, out_dir)
    # the inner folds: each training participant held out in turn, where the others still have both labels
    everyone = sorted(steps["participant"].unique().to_list())
    people = [h for h in everyone if not missing_labels(steps.filter(pl.col("participant") != h))]
    if len(people) < 2:
        people = []
    rows: list[dict[str, Any]] = []
    grid_sedss = list(itertools.product(_grid(cfg, "objective"), _grid(cfg, "n_components")))
    # 1. SEDS objective and K: held-out conditional log-density, pooled over the inner folds
    inner_models: dict[tuple[str, int, str], list[SEDS]] = {}
    with progress(f"select {fold.name}", len(grid_sedss) * max(1, len(people))) as bar:
        for objective, k in grid_sedss:
            tot, n = 0.0, 0
            for h in people:
                ms = fit_sedss(steps.filter(pl.col("participant") != h), int(k), objective, seed, sub)
                inner_models[(objective, int(k), h)] = ms
                a, b = _heldout_logdensity(ms, steps.filter(pl.col("participant") == h))
                tot, n = tot + a, n + b
                bar.advance(f"{objective} K={k} without {h}")
            rows.append({"fold": fold.name, "setting": "objective, n_components", "value": f"{objective}, {k}",
                         "given": "", "score": "heldout_mean_cond_logdensity", "result": tot / n if n else math.nan})
    scored = [r for r in rows if np.isfinite(r["result"])]
    if scored:
        best = max(scored, key=lambda r: r["result"])  # ties: the first (grid order)
        objective, k = best["value"].split(", ")[0], int(best["value"].split(", ")[1])
    else:  # fewer than two participants to hold out: nothing to choose on
        objective, k = str(_grid(cfg, "objective")[0]), int(_grid(cfg, "n_components")[0])
    first = {key: _grid(cfg, key)[0] for key in ("eps", "paper_commit", "llr_commit", "baseline_C", "baseline_commit",
                                                  "transfer_C", "transfer_calibration", "transfer_commit")}
    hp = Hyperparameters(n_components=k, **first)  # kept only without inner folds (a single participant)
    # 2. classifier settings: the inner folds' causal predictions with the chosen models
    inner = []
    for h in people:
        tr = inputs_from(stream.filter(pl.col("participant") != h), "causal")
        te = inputs_from(stream.filter(pl.col("participant") == h), "causal")
        if te:
            inner.append((inner_models[(objective, k, h)], tr, te))
    truth = np.concatenate([_truth(te) for _, _, te in inner]) if inner else np.zeros(0)

    def pooled(which: str, **changes: Any) -> Any:
        """One classifier over every inner fold, with ``hp`` changed by ``changes``: concatenated outputs."""
        outs = [run_classifiers(ms, Hyperparameters(**{**hp.as_dict(), **changes}), tr, te, dt=dt,
                                correlation_time_s=ct, which=(which,))[which] for ms, tr, te in inner]
        return outs

    def cat(outs: list[Any], field_: str) -> np.ndarray:
        return np.concatenate([getattr(o, field_) for o in outs])

    def choose(which: str, key: str, values: list[Any], score: int, fixed: dict[str, Any],
               scored: bool = False) -> Any:
        """The value of ``key`` (among ``values``) with the best pooled inner score; the classifier is run once
        per value, or once in all when ``key`` is its commitment threshold (decisions are re-derived).
        ``scored``: run a grid of one value too (another setting is chosen on its score)."""
        if len(values) == 1 and not scored:  # a grid of one value is a setting, not a choice: nothing to run
            return values[0]
        results = []
        base = pooled(which, **fixed) if key.endswith("_commit") else None
        for v in values:
            if base is not None:
                outs = [output_of(o.p, float(v)) for o in base]
            else:
                outs = pooled(which, **{**fixed, key: v})
            o = ClassifierOutput(p=[], final_label=cat(outs, "final_label"), decision_step=cat(outs, "decision_step"),
                                 decision_label=cat(outs, "decision_label"), decision_p=cat(outs, "decision_p"),
                                 lock_in=cat(outs, "lock_in"))
            s_ = _scores(o, truth)[score]
            results.append((v, s_))
            rows.append({"fold": fold.name, "setting": key, "value": str(v),
                         "given": ", ".join(f"{k} {fv}" for k, fv in fixed.items()),
                         "score": ("balanced_accuracy_at_end", "balanced_decided_and_right")[score], "result": s_})
        return max(results, key=lambda r: r[1])[0] if results else values[0]

    if inner:
        with progress(f"select classifiers {fold.name}", 6) as bar:
            eps = choose("paper", "eps", _grid(cfg, "eps"), 0, {})
            paper_commit = choose("paper", "paper_commit", _grid(cfg, "paper_commit"), 1, {"eps": eps})
            bar.advance(f"paper: eps {eps}, commit {paper_commit}")
            llr_commit = choose("llr", "llr_commit", _grid(cfg, "llr_commit"), 1, {})
            bar.advance(f"llr: commit {llr_commit}")
            baseline_C = choose("baseline", "baseline_C", _grid(cfg, "baseline_C"), 0, {})
            baseline_commit = choose("baseline", "baseline_commit", _grid(cfg, "baseline_commit"), 1,
                                     {"baseline_C": baseline_C})
            bar.advance(f"baseline: C {baseline_C}, commit {baseline_commit}")
            best_tc, best_s = None, -1.0
            calibrations = _grid(cfg, "transfer_calibration")
            for cal in calibrations:
                c = choose("transfer", "transfer_C", _grid(cfg, "transfer_C"), 0, {"transfer_calibration": cal},
                           scored=len(calibrations) > 1)
                s = next((r["result"] for r in reversed(rows) if r["setting"] == "transfer_C"
                          and r["value"] == str(c)), math.nan)
                rows.append({"fold": fold.name, "setting": "transfer_calibration", "value": str(cal),
                             "given": f"transfer_C {c}", "score": "balanced_accuracy_at_end", "result": s})
                if best_tc is None or s > best_s + 1e-12:  # a grid of one calibration: it holds unscored
                    best_tc, best_s = (c, cal), s
            bar.advance(f"transfer: C {best_tc[0]}, calibration {best_tc[1]}")
            transfer_commit = choose("transfer", "transfer_commit", _grid(cfg, "transfer_commit"), 1,
                                     {"transfer_C": best_tc[0], "transfer_calibration": best_tc[1]})
            bar.advance(f"transfer: commit {transfer_commit}")
        hp = Hyperparameters(n_components=k, eps=float(eps), paper_commit=float(paper_commit),
                             llr_commit=float(llr_commit), baseline_C=float(baseline_C),
                             baseline_commit=float(baseline_commit), transfer_C=float(best_tc[0]),
                             transfer_calibration=str(best_tc[1]), transfer_commit=float(transfer_commit))
    # 3. the fold's models, on all its trials
    models = fit_sedss(steps, k, objective, seed, sub)
    for label, m in zip(LABELS, models):
        d = steps.filter(pl.col("label") == label)
        keys = sorted({f"{p}/{o}/{c}/{t}" for p, o, c, t in d.select(*TRIAL_KEY).unique().iter_rows()})
        dd = d.filter((pl.col("step") % sub) == 0).sort([*TRIAL_KEY, "step"])
        save_model(m, out_dir / "models" / f"{label}.json", provenance={
            "label": label, "fold": fold.name, "training_trials": keys, "n_trials": len(keys),
            "n_samples": dd.height, "subsample": sub,
            "data_sha256": _data_sha256(dd["x"].to_numpy(), dd["xdot"].to_numpy()),
            "participants": list(fold.participants), "objects": None if fold.objects is None else list(fold.objects),
            "synthetic": bool(d["synthetic"].any()), "seed": seed,
        })
    chosen = {"fold": fold.name, "participants": list(fold.participants),
              "objects": None if fold.objects is None else list(fold.objects), "objective": objective,
              "selected_by": "leave-one-participant-out over the fold's training participants"
                             if people else "the grids' first values (fewer than two participants to hold out)",
              # a setting whose grid holds a single value is set by the config, not chosen
              "set_not_chosen": sorted(k for k in ("objective", "n_components", "eps", "paper_commit", "llr_commit",
                                                   "baseline_C", "baseline_commit", "transfer_C",
                                                   "transfer_calibration", "transfer_commit")
                                       if len(_grid(cfg, k)) == 1),
              **hp.as_dict()}
    atomic.write_text(out_dir / "selection.json", json.dumps(chosen, indent=2, sort_keys=True) + "\n")
    write_csv(pl.DataFrame(rows, schema=SELECTION_SCORES),
              out_dir / "selection.csv", float_precision=4)
    return chosen


def _write_untrained(fold: Fold, why: str, out_dir: Path) -> dict[str, Any]:
    """An untrained fold's files: a file per model saying why, ``selection.json`` with ``untrained``, no scores."""
    prov = {"fold": fold.name, "participants": list(fold.participants),
            "objects": None if fold.objects is None else list(fold.objects)}
    for label in LABELS:
        save_untrained(out_dir / "models" / f"{label}.json", why, provenance={"label": label, **prov})
    chosen = {**prov, "untrained": why}
    atomic.write_text(out_dir / "selection.json", json.dumps(chosen, indent=2, sort_keys=True) + "\n")
    write_csv(pl.DataFrame(schema=SELECTION_SCORES),
              out_dir / "selection.csv", float_precision=4)
    return chosen
