"""The `carefulness` command line: the only door the workflow uses.

Every command imports its heavy libraries inside the command, so
``carefulness --help`` and small commands start fast.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import NoReturn, Optional

import typer

app = typer.Typer(
    add_completion=False,
    no_args_is_help=True,
    pretty_exceptions_enable=False,
    help="Careful or not careful? Motion-capture logs to SEDS models, an online classifier and a simulated iiwa 14.",
)
bench_app = typer.Typer(no_args_is_help=True, help="Benchmarks; each writes a JSON file of medians and ratios.")
robot_app = typer.Typer(no_args_is_help=True, help="The simulated KUKA iiwa 14 with a Robotiq 2F-85.")
app.add_typer(bench_app, name="bench")
app.add_typer(robot_app, name="robot")

ConfigOpt = typer.Option(None, "--config", help="Config YAML (default: workflow/config.yaml).")
SettingsOpt = typer.Option(None, "--settings", help="Config as a JSON object (the workflow passes this).")


def _fail(message: str, code: int = 1) -> NoReturn:
    """Print one line ``error: ...`` to stderr and exit non-zero (no traceback)."""
    typer.echo(f"error: {message}", err=True)
    raise typer.Exit(code)


def _cfg(config: Optional[Path], settings: Optional[str]) -> dict:
    from carefulness.config import ConfigError, load

    try:
        return load(config, settings)
    except ConfigError as exc:
        _fail(str(exc))


def _write_json(path: Path, payload: dict) -> None:
    from carefulness import atomic

    atomic.write_text(path, json.dumps(payload, indent=2, sort_keys=True) + "\n")


# --------------------------------------------------------------------------- ingest


@app.command()
def ingest(
    file: Path = typer.Argument(..., help="A log file: Motive CSV, legacy CSV or C3D."),
    output: Path = typer.Option(..., "-o", "--output", help="The .mcap to write."),
    body: Optional[str] = typer.Option(None, "--body", help="Tracked rigid body or marker (default: from the config, by task)."),
    participant: Optional[str] = typer.Option(None, help="Identity, if the path does not follow the logs/ layout."),
    object: Optional[str] = typer.Option(None, "--object", help="Object (cup) name."),
    condition: Optional[str] = typer.Option(None, help="Condition: empty, full, half."),
    trial: Optional[str] = typer.Option(None, help="Trial name."),
    task: str = typer.Option("handover", help="handover or pick-place (picks the body from the config)."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Read one log file, validate it, and write it as an MCAP trial log."""
    from carefulness.config import ConfigError, get
    from carefulness.io import read_trial
    from carefulness.io.errors import LogFormatError
    from carefulness.io.layout import identity_from_path
    from carefulness.stages import reader_limits
    from carefulness.trial import TrialId

    cfg = _cfg(config, settings)
    ident = identity_from_path(file)
    given = [participant, object, condition, trial]
    if any(v is not None for v in given):
        if ident is None and not all(v is not None for v in given):
            _fail(f"{file}: give all of --participant --object --condition --trial (the path does not follow the logs/ layout)")
        base = ident or TrialId("", "", "", "")
        ident = TrialId(
            participant or base.participant, object or base.object, condition or base.condition, trial or base.trial
        )
    if ident is None:
        _fail(f"{file}: path does not follow <participant>/<object>/<condition>/<trial>.<ext>; "
              "give --participant --object --condition --trial")
    try:
        if body is None:
            body = get(cfg, f"tasks.{task}.body")
        tr = read_trial(
            file,
            body=body,
            identity=ident,
            task=task,
            **reader_limits(cfg),
        )
    except (LogFormatError, ConfigError) as exc:
        _fail(str(exc))
    except OSError as exc:
        _fail(f"{file}: {exc.strerror or exc}")
    from carefulness import mcaplog

    mcaplog.write_trial(tr, output, raw=file.read_bytes(), raw_name=file.name)
    typer.echo(f"{output}: {tr.n_samples} samples at {tr.rate_hz:g} Hz, body {tr.body!r}, label {tr.label}")


