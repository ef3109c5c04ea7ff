"""The workflow's stages as functions over files: what each CLI command runs.

Each stage reads the previous stage's files and writes its own atomically.
A bad input file never stops the other trials and is never dropped: it gets a
row, with its reason, in the stage's manifest, and the manifests end up in
``results/ingest/rejected.tsv``. With ``strict: true`` the first bad file is
fatal instead.
"""

from __future__ import annotations

import csv
import io as _io
import os
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from carefulness import atomic
from carefulness.config import get

MANIFEST_COLUMNS = (
    "participant",
    "object",
    "condition",
    "trial",
    "source",
    "stage",
    "status",
    "reason",
    "output",  # the stage's output file, relative to the manifest's folder
)


class StrictModeError(RuntimeError):
    """A file was rejected while ``strict: true``; fix or remove the file, or set strict: false."""


@dataclass
class ManifestRow:
    participant: str
    object: str
    condition: str
    trial: str
    source: str
    stage: str
    status: str  # "accepted" or "rejected"
    reason: str = ""
    output: str = ""

    def as_list(self) -> list[str]:
        return [
            str(getattr(self, c)).replace("\t", " ").replace("\r", " ").replace("\n", " ") for c in MANIFEST_COLUMNS
        ]


def write_parquet(frame: Any, path: str | Path) -> None:
    """Write a polars frame as Parquet atomically, without statistics (byte-stable)."""
    with atomic.atomic_path(path) as tmp:
        frame.write_parquet(tmp, statistics=False)


def concat_parquet(paths: list[Path], empty: Any = None) -> Any:
    """The non-empty Parquet tables among ``paths``, in sorted path order, as one frame.

    ``empty`` is returned when there are none (default: an empty frame).
    """
    import polars as pl

    frames = [pl.read_parquet(p) for p in sorted(paths)]
    frames = [f for f in frames if f.height]
    if not frames:
        return pl.DataFrame() if empty is None else empty
    return pl.concat(frames, how="vertical")


def write_tsv(path: str | Path, rows: list[ManifestRow]) -> None:
    """Write manifest rows as TSV (header first), atomically, in a stable order."""
    buf = _io.StringIO()
    w = csv.writer(buf, delimiter="\t", lineterminator="\n", quoting=csv.QUOTE_MINIMAL)
    w.writerow(MANIFEST_COLUMNS)
    for r in sorted(rows, key=lambda r: (r.participant, r.object, r.condition, r.trial, r.source, r.stage)):
        w.writerow(r.as_list())
    atomic.write_text(path, buf.getvalue())


def read_tsv(path: str | Path) -> list[ManifestRow]:
    with open(path, encoding="utf-8", newline="") as fh:
        r = csv.reader(fh, delimiter="\t")
        header = next(r)
        if tuple(header) != MANIFEST_COLUMNS:
            raise ValueError(f"{path}: not a carefulness manifest (header {header})")
        return [ManifestRow(*row) for row in r]


def reader_limits(cfg: dict[str, Any]) -> dict[str, Any]:
    """The readers' validation bounds from the config's ``ingest`` section (keyword arguments of read_trial)."""
    return {
        "max_gap_s": float(get(cfg, "ingest.max_gap_s")),
        "min_samples": int(get(cfg, "ingest.min_samples")),
        "max_file_mb": float(get(cfg, "ingest.max_file_mb")),
    }


def participant_row(logs_root: Path, participant: str) -> dict[str, str]:
    """The participant's row of ``<logs>/participants.tsv``."""
    from carefulness.io.layout import read_participants

    rows = read_participants(logs_root / "participants.tsv")
    for row in rows:
        if row["participant"] == participant:
            return row
    from carefulness.io.errors import LogFormatError

    raise LogFormatError(logs_root / "participants.tsv", f"no row for participant {participant!r}; add one")


