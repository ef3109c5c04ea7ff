"""Reports (``workflow/rules/reports.smk``): every figure, table and ``summary.md`` under ``results/report/``.

* :func:`fig2`, :func:`fig4`: the motion data and the learned models.
* :func:`classifier_report`: predictions.csv, Fig. 5, Fig. 6, anticipation, calibration, decisions, groups.
* :func:`robot_report`: Table I, the robot outcomes, Fig. 3 (from the rule graph) and Fig. 7.
* :func:`summary`: ``summary.md`` from the report tables and the model files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import polars as pl

from carefulness.config import get
from carefulness.figures import beliefs as belief_figures
from carefulness.figures import motion as motion_figures
from carefulness.figures.pipeline import rulegraph_figure
from carefulness.figures.setup import render_setup
from carefulness.io.modelfile import load_model, read_provenance
from carefulness.io.tables import (
    concat_parquet,
    empty_frame,
    polars_schema,
    read_csv,
    read_parquet,
    write_csv,
    write_text,
)
from carefulness.pipeline.models import SELECTION_SCORES
from carefulness.report import summary as summary_text
from carefulness.report import scores, tables
from carefulness.report.reality import reality_markdown, reality_table
from carefulness.schema import ANTICIPATION, PREDICTIONS, SUMMARY, TRIAL_KEY, TRIALS, names
from carefulness.split import split_expr
from carefulness.trial import LABELS

__all__ = ["classifier_report", "fig2", "fig4", "load_replays", "read_predictions", "reality", "robot_report", "summary"]


def fig2(summary_path: Path, cfg: dict[str, Any], out: Path, table: Path | None = None) -> None:
    """Fig. 2 (duration and peak speed by condition, handovers) as ``<out>.png/.svg``; its numbers to ``table``."""
    summ = read_parquet(summary_path, names(SUMMARY)).with_columns(split_expr(cfg))
    synthetic = bool(summ["synthetic"].any())
    data = summ.filter((pl.col("task") == "handover") & pl.col("label").is_in(list(LABELS)))
    stats = motion_figures.fig2(data, out, synthetic)
    if table is not None:
        write_csv(stats, table)


def fig4(trials: Path, summary_path: Path, models: Path, cfg: dict[str, Any], out: Path) -> None:
    """Fig. 4 (the paper's fold's training demonstrations in (x, xdot) with its models) as ``<out>.png/.svg``."""
    summ = read_parquet(summary_path, names(SUMMARY))
    synthetic = bool(summ["synthetic"].any())
    fitted = {label: load_model(Path(models) / f"{label}.json") for label in LABELS}
    steps = read_parquet(trials, names(TRIALS)).filter(pl.col("label").is_in(list(LABELS)))
    motion_figures.fig4(steps, fitted, out, synthetic)


def reality(summary_path: Path, out_csv: Path, out_md: Path) -> pl.DataFrame:
    """The data beside real captures (:mod:`carefulness.report.reality`) as CSV and Markdown."""
    summ = read_parquet(summary_path, names(SUMMARY))
    table = reality_table(summ)
    write_csv(table, out_csv, float_precision=4)
    write_text(out_md, reality_markdown(table, bool(summ["synthetic"].any()) if summ.height else False))
    return table


def load_replays(replay_dirs: list[Path]) -> dict[tuple[str, str, str, str], pl.DataFrame]:
    """Every per-trial replay table under the given per-participant folders, by trial key."""
    out = {}
    for d in sorted(Path(p) for p in replay_dirs):
        for f in sorted(d.glob("*/*/*.parquet")):
            out[(d.name, f.parent.parent.name, f.parent.name, f.stem)] = read_parquet(f)
    return out


def read_predictions(paths: list[Path]) -> pl.DataFrame:
    """The per-participant prediction tables as one frame, sorted by trial, fold, mode and classifier."""
    return concat_parquet(paths, empty=empty_frame(PREDICTIONS), required=names(PREDICTIONS)).sort(
        [*TRIAL_KEY, "fold", "mode", "classifier"]
    )


def classifier_report(
    predictions: list[Path], anticipation: list[Path], replay_dirs: list[Path], folds: list[Path], cfg: dict[str, Any],
    out_dir: Path,
) -> dict[str, Any]:
    """Every classifier table and figure under ``out_dir``: predictions.csv, headline, Fig. 5, Fig. 6, anticipation, ...

    ``folds``: every fold folder (their ``selection.json`` and ``selection.csv``).
    """
    out_dir = Path(out_dir)
    pred = read_predictions(predictions)
    synthetic = bool(pred["synthetic"].any()) if pred.height else False
    ant = concat_parquet(anticipation, empty=empty_frame(ANTICIPATION), required=names(ANTICIPATION))
    replays = load_replays(replay_dirs)
    early_s = float(get(cfg, "evaluation.early_s"))
    write_csv(pred, out_dir / "predictions.csv")
    write_csv(scores.headline(pred, early_s, int(get(cfg, "evaluation.bootstrap")), int(get(cfg, "seed"))),
              out_dir / "headline.csv", float_precision=4)
    write_csv(pl.DataFrame(tables.confusion_rows(pred)), out_dir / "confusion.csv")
    write_text(out_dir / "confusion.md", tables.confusion_markdown(pred, synthetic))
    belief_figures.confusion_figure(pred, out_dir / "figures" / "fig6_confusion", synthetic)
    belief_figures.fig5(replays, pred, out_dir / "figures" / "fig5_beliefs", synthetic)
    curve = scores.curve(ant)
    write_csv(curve, out_dir / "anticipation.csv")
    belief_figures.anticipation_figure(curve, out_dir / "figures" / "anticipation", synthetic)
    cal, reliability = tables.calibration_table(pred)
    write_csv(cal, out_dir / "calibration.csv")
    write_csv(reliability, out_dir / "reliability.csv")
    write_csv(tables.decision_table(pred), out_dir / "decisions.csv")
    write_csv(scores.by_group(pred, "participant"), out_dir / "by_participant.csv")
    write_csv(scores.by_group(pred, "object"), out_dir / "by_object.csv")
    chosen = [json.loads((Path(f) / "selection.json").read_text(encoding="utf-8")) for f in sorted(folds)]
    columns = list(dict.fromkeys(k for c in chosen for k in c))  # an untrained fold has only a few, and 'untrained'
    write_csv(pl.DataFrame([{k: (", ".join(v) if isinstance(v, list) else v) for k, v in
                             ((k, c.get(k)) for k in columns)} for c in chosen]),
              out_dir / "hyperparameters.csv")
    inner = [t for t in (read_csv(Path(f) / "selection.csv", schema_overrides=SELECTION_SCORES)
                         for f in sorted(folds)) if t.height]
    write_csv(pl.concat(inner, how="vertical") if inner else pl.DataFrame(schema=SELECTION_SCORES),
              out_dir / "selection.csv", float_precision=4)
    n_trials = pred.select(*TRIAL_KEY).unique().height if pred.height else 0
    return {"n_trials": n_trials, "synthetic": synthetic}


def robot_report(
    predictions: list[Path], outcomes: list[Path], cfg: dict[str, Any], out_dir: Path, rulegraph: Path | None = None
) -> dict[str, Any]:
    """Table I, the outcome table, Fig. 3 (from a rule-graph DOT file) and Fig. 7 under ``out_dir``."""
    out_dir = Path(out_dir)
    pred = read_predictions(predictions)
    synthetic = bool(pred["synthetic"].any()) if pred.height else False
    chooser = str(get(cfg, "robot.classifier"))
    t1, t1md = tables.table_i(pred, chooser, synthetic)
    write_csv(t1, out_dir / "table1.csv")
    write_text(out_dir / "table1.md", t1md)
    outc = concat_parquet(outcomes)
    if outc.height:
        outc = outc.sort(list(TRIAL_KEY))
    write_csv(outc, out_dir / "robot_outcomes.csv")
    table = tables.outcome_table(outc)
    write_csv(table, out_dir / "outcomes.csv")
    write_text(out_dir / "outcomes.md", tables.outcome_markdown(table, synthetic))
    if rulegraph is not None:
        rulegraph_figure(Path(rulegraph).read_text(encoding="utf-8"), out_dir / "figures" / "fig3_pipeline")
    render_setup(out_dir / "figures" / "fig7_setup")
    return {"synthetic": synthetic, "n_trials": outc.height}


def summary(results: Path, logs: str, cfg: dict[str, Any], out: Path) -> None:
    """``summary.md``: every headline number of the paper beside ours (reads the report tables and the paper fold's models)."""
    results = Path(results)
    rep = results / "report"
    pred = read_csv(rep / "predictions.csv", names(PREDICTIONS), schema_overrides=polars_schema(PREDICTIONS))
    synthetic = bool(pred["synthetic"].any()) if pred.height else False
    models = {}
    for label in LABELS:
        doc = read_provenance(results / "folds" / "paper" / "models" / f"{label}.json")
        prov = doc.get("provenance", {})
        models[label] = {
            "n_components": doc["estimator_params"]["n_components"],
            "objective": doc["estimator_params"]["objective"],
            "n_trials": prov.get("n_trials"),
            "n_samples": prov.get("n_samples"),
        }
    rejected = read_csv(results / "ingest" / "rejected.tsv", separator="\t", infer_schema=False)
    trials = pred.select(*TRIAL_KEY, "true_label").unique()
    unlabelled = sorted("/".join(r[:4]) for r in trials.filter(pl.col("true_label").is_null()).iter_rows())
    text = summary_text.summary_markdown(
        synthetic=synthetic,
        data_source=f"{'the synthetic demo cohort in ' if synthetic else ''}{logs}/",
        n_trials=trials.height,
        n_rejected=rejected.height,
        unlabelled=unlabelled,
        fig2=read_csv(rep / "fig2_duration_speed.csv"),
        pred=pred,
        headline=read_csv(rep / "headline.csv"),
        hyperparameters=read_csv(rep / "hyperparameters.csv"),
        table1=read_csv(rep / "table1.csv"),
        outcomes=read_csv(rep / "outcomes.csv"),
        anticipation_=read_csv(rep / "anticipation.csv"),
        models=models,
        decisions=read_csv(rep / "decisions.csv"),
        early_s=float(get(cfg, "evaluation.early_s")),
        calibration=read_csv(rep / "calibration.csv"),
    )
    reality_csv = rep / "reality.csv"
    if reality_csv.is_file():
        text += "\n" + reality_markdown(read_csv(reality_csv), synthetic)
    write_text(out, text)
