"""The workflow's stages, one command each: what the rules of ``workflow/rules/`` run.

A user rarely runs these by hand; ``snakemake`` does, passing each job the
config sections it needs (``--settings``). Each command is a thin shell over
one function of :mod:`carefulness.pipeline`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from carefulness.cli.common import ConfigOpt, SettingsOpt, echo, load_config, simulation_only

__all__ = ["app"]

#: The participant's stage manifests: the trials a stage must find in its input (none, if every file was rejected).
ManifestOpt = Annotated[
    Optional[list[Path]],
    typer.Option("--manifest", help="A stage manifest of the participant (repeat: ingest, kinematics); the input "
                 "must hold exactly the trials they accepted. Without, an empty input is an error."),
]

app = typer.Typer(no_args_is_help=True, help="The workflow's stages (what snakemake runs); one command per rule.")


@app.command("ingest")
def ingest(
    participant: Annotated[str, typer.Argument(help="The participant's folder name under the logs folder.")],
    logs: Annotated[Path, typer.Option(help="The logs folder (holds participants.tsv).")],
    task: Annotated[str, typer.Option(help="The participant's task in participants.tsv (handover or pick-place).")],
    out_dir: Annotated[Path, typer.Option(help="The folder to write the participant's MCAP trial logs to.")],
    manifest: Annotated[Path, typer.Option(help="The manifest to write: every file, accepted or rejected with the reason.")],
    synthetic: Annotated[bool, typer.Option("--synthetic/--no-synthetic", help="The logs are the synthetic demo cohort.")] = False,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Ingest every log file of one participant into MCAP trial logs."""
    from carefulness.pipeline.ingest import ingest_participant

    rows = ingest_participant(logs, participant, load_config(config, settings), out_dir, manifest,
                              task=task, synthetic=synthetic)
    bad = [r for r in rows if not r.accepted]
    for r in bad:
        typer.echo(f"rejected: {r.reason}", err=True)
    echo(f"{participant}: {len(rows) - len(bad)} accepted, {len(bad)} rejected")