def ingest_participant(
    logs_root: str | Path,
    participant: str,
    cfg: dict[str, Any],
    out_dir: str | Path,
    manifest: str | Path,
    *,
    task: str | None = None,
    synthetic: bool | None = None,
) -> list[ManifestRow]:
    """Read every log file of one participant into ``<out_dir>/<object>/<condition>/<trial>.mcap``.

    ``task`` and ``synthetic`` default to the participant's row of
    ``participants.tsv`` (the workflow passes them, so editing another row
    does not rerun this participant).

    Returns (and writes to ``manifest``) one row per file: accepted with its
    MCAP path, or rejected with the reader's message.
    """
    from carefulness import mcaplog
    from carefulness.io import read_trial
    from carefulness.io.errors import LogFormatError
    from carefulness.io.layout import discover_trials, identity_from_path

    logs_root = Path(logs_root)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if task is None or synthetic is None:
        row = participant_row(logs_root, participant)
        task = row["task"] if task is None else task
        synthetic = bool(row.get("synthetic", False)) if synthetic is None else synthetic
    body = get(cfg, f"tasks.{task}.body")
    strict = bool(cfg.get("strict", False))
    rows: list[ManifestRow] = []
    for path in discover_trials(logs_root, participant):
        rel = path.relative_to(logs_root).as_posix()
        ident = identity_from_path(path, logs_root)
        if ident is None:
            err = LogFormatError(path, "path does not follow <participant>/<object>/<condition>/<trial>.<ext>")
            if strict:
                raise StrictModeError(str(err))
            rows.append(ManifestRow(participant, "", "", path.stem, rel, "ingest", "rejected", str(err)))
            continue
        base = ManifestRow(ident.participant, ident.object, ident.condition, ident.trial, rel, "ingest", "accepted")
        try:
            trial = read_trial(
                path,
                body=body,
                identity=ident,
                task=task,
                synthetic=synthetic,
                **reader_limits(cfg),
            )
        except LogFormatError as err:
            if strict:
                raise StrictModeError(str(err)) from None
            base.status, base.reason = "rejected", str(err)
            rows.append(base)
            continue
        # Store the path relative to the logs root, so the outputs do not
        # depend on where the logs folder is.
        trial = trial.with_(source_path=rel)
        out = out_dir / ident.object / ident.condition / f"{ident.trial}.mcap"
        try:
            mcaplog.write_trial(trial, out, raw=path.read_bytes(), raw_name=path.name)
        except ValueError as err:  # e.g. times an MCAP log cannot hold
            reason = f"{path}: cannot be stored as an MCAP trial: {err}"
            if strict:
                raise StrictModeError(reason) from None
            base.status, base.reason = "rejected", reason
            rows.append(base)
            continue
        # Relative to the manifest's folder, so the manifest does not depend on
        # where the results folder is.
        base.output = Path(os.path.relpath(out, Path(manifest).parent)).as_posix()
        rows.append(base)
    write_tsv(manifest, rows)
    return rows


def kinematics_participant(
    manifest: str | Path,
    cfg: dict[str, Any],
    steps_out: str | Path,
    summary_out: str | Path,
    manifest_out: str | Path,
) -> list[ManifestRow]:
    """Segment and differentiate every accepted trial of one ingest manifest.

    Writes the per-step table and the per-trial summary as Parquet and a
    manifest row per trial (a trial the kinematics cannot use is rejected with
    the reason, never dropped).
    """
    import polars as pl

    from carefulness import mcaplog
    from carefulness.kinematics import KinematicsError, KinematicsParams, summary_frame, trials_frame

    strict = bool(cfg.get("strict", False))
    rows: list[ManifestRow] = []
    done = []
    params_by_task: dict[str, Any] = {}
    for r in read_tsv(manifest):
        if r.status != "accepted":
            continue
        trial = mcaplog.read_trial(Path(manifest).parent / r.output)
        if trial.task not in params_by_task:
            params_by_task[trial.task] = KinematicsParams.from_config(cfg, trial.task)
        row = ManifestRow(r.participant, r.object, r.condition, r.trial, r.source, "kinematics", "accepted", "", "")
        try:
            seg = params_by_task[trial.task].process(trial)
        except KinematicsError as err:
            if strict:
                raise StrictModeError(f"{r.source}: {err}") from None
            row.status, row.reason = "rejected", f"{r.source}: {err}"
            rows.append(row)
            continue
        done.append((trial, seg))
        rows.append(row)
    steps = trials_frame(done) if done else None
    summary = summary_frame(done) if done else None
    for frame, out in ((steps, steps_out), (summary, summary_out)):
        write_parquet(pl.DataFrame() if frame is None else frame, out)
    write_tsv(manifest_out, rows)
    return rows


