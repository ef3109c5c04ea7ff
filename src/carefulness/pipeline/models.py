"""Models (``workflow/rules/models.smk``): the training set, one SEDS model per label, and the evidence for their settings.

* :func:`train_set`: the training split's steps, from the training participants' tables only.
* :func:`fit_models`: one SEDS dynamical system per label on the training split.
* :func:`model_selection`: K and the SEDS objective by leave-one-participant-out on the training split.
* :func:`classifier_sweep`: how the paper's ``eps`` and the LLR threshold behave on the training split.

None of these ever reads a test trial.
"""

from __future__ import annotations

import hashlib
from pathlib import Path
from typing import Any

import numpy as np
import polars as pl

from carefulness.belief import PaperClassifier, SequentialLLRClassifier
from carefulness.config import get
from carefulness.ds import SEDS, select_n_components_bic
from carefulness.errors import StageError
from carefulness.io.modelfile import save_model
from carefulness.io.tables import concat_parquet, read_parquet, write_csv, write_parquet
from carefulness.pipeline.replay import build_classifiers, trial_arrays
from carefulness.progress import progress
from carefulness.schema import TRIAL_KEY, TRIALS, names
from carefulness.split import TRAIN, split_expr
from carefulness.trial import CONDITION_LABELS, LABELS

__all__ = ["classifier_sweep", "fit_models", "model_selection", "train_set"]


def _data_sha256(*arrays: np.ndarray) -> str:
    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    return h.hexdigest()


def train_set(steps: list[Path], cfg: dict[str, Any], out: Path) -> int:
    """The training split's steps (from the training participants' tables only).

    Reading only the training participants' files keeps the models (and every
    job that uses them) untouched when a test participant is added.
    Returns the number of training trials.

    Raises:
        StageError: the training split holds no accepted trial.
    """
    df = concat_parquet(steps, required=names(TRIALS))
    if df.height:
        df = df.with_columns(split_expr(cfg)).filter(
            (pl.col("split") == TRAIN) & pl.col("label").is_in(list(LABELS))
        ).drop("split")
    if not df.height:
        train = get(cfg, "split.train")
        raise StageError(
            f"no accepted training trial: participants {', '.join(train['participants'])} with objects "
            f"{', '.join(train['objects'])} have none (every file rejected? results/ingest/rejected.tsv lists "
            "each with its reason)")
    write_parquet(df, out)
    return df.select(*TRIAL_KEY).unique().height if df.height else 0