@app.command("ingest-participant")
def ingest_participant(
    participant: str = typer.Argument(...),
    logs: Path = typer.Option(..., help="The logs folder."),
    task: str = typer.Option(..., help="handover or pick-place (the participant's row in participants.tsv)."),
    synthetic: bool = typer.Option(False, "--synthetic/--no-synthetic", help="The logs are the synthetic demo cohort."),
    out_dir: Path = typer.Option(..., help="Folder for the participant's .mcap files."),
    manifest: Path = typer.Option(..., help="TSV listing every file: accepted or rejected, with the reason."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Ingest all of one participant's logs (the workflow's ingest job)."""
    from carefulness.io.errors import LogFormatError
    from carefulness.stages import StrictModeError, ingest_participant as run

    cfg = _cfg(config, settings)
    try:
        rows = run(logs, participant, cfg, out_dir, manifest, task=task, synthetic=synthetic)
    except (StrictModeError, LogFormatError) as exc:
        _fail(str(exc))
    bad = [r for r in rows if r.status != "accepted"]
    for r in bad:
        typer.echo(f"rejected: {r.reason}", err=True)
    typer.echo(f"{participant}: {len(rows) - len(bad)} accepted, {len(bad)} rejected")


@app.command()
def inspect(file: Path = typer.Argument(..., help="An MCAP trial log.")) -> None:
    """Print an MCAP trial log's metadata as JSON."""
    from carefulness import mcaplog

    try:
        meta = mcaplog.read_metadata(file)
    except Exception as exc:  # noqa: BLE001 - any failure to read is reported in one line
        _fail(f"{file}: {exc}")
    typer.echo(json.dumps(meta, indent=2, sort_keys=True, ensure_ascii=False))


@app.command()
def export(
    file: Path = typer.Argument(..., help="An MCAP trial log."),
    output: Path = typer.Option(..., "-o", "--output", help=".csv or .parquet"),
) -> None:
    """Write a trial's samples in SI units (time, position, orientation) as CSV or Parquet."""
    from carefulness import mcaplog

    if output.suffix.lower() not in (".csv", ".parquet"):
        _fail(f"{output}: the output must end in .csv or .parquet")
    try:
        mcaplog.export_samples(file, output)
    except Exception as exc:  # noqa: BLE001
        _fail(f"{file}: {exc}")
    typer.echo(f"{output}")


@app.command()
def synth(
    out: Path = typer.Option(Path("logs"), "-o", "--out", help="Folder to write the demo cohort to."),
    seed: Optional[int] = typer.Option(None, help="Seed (default: the config's seed)."),
    config: Optional[Path] = ConfigOpt,
) -> None:
    """Write the synthetic demo cohort (virtual participants), byte for byte from a seed."""
    from carefulness.synth import generate

    if seed is None:
        from carefulness.config import get

        seed = int(get(_cfg(config, None), "seed"))
    paths = generate(out, seed=seed)
    typer.echo(f"{out}: {len(paths)} files written (synthetic cohort, seed {seed})")


@app.command()
def kinematics(
    manifest: Path = typer.Argument(..., help="An ingest manifest (results/ingest/<participant>.tsv)."),
    steps: Path = typer.Option(..., help="Per-step Parquet to write."),
    summary: Path = typer.Option(..., help="Per-trial summary Parquet to write."),
    out_manifest: Path = typer.Option(..., "--manifest", help="Manifest TSV to write."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Segment, de-glitch, smooth and differentiate one participant's trials."""
    from carefulness.stages import StrictModeError, kinematics_participant

    cfg = _cfg(config, settings)
    try:
        rows = kinematics_participant(manifest, cfg, steps, summary, out_manifest)
    except StrictModeError as exc:
        _fail(str(exc))
    bad = [r for r in rows if r.status != "accepted"]
    for r in bad:
        typer.echo(f"rejected: {r.reason}", err=True)
    typer.echo(f"{manifest}: {len(rows) - len(bad)} trials segmented, {len(bad)} rejected")


@app.command()
def collect(
    steps: list[Path] = typer.Option(..., help="Per-participant step tables (repeat the option)."),
    summary: list[Path] = typer.Option(..., help="Per-participant summaries (repeat)."),
    manifest: list[Path] = typer.Option(..., help="Manifests of every stage (repeat)."),
    trials: Path = typer.Option(..., help="results/trials.parquet"),
    trial_summary: Path = typer.Option(..., help="results/trial_summary.parquet"),
    rejected: Path = typer.Option(..., help="results/ingest/rejected.tsv"),
) -> None:
    """Merge the per-participant tables and list every rejected file."""
    from carefulness.stages import collect as run

    n, bad = run(steps, summary, manifest, trials, trial_summary, rejected)
    typer.echo(f"{n} trials in {trials}; {bad} rejected files listed in {rejected}")


# --------------------------------------------------------------------------- models and figures


@app.command()
def fit(
    trials: Path = typer.Argument(..., help="results/trials.parquet"),
    out_dir: Path = typer.Option(..., "-o", "--out-dir", help="Folder for <label>.json model files."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Fit one SEDS model per label on the training split of the config."""
    from carefulness.stages import fit_models

    cfg = _cfg(config, settings)
    try:
        facts = fit_models(trials, cfg, out_dir)
    except ValueError as exc:
        _fail(str(exc))
    for label, f in facts.items():
        typer.echo(f"{label}: K={f['n_components']} on {f['n_trials']} trials ({f['n_samples']} samples)")


@app.command("model-selection")
def model_selection_cmd(
    train: Path = typer.Argument(..., help="results/train.parquet"),
    output: Path = typer.Option(..., "-o", "--output", help="CSV to write."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """K and objective by leave-one-participant-out on the training split."""
    from carefulness.stages import model_selection

    typer.echo(str(model_selection(train, _cfg(config, settings), output)))


@app.command()
def figure(
    name: str = typer.Argument(..., help="fig2 or fig4"),
    trials: Path = typer.Option(..., help="results/trials.parquet"),
    summary: Path = typer.Option(..., help="results/trial_summary.parquet"),
    out: Path = typer.Option(..., "-o", "--out", help="Output stem: writes <stem>.png and <stem>.svg."),
    table: Optional[Path] = typer.Option(None, help="Also write the figure's numbers as CSV."),
    models: Optional[Path] = typer.Option(None, help="Folder with the model files (fig4)."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Draw a paper figure from the workflow's tables."""
    from carefulness.stages import draw_figure

    cfg = _cfg(config, settings)
    try:
        draw_figure(name, cfg, trials=trials, summary=summary, out=out, table=table, models=models)
    except ValueError as exc:
        _fail(str(exc))
    typer.echo(f"{out}.png")


@app.command("train-set")
def train_set(
    steps: list[Path] = typer.Argument(..., help="Step tables of the training participants."),
    output: Path = typer.Option(..., "-o", "--output", help="results/train.parquet"),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Collect the training split's steps (training participants with the training objects)."""
    from carefulness.stages import train_set as run

    n = run(steps, _cfg(config, settings), output)
    typer.echo(f"{output}: {n} training trials")


@app.command()
def replay(
    steps: Path = typer.Argument(..., help="A participant's step table (results/kinematics/<participant>.parquet)."),
    models: Path = typer.Option(..., help="Folder with the fitted models."),
    train: Path = typer.Option(..., help="results/train.parquet (fits the baseline)."),
    out_dir: Path = typer.Option(..., help="Folder for <object>/<condition>/<trial>.parquet."),
    predictions: Path = typer.Option(..., help="Per-trial predictions Parquet to write."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Every trial of a participant through the paper's classifier, the LLR and the baseline."""
    from carefulness.stages import replay_participant

    n = replay_participant(steps, models, train, _cfg(config, settings), out_dir, predictions)
    typer.echo(f"{steps}: {n} trials replayed")


@robot_app.command("replay")
def robot_replay(
    replay_dir: Path = typer.Argument(..., help="A participant's replay folder (results/replay/<participant>)."),
    predictions: Path = typer.Option(..., help="The participant's predictions."),
    rrd_dir: Path = typer.Option(..., help="Folder for <object>/<condition>/<trial>.rrd."),
    outcomes: Path = typer.Option(..., help="Per-trial robot outcomes Parquet to write."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """After each trial, the simulated iiwa picks and places the cup in the mode the classifier decided."""
    from carefulness.stages import robot_participant

    n = robot_participant(replay_dir, predictions, _cfg(config, settings), rrd_dir, outcomes)
    typer.echo(f"{rrd_dir}: {n} trials handled by the robot")


@robot_app.command("demo")
def robot_demo(
    rrd: Path = typer.Option(..., "--rrd", help="The .rrd to write."),
) -> None:
    """One careful and one not-careful pick and place of a full cup, recorded for the Rerun viewer."""
    from carefulness.robot.demo import record_demo

    record_demo(rrd)
    typer.echo(f"{rrd}")


@app.command()
def sweep(
    models: Path = typer.Option(..., help="Folder with the fitted models."),
    train: Path = typer.Option(..., help="results/train.parquet"),
    output: Path = typer.Option(..., "-o", "--output", help="CSV to write."),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Sensitivity of the classifiers' eps and threshold, on the training split only."""
    from carefulness.stages import classifier_sweep

    frame = classifier_sweep(models, train, _cfg(config, settings), output)
    typer.echo(str(frame))


@app.command("report-robot")
def report_robot(
    predictions: list[Path] = typer.Option(..., help="Per-participant predictions (repeat)."),
    outcomes: list[Path] = typer.Option(..., help="Per-participant robot outcomes (repeat)."),
    rulegraph: Optional[Path] = typer.Option(None, help="DOT from snakemake --rulegraph (Fig. 3)."),
    out_dir: Path = typer.Option(..., help="results/report"),
    config: Optional[Path] = ConfigOpt,
    settings: Optional[str] = SettingsOpt,
) -> None:
    """Table I, the robot outcome table, Fig. 3 and Fig. 7."""
    from carefulness.stages import robot_report

    facts = robot_report(predictions, outcomes, _cfg(config, settings), out_dir, rulegraph)
    typer.echo(f"{out_dir}: {facts['n_trials']} robot trials reported")


@app.command("summary")
def summary_cmd(
    results: Path = typer.Option(..., help="The results folder (reads its report tables)."),
    logs: str = typer.Option(..., help="The logs folder the results came from (named in the summary)."),
    output: Path = typer.Option(..., "-o", "--output", help="summary.md"),
) -> None:
    """summary.md: every headline number of the paper beside ours."""
    from carefulness.stages import summary

    summary(results, logs, output)
    typer.echo(str(output))


@app.command("report-classifiers")
def report_classifiers(
    predictions: list[Path] = typer.Option(..., help="Per-participant predictions (repeat)."),
    replay: list[Path] = typer.Option(..., help="Per-participant replay folders (repeat)."),
    out_dir: Path = typer.Option(..., help="results/report"),
) -> None:
    """Fig. 5, Fig. 6, the anticipation curve, per-participant and per-object tables, predictions.csv."""
    from carefulness.stages import classifier_report

    facts = classifier_report(predictions, replay, out_dir)
    typer.echo(f"{out_dir}: {facts['n_trials']} trials reported")


# --------------------------------------------------------------------------- bench

JsonOpt = typer.Option(..., "--json", help="Where to write the results (JSON).")


def _bench_done(payload: dict, out: Path) -> None:
    import platform

    payload.setdefault("machine", {})
    payload["machine"].update({"python": platform.python_version(), "platform": platform.platform()})
    _write_json(out, payload)
    typer.echo(f"{out}")


def _load_models(folder: Optional[Path]) -> Optional[list]:
    """The fitted (not_careful, careful) models from a folder, or None."""
    if folder is None:
        return None
    from carefulness.ds import load_model
    from carefulness.trial import LABELS

    return [load_model(folder / f"{label}.json") for label in LABELS]


@bench_app.command("ingest")
def bench_ingest(
    json_out: Path = JsonOpt,
    size_mb: float = typer.Option(20.0, help="Size of the generated Motive CSV (MB)."),
    repeats: int = typer.Option(5, help="Repetitions (the median is reported)."),
) -> None:
    """Motive CSV parsed into validated trials (MB/s), against polars.read_csv alone."""
    from carefulness.bench.ingest import run

    _bench_done(run(size_mb=size_mb, repeats=repeats), json_out)


@bench_app.command("lasa")
def bench_lasa(
    json_out: Path = JsonOpt,
    shapes: Optional[list[str]] = typer.Option(None, "--shape", help="Only these shapes (repeat); default all 26."),
    repetitions: int = typer.Option(1, help="Repetitions with different seeds."),
    objective: str = typer.Option("mse", help="likelihood or mse."),
    k: str = typer.Option("bic", help="Components per shape: a number, 'bic', or 'cv' (leave-one-demo-out on the training demos)."),
    seed: int = typer.Option(0),
) -> None:
    """SEDS on the LASA handwriting set: velocity RMSE, edot, DTW and fit time per shape."""
    from carefulness.bench.lasa import run

    _bench_done(run(shapes=shapes or None, repetitions=repetitions, objective=objective,
                    k=k if k in ("bic", "cv") else int(k), seed=seed), json_out)


@bench_app.command("controller")
def bench_controller(
    json_out: Path = JsonOpt,
    n_steps: int = typer.Option(5000, help="Control steps timed."),
    seed: int = typer.Option(0),
) -> None:
    """One QP control step (Pinocchio terms + ProxSuite) and the simulation's real-time factor."""
    from carefulness.bench.controller import run

    _bench_done(run(n_steps=n_steps, seed=seed), json_out)


@bench_app.command("classifier")
def bench_classifier(
    json_out: Path = JsonOpt,
    models: Optional[Path] = typer.Option(None, help="Folder with the fitted models (results/models); default: built-in 1-D models."),
    config: Optional[Path] = ConfigOpt,
) -> None:
    """Streaming step latency (us) and batch replay throughput (trial-steps/s) of the classifiers."""
    from carefulness.bench.classifier import run
    from carefulness.config import get

    cfg = _cfg(config, None)
    kw = dict(eps=float(get(cfg, "classifier.eps")), dt=float(get(cfg, "classifier.dt")),
              llr_threshold=float(get(cfg, "classifier.llr_threshold")))
    loaded = _load_models(models)
    _bench_done(run(models=loaded, **kw), json_out)


@bench_app.command("replay")
def bench_replay(
    json_out: Path = JsonOpt,
    models: Optional[Path] = typer.Option(None, help="Folder with the fitted models (default: built-in 1-D models)."),
    trials: Optional[Path] = typer.Option(None, help="results/trials.parquet to draw real trials from."),
    n_trials: int = typer.Option(6, help="Trials timed (the median is reported)."),
    config: Optional[Path] = ConfigOpt,
) -> None:
    """Per-trial cost of the closed loop: classifier, controller (Pinocchio + QP), physics."""
    from carefulness.bench.replay import run
    from carefulness.config import get

    cfg = _cfg(config, None)
    loaded = _load_models(models)
    _bench_done(run(models=loaded, trials=trials, n_trials=n_trials, eps=float(get(cfg, "classifier.eps")),
                    dt=float(get(cfg, "classifier.dt"))), json_out)


def main() -> None:  # pragma: no cover - entry point
    app()


if __name__ == "__main__":  # pragma: no cover
    sys.exit(app())