def collect(
    steps: list[Path],
    summaries: list[Path],
    manifests: list[Path],
    trials_out: Path,
    summary_out: Path,
    rejected_out: Path,
) -> tuple[int, int]:
    """Concatenate the per-participant tables; list every rejected file in one TSV.

    Returns (number of accepted trials, number of rejected files).
    """
    trials, summary = concat_parquet(steps), concat_parquet(summaries)
    write_parquet(trials, trials_out)
    write_parquet(summary, summary_out)
    rejected = [r for m in manifests for r in read_tsv(m) if r.status != "accepted"]
    write_tsv(rejected_out, rejected)
    return summary.height, len(rejected)


def _data_sha256(*arrays: Any) -> str:
    import hashlib

    import numpy as np

    h = hashlib.sha256()
    for a in arrays:
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    return h.hexdigest()


def fit_models(trials: str | Path, cfg: dict[str, Any], out_dir: str | Path) -> dict[str, Any]:
    """Fit one SEDS model per label on the training split; write ``<out_dir>/<label>.json``.

    The training split comes from the config (:mod:`carefulness.split`); the
    number of components and the objective from ``models``. Returns a dict of
    per-label fit facts (also stored in each model file's provenance).
    """
    import polars as pl

    from carefulness.ds import SEDS, save_model, select_n_components_bic
    from carefulness.split import TRAIN, split_expr
    from carefulness.trial import LABELS

    df = pl.read_parquet(trials).with_columns(split_expr(cfg))
    train = df.filter((pl.col("split") == TRAIN) & pl.col("label").is_in(list(LABELS)))
    out_dir = Path(out_dir)
    seed = int(get(cfg, "seed"))
    objective = get(cfg, "models.objective")
    k_cfg = get(cfg, "models.n_components")
    facts: dict[str, Any] = {}
    for label in LABELS:
        d = train.filter(pl.col("label") == label).sort(["participant", "object", "condition", "trial", "step"])
        if d.height == 0:
            raise ValueError(
                f"no training trials with label {label!r}: check split.train in the config "
                f"(participants {get(cfg, 'split.train.participants')}, objects {get(cfg, 'split.train.objects')})"
            )
        X = d["x"].to_numpy().reshape(-1, 1)
        Xd = d["xdot"].to_numpy().reshape(-1, 1)
        if k_cfg == "bic":
            k, _table = select_n_components_bic(
                X, Xd, range(1, int(get(cfg, "models.max_components")) + 1), objective=objective, random_state=seed
            )
        else:
            k = int(k_cfg)
        model = SEDS(n_components=k, objective=objective, random_state=seed).fit(X, Xd)
        keys = sorted({f"{p}/{o}/{c}/{t}" for p, o, c, t in d.select("participant", "object", "condition", "trial").iter_rows()})
        provenance = {
            "label": label,
            "training_trials": keys,
            "n_trials": len(keys),
            "n_samples": int(X.shape[0]),
            "data_sha256": _data_sha256(X, Xd),
            "split": {"participants": get(cfg, "split.train.participants"), "objects": get(cfg, "split.train.objects")},
            "synthetic": bool(d["synthetic"].any()),
            "seed": seed,
        }
        save_model(model, out_dir / f"{label}.json", provenance=provenance)
        facts[label] = {"n_components": k, "n_trials": len(keys), "n_samples": int(X.shape[0])}
    return facts