def fit_models(trials: str | Path, cfg: dict[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """Fit one SEDS model per label on the training split; write ``<out_dir>/<label>.json``.

    The training split comes from the config (:mod:`carefulness.split`); the
    number of components and the objective from ``models``. Returns a dict of
    per-label fit facts (also stored in each model file's provenance).

    Raises:
        StageError: no training trial of a label.
    """
    df = read_parquet(trials, names(TRIALS)).with_columns(split_expr(cfg))
    train = df.filter((pl.col("split") == TRAIN) & pl.col("label").is_in(list(LABELS)))
    out_dir = Path(out_dir)
    seed = int(get(cfg, "seed"))
    objective = get(cfg, "models.objective")
    k_cfg = get(cfg, "models.n_components")
    facts: dict[str, Any] = {}
    with progress("fit", len(LABELS)) as bar:
        for label in LABELS:
            d = train.filter(pl.col("label") == label).sort([*TRIAL_KEY, "step"])
            if d.height == 0:
                raise StageError(
                    f"no training trials with label {label!r}: check split.train in the config "
                    f"(participants {get(cfg, 'split.train.participants')}, objects {get(cfg, 'split.train.objects')})",
                    path=trials,
                )
            X = d["x"].to_numpy().reshape(-1, 1)
            Xd = d["xdot"].to_numpy().reshape(-1, 1)
            if k_cfg == "bic":
                k, _table = select_n_components_bic(
                    X, Xd, range(1, int(get(cfg, "models.max_components")) + 1), objective=objective,
                    random_state=seed,
                )
            else:
                k = int(k_cfg)
            model = SEDS(n_components=k, objective=objective, random_state=seed).fit(X, Xd)
            keys = sorted({f"{p}/{o}/{c}/{t}" for p, o, c, t in d.select(*TRIAL_KEY).iter_rows()})
            provenance = {
                "label": label,
                "training_trials": keys,
                "n_trials": len(keys),
                "n_samples": int(X.shape[0]),
                "data_sha256": _data_sha256(X, Xd),
                "split": {"participants": get(cfg, "split.train.participants"),
                          "objects": get(cfg, "split.train.objects")},
                "synthetic": bool(d["synthetic"].any()),
                "seed": seed,
            }
            save_model(model, out_dir / f"{label}.json", provenance=provenance)
            facts[label] = {"n_components": k, "n_trials": len(keys), "n_samples": int(X.shape[0])}
            bar.advance(f"{label}: K={k}")
    return facts


def model_selection(train: Path, cfg: dict[str, Any], out: Path) -> pl.DataFrame:
    """Leave-one-participant-out on the training split: K and objective, by held-out fit.

    For each objective and K in 1..``models.max_components``, fits each label's
    model on all training participants but one and scores the held-out
    participant's trials: velocity RMSE [m/s] of f(x) against xdot, and the
    mean conditional log-density of xdot given x. Never touches the test set.
    """
    df = read_parquet(train, names(TRIALS))
    seed = int(get(cfg, "seed"))
    people = sorted(df["participant"].unique().to_list())
    rows = []
    k_max = int(get(cfg, "models.max_components"))
    objectives = ("likelihood", "mse")
    with progress("model selection", len(objectives) * k_max) as bar:
        for objective in objectives:
            for k in range(1, k_max + 1):
                sq, ll, n = 0.0, 0.0, 0
                for held in people:
                    for label in LABELS:
                        fit_d = df.filter((pl.col("participant") != held) & (pl.col("label") == label))
                        test_d = df.filter((pl.col("participant") == held) & (pl.col("label") == label))
                        if fit_d.height == 0 or test_d.height == 0:
                            continue
                        m = SEDS(n_components=k, objective=objective, random_state=seed).fit(
                            fit_d["x"].to_numpy()[:, None], fit_d["xdot"].to_numpy()[:, None]
                        )
                        X, Y = test_d["x"].to_numpy()[:, None], test_d["xdot"].to_numpy()[:, None]
                        sq += float(np.sum((m.velocity(X) - Y) ** 2))
                        ll += float(np.sum(m.conditional_logpdf(X, Y)))
                        n += X.shape[0]
                rows.append({
                    "objective": objective, "n_components": k, "n_heldout_samples": n,
                    "heldout_velocity_rmse_m_s": round(float(np.sqrt(sq / max(n, 1))), 5),
                    "heldout_mean_cond_loglik": round(ll / max(n, 1), 4),
                })
                bar.advance(f"{objective} K={k}")
    frame = pl.DataFrame(rows)
    write_csv(frame, out, float_precision=5)
    return frame


def classifier_sweep(models_dir: Path, train: Path, cfg: dict[str, Any], out: Path) -> pl.DataFrame:
    """How the paper's ``eps`` and the LLR threshold behave, on the training split only.

    For a grid of values around the config's, replays the training trials and
    reports accuracy, the median decision step and how many trials reach a
    confident belief (|b - 0.5| >= 0.45). This is the evidence behind the
    config's values; it never looks at the test set.
    """
    models = build_classifiers(models_dir, train, cfg)["models"]
    xs, xds, ts, ids = trial_arrays(read_parquet(train, names(TRIALS)))
    y = np.array([LABELS.index(CONDITION_LABELS[i[2]]) for i in ids])
    dt = float(get(cfg, "classifier.dt"))
    rows = []
    eps0 = float(get(cfg, "classifier.eps"))
    for eps in sorted({eps0, *(eps0 * f for f in (0.1, 0.3, 3.0, 10.0, 30.0, 100.0))}):
        r = PaperClassifier(models, eps=eps, dt=dt).replay_batch(xs, xds, times=ts)
        conf = np.abs(r.proba[:, :, 1] - 0.5) >= 0.45
        reached = conf.any(axis=1)
        rows.append({
            "classifier": "paper", "parameter": "eps", "value": round(eps, 6),
            "accuracy": round(float(np.mean(r.final_label == y)), 4),
            "median_decision_step": float(np.median(r.decision_step)),
            "frac_confident": round(float(reached.mean()), 4),
        })
    th0 = float(get(cfg, "classifier.llr_threshold"))
    for th in sorted({th0, 1.0, 2.3, 6.9, 9.2}):
        r = SequentialLLRClassifier(models, threshold=th, dt=dt,
                                    correlation_time_s=float(get(cfg, "classifier.llr_correlation_time_s"))
                                    ).replay_batch(xs, xds, times=ts)
        rows.append({
            "classifier": "llr", "parameter": "threshold", "value": round(th, 6),
            "accuracy": round(float(np.mean(r.final_label == y)), 4),
            "median_decision_step": float(np.median(r.decision_step)),
            "frac_confident": round(float(np.mean(r.committed)), 4),
        })
    frame = pl.DataFrame(rows)
    write_csv(frame, out, float_precision=4)
    return frame