@app.command("kinematics")
def kinematics(
    manifest: Annotated[Path, typer.Argument(help="The participant's ingest manifest (results/ingest/<participant>.tsv).")],
    steps: Annotated[Path, typer.Option(help="The per-step table to write (Parquet).")],
    summary: Annotated[Path, typer.Option(help="The per-trial summary to write (Parquet).")],
    out_manifest: Annotated[Path, typer.Option("--manifest", help="The kinematics manifest to write (TSV).")],
    stream: Annotated[Optional[Path], typer.Option(help="The causal streams to write (Parquet).")] = None,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Segment, de-glitch, smooth and differentiate one participant's trials; their causal streams."""
    from carefulness.pipeline.kinematics import kinematics_participant

    rows = kinematics_participant(manifest, load_config(config, settings), steps, summary, out_manifest, stream)
    bad = [r for r in rows if not r.accepted]
    for r in bad:
        typer.echo(f"rejected: {r.reason}", err=True)
    echo(f"{manifest}: {len(rows) - len(bad)} trials segmented, {len(bad)} rejected")


@app.command("collect")
def collect(
    steps: Annotated[list[Path], typer.Option(help="A participant's per-step table (repeat for each).")],
    summary: Annotated[list[Path], typer.Option(help="A participant's per-trial summary (repeat for each).")],
    manifest: Annotated[list[Path], typer.Option(help="A stage manifest (repeat for each stage and participant).")],
    trials: Annotated[Path, typer.Option(help="The merged per-step table to write (results/trials.parquet).")],
    trial_summary: Annotated[Path, typer.Option(help="The merged per-trial table to write (results/trial_summary.parquet).")],
    rejected: Annotated[Path, typer.Option(help="The list of every rejected file to write (results/ingest/rejected.tsv).")],
) -> None:
    """Merge the per-participant tables and list every rejected file."""
    from carefulness.pipeline.kinematics import collect as run

    n, bad = run(steps, summary, manifest, trials, trial_summary, rejected)
    echo(f"{n} trials in {trials}; {bad} rejected files listed in {rejected}")


@app.command("fold-data")
def fold_data(
    fold: Annotated[str, typer.Argument(help="The fold's name (paper, lopo-<participant>, pool).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The fold's training steps to write (Parquet).")],
    stream_out: Annotated[Path, typer.Option(help="The fold's training streams to write (Parquet).")],
    participant: Annotated[Optional[list[str]], typer.Option(help="A training participant of the fold (repeat for each; none: a fold without training participants, written empty and later marked untrained).")] = None,
    steps: Annotated[Optional[list[Path]], typer.Option(help="A training participant's per-step table (repeat for each).")] = None,
    stream: Annotated[Optional[list[Path]], typer.Option(help="A training participant's causal streams (repeat for each).")] = None,
    object: Annotated[Optional[list[str]], typer.Option("--object", help="A training object (repeat; default: every object).")] = None,
) -> None:
    """The fold's training trials: its participants' labelled trials, offline steps and causal streams."""
    from carefulness.pipeline.folds import fold_data as run
    from carefulness.split import Fold

    spec = Fold(fold, tuple(participant or ()), tuple(object) if object else None, None)
    n = run(spec, steps or [], stream or [], output, stream_out)
    echo(f"{output}: {n} training trials of fold {fold}")


@app.command("fit")
def fit(
    fold: Annotated[str, typer.Argument(help="The fold's name (paper, lopo-<participant>, pool).")],
    train: Annotated[Path, typer.Option(help="The fold's training steps (results/folds/<fold>/train.parquet).")],
    stream: Annotated[Path, typer.Option(help="The fold's training streams (results/folds/<fold>/train_stream.parquet).")],
    out_dir: Annotated[Path, typer.Option("-o", "--out-dir", help="The fold's folder: models/, selection.json, selection.csv.")],
    participant: Annotated[Optional[list[str]], typer.Option(help="A training participant of the fold (repeat for each; none: the fold is written untrained).")] = None,
    object: Annotated[Optional[list[str]], typer.Option("--object", help="A training object (repeat; default: every object).")] = None,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Select every setting by leave-one-participant-out over the fold's participants; fit one SEDS model per label."""
    from carefulness.pipeline.models import select_and_fit
    from carefulness.split import Fold

    spec = Fold(fold, tuple(participant or ()), tuple(object) if object else None, None)
    chosen = select_and_fit(spec, train, stream, load_config(config, settings), out_dir)
    echo(f"{out_dir}: " + ", ".join(f"{k} {v}" for k, v in sorted(chosen.items())
                                    if k not in ("participants", "objects", "fold", "selected_by")))


@app.command("replay")
def replay(
    steps: Annotated[Path, typer.Argument(help="A participant's per-step table (results/kinematics/<participant>.parquet).")],
    stream: Annotated[Path, typer.Option(help="The participant's causal streams (results/kinematics/<participant>.stream.parquet).")],
    fold: Annotated[list[Path], typer.Option(help="A fold folder that predicts the participant (repeat; the paper's first).")],
    out_dir: Annotated[Path, typer.Option(help="The folder to write one replay table per trial to.")],
    predictions: Annotated[Path, typer.Option(help="The participant's predictions to write (Parquet).")],
    anticipation: Annotated[Path, typer.Option(help="The participant's predictions over observed time to write (Parquet).")],
    manifest: ManifestOpt = None,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Every trial of a participant through every classifier, fold and mode (causal, offline)."""
    from carefulness.pipeline.replay import replay_participant

    n = replay_participant(steps, stream, fold, load_config(config, settings), out_dir, predictions, anticipation,
                           manifest)
    echo(f"{steps}: {n} trials replayed" + (" (every file of the participant was rejected)" if not n else ""))


@app.command("robot")
def robot(
    replay_dir: Annotated[Path, typer.Argument(help="A participant's replay folder (results/replay/<participant>).")],
    predictions: Annotated[Path, typer.Option(help="The participant's predictions (Parquet).")],
    rrd_dir: Annotated[Path, typer.Option(help="The folder to write one Rerun recording per trial to.")],
    outcomes: Annotated[Path, typer.Option(help="The participant's robot outcomes to write (Parquet).")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """After each trial, the simulated iiwa picks and places the cup in the mode the classifier decided."""
    simulation_only()
    from carefulness.pipeline.robot import robot_participant

    n = robot_participant(replay_dir, predictions, load_config(config, settings), rrd_dir, outcomes)
    echo(f"{rrd_dir}: {n} trials handled by the robot"
         + (" (every file of the participant was rejected)" if not n else ""))


@app.command("fig2")
def fig2(
    summary: Annotated[Path, typer.Option(help="The per-trial summary (results/trial_summary.parquet).")],
    out: Annotated[Path, typer.Option("-o", "--out", help="The figure's path without suffix: writes <out>.png and <out>.svg.")],
    table: Annotated[Optional[Path], typer.Option(help="Also write the figure's numbers here (CSV).")] = None,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Fig. 2: duration and peak speed of the handovers by condition."""
    from carefulness.pipeline.reports import fig2 as run

    run(summary, load_config(config, settings), out, table)
    echo(f"{out}.png")


@app.command("fig4")
def fig4(
    trials: Annotated[Path, typer.Option(help="The training set's steps (results/train.parquet).")],
    summary: Annotated[Path, typer.Option(help="The per-trial summary (results/trial_summary.parquet).")],
    models: Annotated[Path, typer.Option(help="The folder holding the fitted model files.")],
    out: Annotated[Path, typer.Option("-o", "--out", help="The figure's path without suffix: writes <out>.png and <out>.svg.")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Fig. 4: the training demonstrations in (x, xdot) with the learned dynamical systems."""
    from carefulness.pipeline.reports import fig4 as run

    run(trials, summary, models, load_config(config, settings), out)
    echo(f"{out}.png")


@app.command("reality")
def reality(
    summary: Annotated[Path, typer.Option(help="The per-trial summary (results/trial_summary.parquet).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The table to write (CSV).")],
    markdown: Annotated[Path, typer.Option(help="The same table as Markdown.")],
) -> None:
    """The data beside real captures: cut statistics, condition medians and AUCs, threshold classifiers."""
    from carefulness.pipeline.reports import reality as run

    table = run(summary, output, markdown)
    echo(f"{output}: {int(table['inside'].sum())} of {table.height} figures inside the real range")


@app.command("report-classifiers")
def report_classifiers(
    predictions: Annotated[list[Path], typer.Option(help="A participant's predictions (repeat for each).")],
    anticipation: Annotated[list[Path], typer.Option(help="A participant's predictions over time (repeat for each).")],
    replay: Annotated[list[Path], typer.Option(help="A participant's replay folder (repeat for each).")],
    fold: Annotated[list[Path], typer.Option(help="A fold folder (repeat for each): its selection files.")],
    out_dir: Annotated[Path, typer.Option(help="The report folder to write to (results/report).")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Every classifier table and figure: headline, Fig. 5, Fig. 6, anticipation, calibration, decisions, groups."""
    from carefulness.pipeline.reports import classifier_report

    facts = classifier_report(predictions, anticipation, replay, fold, load_config(config, settings), out_dir)
    echo(f"{out_dir}: {facts['n_trials']} trials reported")


@app.command("report-robot")
def report_robot(
    predictions: Annotated[list[Path], typer.Option(help="A participant's predictions (repeat for each).")],
    outcomes: Annotated[list[Path], typer.Option(help="A participant's robot outcomes (repeat for each).")],
    out_dir: Annotated[Path, typer.Option(help="The report folder to write to (results/report).")],
    rulegraph: Annotated[Optional[Path], typer.Option(help="The workflow's rule graph as DOT (draws Fig. 3).")] = None,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Table I, the robot outcome table, Fig. 3 and Fig. 7."""
    from carefulness.pipeline.reports import robot_report

    facts = robot_report(predictions, outcomes, load_config(config, settings), out_dir, rulegraph)
    echo(f"{out_dir}: {facts['n_trials']} robot trials reported")


@app.command("summary")
def summary(
    results: Annotated[Path, typer.Option(help="The results folder (its report tables and models are read).")],
    logs: Annotated[str, typer.Option(help="The logs folder the results came from (named in the summary).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The summary to write (Markdown).")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """summary.md: every headline number of the paper beside ours."""
    from carefulness.pipeline.reports import summary as run

    run(results, logs, load_config(config, settings), output)
    echo(str(output))