def draw_figure(
    name: str,
    cfg: dict[str, Any],
    *,
    trials: Path,
    summary: Path,
    out: Path,
    table: Path | None = None,
    models: Path | None = None,
) -> None:
    """Fig. 2 (duration and peak speed) or Fig. 4 (demonstrations and learned DS)."""
    import polars as pl

    from carefulness import figures
    from carefulness.split import TRAIN, split_expr
    from carefulness.trial import LABELS

    summ = pl.read_parquet(summary).with_columns(split_expr(cfg))
    synthetic = bool(summ["synthetic"].any())
    if name == "fig2":
        data = summ.filter((pl.col("task") == "handover") & pl.col("label").is_in(list(LABELS)))
        stats = figures.fig2(data, out, synthetic)
        if table is not None:
            from carefulness.report import write_csv

            write_csv(stats, table)
    elif name == "fig4":
        if models is None:
            raise ValueError("fig4 needs --models")
        from carefulness.ds import load_model

        fitted = {label: load_model(Path(models) / f"{label}.json") for label in LABELS}
        steps = pl.read_parquet(trials).with_columns(split_expr(cfg))
        steps = steps.filter((pl.col("split") == TRAIN) & pl.col("label").is_in(list(LABELS)))
        figures.fig4(steps, fitted, out, synthetic)
    else:
        raise ValueError(f"unknown figure {name!r}: fig2 or fig4")


def train_set(steps: list[Path], cfg: dict[str, Any], out: Path) -> int:
    """The training split's steps (from the training participants' tables only).

    Reading only the training participants' files keeps the models (and every
    job that uses them) untouched when a test participant is added.
    Returns the number of training trials.
    """
    import polars as pl

    from carefulness.split import TRAIN, split_expr
    from carefulness.trial import LABELS

    df = concat_parquet(steps)
    if df.height:
        df = df.with_columns(split_expr(cfg)).filter(
            (pl.col("split") == TRAIN) & pl.col("label").is_in(list(LABELS))
        ).drop("split")
    write_parquet(df, out)
    return df.select("participant", "object", "condition", "trial").unique().height if df.height else 0


CLASSIFIERS = ("paper", "llr", "baseline")


def _trial_arrays(df: Any) -> tuple[list[Any], list[Any], list[Any], list[tuple[str, str, str, str]]]:
    """Split a step table into per-trial x, xdot, t arrays (sorted by key, then step)."""
    keys = ["participant", "object", "condition", "trial"]
    df = df.sort(keys + ["step"])
    xs, xds, ts, ids = [], [], [], []
    for key, g in df.group_by(keys, maintain_order=True):
        xs.append(g["x"].to_numpy())
        xds.append(g["xdot"].to_numpy())
        ts.append(g["t"].to_numpy())
        ids.append(tuple(str(k) for k in key))
    return xs, xds, ts, ids


