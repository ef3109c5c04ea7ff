"""The workflow's stages, one command each: what the rules of ``workflow/rules/`` run.

A user rarely runs these by hand; ``snakemake`` does, passing each job the
config sections it needs (``--settings``). Each command is a thin shell over
one function of :mod:`carefulness.pipeline`.
"""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Optional

import typer

from carefulness.cli.common import ConfigOpt, SettingsOpt, echo, load_config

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
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Segment, de-glitch, smooth and differentiate one participant's trials."""
    from carefulness.pipeline.kinematics import kinematics_participant

    rows = kinematics_participant(manifest, load_config(config, settings), steps, summary, out_manifest)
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


@app.command("train-set")
def train_set(
    steps: Annotated[list[Path], typer.Argument(help="The training participants' per-step tables.")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The training set to write (results/train.parquet).")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Collect the training split's steps (training participants with the training objects)."""
    from carefulness.pipeline.models import train_set as run

    n = run(steps, load_config(config, settings), output)
    echo(f"{output}: {n} training trials")


@app.command("fit")
def fit(
    trials: Annotated[Path, typer.Argument(help="The training set's steps (results/train.parquet).")],
    out_dir: Annotated[Path, typer.Option("-o", "--out-dir", help="The folder to write one <label>.json model file per label to.")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Fit one SEDS model per label on the training split of the config."""
    from carefulness.pipeline.models import fit_models

    for label, f in fit_models(trials, load_config(config, settings), out_dir).items():
        echo(f"{label}: K={f['n_components']} on {f['n_trials']} trials ({f['n_samples']} samples)")


@app.command("model-selection")
def model_selection(
    train: Annotated[Path, typer.Argument(help="The training set's steps (results/train.parquet).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The table of held-out scores to write (CSV).")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """K and the SEDS objective by leave-one-participant-out on the training split."""
    from carefulness.pipeline.models import model_selection as run

    echo(str(run(train, load_config(config, settings), output)))


@app.command("sweep")
def sweep(
    models: Annotated[Path, typer.Option(help="The folder holding the fitted model files.")],
    train: Annotated[Path, typer.Option(help="The training set's steps (results/train.parquet).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The sweep table to write (CSV).")],
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """How the classifiers' eps and threshold behave, on the training split only."""
    from carefulness.pipeline.models import classifier_sweep

    echo(str(classifier_sweep(models, train, load_config(config, settings), output)))


@app.command("replay")
def replay(
    steps: Annotated[Path, typer.Argument(help="A participant's per-step table (results/kinematics/<participant>.parquet).")],
    models: Annotated[Path, typer.Option(help="The folder holding the fitted model files.")],
    train: Annotated[Path, typer.Option(help="The training set's steps (fits the prefix-feature baseline).")],
    out_dir: Annotated[Path, typer.Option(help="The folder to write one replay table per trial to.")],
    predictions: Annotated[Path, typer.Option(help="The participant's predictions to write (Parquet).")],
    manifest: ManifestOpt = None,
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Every trial of a participant through the paper's classifier, the LLR and the baseline."""
    from carefulness.pipeline.replay import replay_participant

    n = replay_participant(steps, models, train, load_config(config, settings), out_dir, predictions, manifest)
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


@app.command("report-classifiers")
def report_classifiers(
    predictions: Annotated[list[Path], typer.Option(help="A participant's predictions (repeat for each).")],
    replay: Annotated[list[Path], typer.Option(help="A participant's replay folder (repeat for each).")],
    out_dir: Annotated[Path, typer.Option(help="The report folder to write to (results/report).")],
) -> None:
    """Fig. 5, Fig. 6, the anticipation curve, per-participant and per-object tables, predictions.csv."""
    from carefulness.pipeline.reports import classifier_report

    facts = classifier_report(predictions, replay, out_dir)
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
) -> None:
    """summary.md: every headline number of the paper beside ours."""
    from carefulness.pipeline.reports import summary as run

    run(results, logs, output)
    echo(str(output))