def classifiers_from(models_dir: Path, train: Path, cfg: dict[str, Any]) -> dict[str, Any]:
    """The three classifiers of the report, built from the fitted models and the config."""
    import polars as pl

    from carefulness.belief import PaperClassifier, PrefixFeatureBaseline, SequentialLLRClassifier
    from carefulness.ds import load_model
    from carefulness.trial import CONDITION_LABELS, LABELS

    models = [load_model(Path(models_dir) / f"{label}.json") for label in LABELS]
    dt = float(get(cfg, "classifier.dt"))
    paper = PaperClassifier(models, eps=float(get(cfg, "classifier.eps")), dt=dt)
    llr = SequentialLLRClassifier(
        models,
        threshold=float(get(cfg, "classifier.llr_threshold")),
        dt=dt,
        correlation_time_s=float(get(cfg, "classifier.llr_correlation_time_s")),
    )
    tr = pl.read_parquet(train)
    xs, xds, ts, ids = _trial_arrays(tr)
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
) -> int:
    """Every trial of one participant through the three classifiers.

    Writes ``<replay_dir>/<object>/<condition>/<trial>.parquet`` (one row per
    step: x, xdot, position, both f_i(x), beliefs, error, LLR and the
    probabilities) and ``predictions`` (one row per trial and classifier).
    Returns the number of trials.
    """
    import numpy as np
    import polars as pl

    from carefulness.split import split_of
    from carefulness.trial import CONDITION_LABELS, LABELS

    df = pl.read_parquet(steps)
    replay_dir = Path(replay_dir)
    replay_dir.mkdir(parents=True, exist_ok=True)
    rows: list[dict[str, Any]] = []
    if df.height:
        clf = classifiers_from(models_dir, train, cfg)
        keys = ["participant", "object", "condition", "trial"]
        df = df.sort(keys + ["step"])
        xs, xds, ts, ids = _trial_arrays(df)
        res = {
            "paper": clf["paper"].replay_batch(xs, xds, times=ts),
            "llr": clf["llr"].replay_batch(xs, xds, times=ts),
            "baseline": clf["baseline"].replay_batch(xs, xds, times=ts),
        }
        ic = LABELS.index("careful")
        groups = df.partition_by(keys, maintain_order=True)
        for i, (ident, g) in enumerate(zip(ids, groups)):
            n = g.height
            p, o, c, t = ident
            task = g["task"][0]
            r_paper, r_llr, r_base = (res[k].trial(i) for k in CLASSIFIERS)
            table = g.select(
                "participant", "object", "condition", "trial", "label", "task", "synthetic",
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
            out = replay_dir / o / c / f"{t}.parquet"
            write_parquet(table, out)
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
    schema = prediction_schema()
    frame = pl.DataFrame(rows, schema=schema) if rows else pl.DataFrame(schema=schema)
    write_parquet(frame, predictions)
    return len(rows) // len(CLASSIFIERS)


def prediction_schema() -> dict[str, Any]:
    """Columns of the per-participant predictions (and of predictions.csv)."""
    import polars as pl

    return {
        "participant": pl.String,
        "object": pl.String,
        "condition": pl.String,
        "trial": pl.String,
        "task": pl.String,
        "synthetic": pl.Boolean,
        "split": pl.String,
        "true_label": pl.String,
        "classifier": pl.String,
        "predicted_label": pl.String,
        "decision_step": pl.Int64,
        "decision_time_s": pl.Float64,
        "p_careful": pl.Float64,
        "committed": pl.Boolean,
        "n_steps": pl.Int64,
        "duration_s": pl.Float64,
    }


def _load_replays(replay_dirs: list[Path]) -> dict[tuple[str, str, str, str], Any]:
    """Every per-trial replay table under the given per-participant folders, by trial key."""
    import polars as pl

    out = {}
    for d in sorted(Path(p) for p in replay_dirs):
        for f in sorted(d.glob("*/*/*.parquet")):
            g = pl.read_parquet(f)
            key = (d.name, f.parent.parent.name, f.parent.name, f.stem)
            out[key] = g
    return out


def read_predictions(paths: list[Path]) -> Any:
    import polars as pl

    return concat_parquet(paths, empty=pl.DataFrame(schema=prediction_schema())).sort(
        ["participant", "object", "condition", "trial", "classifier"]
    )


def classifier_report(predictions: list[Path], replay_dirs: list[Path], out_dir: Path) -> dict[str, Any]:
    """Fig. 5, Fig. 6, the anticipation curve, group tables and predictions.csv under ``out_dir``."""
    from carefulness import report

    out_dir = Path(out_dir)
    pred = read_predictions(predictions)
    synthetic = bool(pred["synthetic"].any()) if pred.height else False
    replays = _load_replays(replay_dirs)
    import polars as pl

    report.write_csv(pred, out_dir / "predictions.csv")
    report.write_csv(pl.DataFrame(report.confusion_rows(pred)), out_dir / "confusion.csv")
    report.write_text(out_dir / "confusion.md", report.confusion_markdown(pred, synthetic))
    report.confusion_figure(pred, out_dir / "figures" / "fig6_confusion", synthetic)
    report.fig5(replays, pred, out_dir / "figures" / "fig5_beliefs", synthetic)
    curve = report.anticipation(replays, pred)
    report.write_csv(curve, out_dir / "anticipation.csv")
    report.anticipation_figure(curve, out_dir / "figures" / "anticipation", synthetic)
    scores, reliability = report.calibration_table(pred)
    report.write_csv(scores, out_dir / "calibration.csv")
    report.write_csv(reliability, out_dir / "reliability.csv")
    report.write_csv(report.decision_table(pred), out_dir / "decisions.csv")
    report.write_csv(report.group_table(pred, "participant"), out_dir / "by_participant.csv")
    report.write_csv(report.group_table(pred, "object"), out_dir / "by_object.csv")
    return {"n_trials": pred.height // 3, "synthetic": synthetic}


def _decisions(pred: Any, obj: str, condition: str, trial: str) -> tuple[Any, dict[str, dict[str, Any]]]:
    """One trial's prediction rows and its decisions by classifier (for the recordings)."""
    import polars as pl

    mine = pred.filter((pl.col("object") == obj) & (pl.col("condition") == condition) & (pl.col("trial") == trial))
    decisions = {
        r["classifier"]: {
            "label": r["predicted_label"],
            "decision_step": r["decision_step"],
            "decision_time_s": r["decision_time_s"],
        }
        for r in mine.iter_rows(named=True)
    }
    return mine, decisions


def classifier_sweep(models_dir: Path, train: Path, cfg: dict[str, Any], out: Path) -> Any:
    """How the paper's ``eps`` and the LLR threshold behave, on the training split only.

    For a grid of values around the config's, replays the training trials and
    reports accuracy, the median decision step and how many trials reach a
    confident belief (|b - 0.5| >= 0.45). This is the evidence behind the
    config's values; it never looks at the test set.
    """
    import numpy as np
    import polars as pl

    from carefulness.belief import PaperClassifier, SequentialLLRClassifier
    from carefulness.trial import CONDITION_LABELS, LABELS

    clf = classifiers_from(models_dir, train, cfg)
    models = clf["models"]
    xs, xds, ts, ids = _trial_arrays(pl.read_parquet(train))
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
    from carefulness.report import write_csv

    write_csv(frame, out, float_precision=4)
    return frame


def cup_position(final_xy: Any, task: str, cfg: dict[str, Any]) -> tuple[float, float, float]:
    """Where the robot finds the cup [m, robot base frame]: the person's final point, mapped.

    ``robot.mocap_origin[task]`` (capture frame, m) maps to the centre of the
    robot's pick region ``robot.pick_center``; offsets from it carry over
    one to one, clipped to ``robot.pick_half_extent``. The height is the
    table's top in the robot scene.
    """
    import numpy as np

    from carefulness.robot.scene import TABLE_TOP_Z

    origin = np.asarray(get(cfg, f"robot.mocap_origin.{task}"), float)
    centre = np.asarray(get(cfg, "robot.pick_center"), float)
    half = np.asarray(get(cfg, "robot.pick_half_extent"), float)
    xy = centre + np.clip(np.asarray(final_xy, float)[:2] - origin, -half, half)
    return (float(xy[0]), float(xy[1]), TABLE_TOP_Z)


def robot_participant(
    replay_dir: Path, predictions: Path, cfg: dict[str, Any], rrd_dir: Path, outcomes: Path
) -> int:
    """Every trial of one participant: the robot handles the cup as the classifier decided.

    When the recorded motion ends, the simulated iiwa (1 kHz) picks the cup
    with the trial's fill where the person left it (:func:`cup_position`)
    and places it at ``robot.place``, in the mode the ``robot.classifier``
    decided. Writes one Rerun recording per trial (person, beliefs and robot
    on one timeline) and one outcome row per trial.
    """
    import numpy as np
    import polars as pl

    from carefulness.record import record_trial
    from carefulness.robot.demo import simulate_pick_place
    from carefulness.robot.scene import SHELF_TOP_Z

    pred = pl.read_parquet(predictions)
    chooser = str(get(cfg, "robot.classifier"))
    place = tuple(float(v) for v in get(cfg, "robot.place")) + (SHELF_TOP_Z,)
    record_every = int(get(cfg, "robot.record_every"))
    replay_dir, rrd_dir = Path(replay_dir), Path(rrd_dir)
    rrd_dir.mkdir(parents=True, exist_ok=True)
    rows = []
    files = sorted(replay_dir.glob("*/*/*.parquet"))
    for i, f in enumerate(files, start=1):
        p, o, c, t = replay_dir.name, f.parent.parent.name, f.parent.name, f.stem
        steps = pl.read_parquet(f)
        mine, decisions = _decisions(pred, o, c, t)
        decided = decisions.get(chooser, {}).get("label")
        # A tie (no label) is handled carefully: the safe default for a robot.
        mode = "not_careful" if decided == "not_careful" else "careful"
        fill = c if c in ("empty", "half", "full") else "empty"
        task = str(steps["task"][0])
        final_xy = np.array([steps["px"][-1], steps["py"][-1]])
        cup = cup_position(final_xy, task, cfg)
        res = simulate_pick_place(mode, fill, cup, place, record_every=record_every, with_track=True)
        t_end = float(steps["t"][-1])
        record_trial(
            rrd_dir / o / c / f"{t}.rrd",
            trial_key=f"{p}/{o}/{c}/{t}",
            steps=steps,
            decisions=decisions,
            synthetic=bool(steps["synthetic"][0]),
            robot=res.track.to_robot_track(time_offset_s=t_end) if res.track is not None else None,
        )
        summary = res.summary()
        # Progress, to the job's log: this is the workflow's longest step.
        print(f"robot {i}/{len(files)} {p}/{o}/{c}/{t}: {mode}, spilled {res.spilled_fraction:.2f}, "
              f"QP median {res.qp_median_us:.0f} us, p99 {res.qp_p99_us:.0f} us, {res.wall_time_s:.2f} s",
              file=sys.stderr, flush=True)
        rows.append(
            {
                "participant": p, "object": o, "condition": c, "trial": t, "task": task,
                "synthetic": bool(steps["synthetic"][0]),
                "split": mine["split"][0] if mine.height else "",
                "true_label": mine["true_label"][0] if mine.height else None,
                "classifier": chooser, "mode": mode,
                "decision_time_s": decisions.get(chooser, {}).get("decision_time_s"),
                "cup_x": cup[0], "cup_y": cup[1],
                **{k: summary[k] for k in ROBOT_OUTCOME_FIELDS},
            }
        )
    frame = pl.DataFrame(rows) if rows else pl.DataFrame()
    write_parquet(frame, outcomes)
    return len(rows)


#: Per-trial robot outcomes kept in results/robot/<participant>.parquet: only
#: reproducible figures (QP timings are wall-clock; they go to the job's log and
#: to ``carefulness bench controller`` / ``bench replay``).
ROBOT_OUTCOME_FIELDS = (
    "completion_time_s",
    "spilled_fraction",
    "n_spilled",
    "n_spheres",
    "peak_cup_tilt_deg",
    "peak_gripper_tilt_deg",
    "peak_cup_acc_m_s2",
    "cup_error_m",
    "cup_final_tilt_deg",
    "placed",
    "qp_iterations_mean",
    "qp_iterations_max",
    "n_fallbacks",
    "torque_violations",
)


def robot_report(
    predictions: list[Path], outcomes: list[Path], cfg: dict[str, Any], out_dir: Path, rulegraph: Path | None = None
) -> dict[str, Any]:
    """Table I, the outcome table, Fig. 3 (from a rule-graph DOT file) and Fig. 7 under ``out_dir``."""
    import polars as pl

    from carefulness import report

    out_dir = Path(out_dir)
    pred = read_predictions(predictions)
    synthetic = bool(pred["synthetic"].any()) if pred.height else False
    chooser = str(get(cfg, "robot.classifier"))
    t1, t1md = report.table_i(pred, chooser, synthetic)
    report.write_csv(t1, out_dir / "table1.csv")
    report.write_text(out_dir / "table1.md", t1md)
    outc = concat_parquet(outcomes)
    if outc.height:
        outc = outc.sort(["participant", "object", "condition", "trial"])
    report.write_csv(outc, out_dir / "robot_outcomes.csv")
    table = report.outcome_table(outc)
    report.write_csv(table, out_dir / "outcomes.csv")
    report.write_text(out_dir / "outcomes.md", report.outcome_markdown(table, synthetic))
    if rulegraph is not None:
        report.rulegraph_figure(Path(rulegraph).read_text(encoding="utf-8"), out_dir / "figures" / "fig3_pipeline")
    report.render_setup(out_dir / "figures" / "fig7_setup")
    return {"synthetic": synthetic, "n_trials": outc.height}


def summary(results: Path, logs: str, out: Path) -> None:
    """``summary.md``: every headline number of the paper beside ours (reads the report tables)."""
    import json

    import polars as pl

    from carefulness import report

    results = Path(results)
    rep = results / "report"
    pred = pl.read_csv(rep / "predictions.csv", schema_overrides=prediction_schema())
    synthetic = bool(pred["synthetic"].any()) if pred.height else False
    models = {}
    for label in ("not_careful", "careful"):
        doc = json.loads((results / "models" / f"{label}.json").read_text(encoding="utf-8"))
        prov = doc.get("provenance", {})
        models[label] = {
            "n_components": doc["estimator_params"]["n_components"],
            "objective": doc["estimator_params"]["objective"],
            "n_trials": prov.get("n_trials"),
            "n_samples": prov.get("n_samples"),
        }
    decisions = (
        pred.group_by("classifier")
        .agg(pl.col("decision_step").median().alias("median_step"), pl.col("decision_time_s").median().alias("median_time_s"))
        .sort("classifier")
    )
    rejected = pl.read_csv(results / "ingest" / "rejected.tsv", separator="\t", infer_schema=False)
    text = report.summary_markdown(
        synthetic=synthetic,
        data_source=f"{'the synthetic demo cohort in ' if synthetic else ''}{logs}/",
        n_trials=pred.height // 3,
        n_rejected=rejected.height,
        fig2=pl.read_csv(rep / "fig2_duration_speed.csv"),
        confusion_rows_=pl.read_csv(rep / "confusion.csv"),
        table1=pl.read_csv(rep / "table1.csv"),
        outcomes=pl.read_csv(rep / "outcomes.csv"),
        anticipation_=pl.read_csv(rep / "anticipation.csv"),
        models=models,
        decisions=decisions,
        calibration=pl.read_csv(rep / "calibration.csv"),
    )
    report.write_text(out, text)


def model_selection(train: Path, cfg: dict[str, Any], out: Path) -> Any:
    """Leave-one-participant-out on the training split: K and objective, by held-out fit.

    For each objective and K in 1..``models.max_components``, fits each label's
    model on all training participants but one and scores the held-out
    participant's trials: velocity RMSE [m/s] of f(x) against xdot, and the
    mean conditional log-density of xdot given x. Never touches the test set.
    """
    import numpy as np
    import polars as pl

    from carefulness.ds import SEDS
    from carefulness.trial import LABELS

    df = pl.read_parquet(train)
    seed = int(get(cfg, "seed"))
    people = sorted(df["participant"].unique().to_list())
    rows = []
    for objective in ("likelihood", "mse"):
        for k in range(1, int(get(cfg, "models.max_components")) + 1):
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
    frame = pl.DataFrame(rows)
    from carefulness.report import write_csv

    write_csv(frame, out, float_precision=5)
    return frame
