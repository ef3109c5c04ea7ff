"""Benchmarks: each writes a JSON file of medians and of ratios against a baseline measured in the same run."""

from __future__ import annotations

from enum import Enum
from pathlib import Path
from typing import Annotated, Any, Optional

import typer

from carefulness.cli.common import ConfigOpt, JsonOpt, echo, load_config, write_json

__all__ = ["app"]

app = typer.Typer(no_args_is_help=True, help="Benchmarks; each writes a JSON file of medians and in-run ratios.")


class Objective(str, Enum):
    """SEDS objectives."""

    likelihood = "likelihood"
    mse = "mse"
    mixed = "mixed"


def parse_k(value: str) -> int | str:
    """``--k``: a number of components, ``bic`` or ``cv``."""
    if value in ("bic", "cv"):
        return value
    try:
        k = int(value)
    except ValueError:
        raise typer.BadParameter(f"{value!r} is not a number of components, 'bic' or 'cv'") from None
    if k < 1:
        raise typer.BadParameter(f"{value!r}: need at least one component")
    return k


def _done(payload: dict[str, Any], out: Path) -> None:
    from carefulness.bench.machine import machine_facts

    payload["machine"] = machine_facts() | payload.get("machine", {})
    write_json(out, payload)
    echo(f"{out}")


def _fold(folder: Optional[Path]) -> tuple[Optional[list[Any]], Any]:
    """A fold folder's fitted (not_careful, careful) models and selected settings (its ``selection.json``),
    checked as a replay checks them; without a fold: no models (the bench's built-in ones) and the defaults."""
    from carefulness.pipeline.replay import Hyperparameters, load_fold

    if folder is None:
        return None, Hyperparameters()
    ff = load_fold(folder)
    return ff.models, ff.hyperparameters


@app.command("ingest")
def ingest(
    json_out: JsonOpt,
    size_mb: Annotated[float, typer.Option(help="Size of the generated Motive CSV [MB].")] = 20.0,
    repeats: Annotated[int, typer.Option(help="Repetitions (the median is reported).")] = 5,
) -> None:
    """Motive CSV parsed into validated trials (MB/s), against polars.read_csv alone."""
    from carefulness.bench.ingest import run

    _done(run(size_mb=size_mb, repeats=repeats), json_out)


@app.command("lasa")
def lasa(
    json_out: JsonOpt,
    shapes: Annotated[Optional[list[str]], typer.Option("--shape", help="Only these LASA shapes (repeat); default all 26.")] = None,
    repetitions: Annotated[int, typer.Option(help="Repetitions with different seeds.")] = 1,
    objective: Annotated[Optional[Objective], typer.Option(help="The SEDS objective (default: the benchmark's).")] = None,
    k: Annotated[Optional[str], typer.Option(
        help="Components per shape: a number, 'bic', or 'cv' (leave-one-demonstration-out on the training demos); "
             "default: the benchmark's.", parser=parse_k)] = None,
    seed: Annotated[int, typer.Option(help="Seed of the first repetition.")] = 0,
    n_jobs: Annotated[int, typer.Option(help="Processes fitting the shapes in parallel.", min=1)] = 2,
    baseline: Annotated[bool, typer.Option(help="Also fit the previous default settings, for in-run ratios.")] = True,
) -> None:
    """SEDS on the LASA handwriting set: velocity RMSE, edot, DTW and fit time per shape, against a baseline."""
    from carefulness.bench.lasa import run

    _done(run(shapes=shapes or None, repetitions=repetitions, seed=seed, n_jobs=n_jobs, baseline=baseline,
              objective=objective.value if objective else None, k=k), json_out)  # fmt: skip


@app.command("controller")
def controller(
    json_out: JsonOpt,
    n_steps: Annotated[int, typer.Option(help="Control steps of the random-target stress run.")] = 5000,
    seed: Annotated[int, typer.Option(help="Seed of the random targets.")] = 0,
    repeats: Annotated[int, typer.Option(help="Rounds (the median is reported, with the spread).")] = 3,
) -> None:
    """One control step (Pinocchio terms + the 7-variable QP) in the pick and place, against mj_step."""
    from carefulness.bench.controller import run

    _done(run(n_steps=n_steps, seed=seed, repeats=repeats), json_out)


@app.command("classifier")
def classifier(
    json_out: JsonOpt,
    fold: Annotated[Optional[Path], typer.Option(
        help="A fold folder (results/folds/paper): its models and selected settings; default: built-in 1-D models.")] = None,
    config: ConfigOpt = None,
) -> None:
    """Streaming step latency (us) and batch replay throughput (trial-steps/s) of the classifiers."""
    import math

    from carefulness.bench.classifier import run
    from carefulness.config import get

    cfg = load_config(config, None)
    models, hp = _fold(fold)
    kw = dict(eps=hp.eps, dt=float(get(cfg, "classifier.dt")),
              llr_threshold=math.log(hp.llr_commit / (1.0 - hp.llr_commit)))
    _done(run(models=models, **kw), json_out)


@app.command("replay")
def replay(
    json_out: JsonOpt,
    fold: Annotated[Optional[Path], typer.Option(
        help="A fold folder (results/folds/paper): its models and selected settings; default: built-in 1-D models.")] = None,
    trials: Annotated[Optional[Path], typer.Option(help="A per-step table to draw real trials from (results/trials.parquet).")] = None,
    n_trials: Annotated[int, typer.Option(help="Trials timed (the median is reported).")] = 12,
    config: ConfigOpt = None,
) -> None:
    """Per-trial cost of the closed loop: classifier, controller (Pinocchio + QP), physics."""
    from carefulness.bench.replay import run
    from carefulness.config import get

    cfg = load_config(config, None)
    models, hp = _fold(fold)
    _done(run(models=models, trials=trials, n_trials=n_trials, eps=hp.eps,
              dt=float(get(cfg, "classifier.dt"))), json_out)


@app.command("workflow")
def workflow(
    json_out: JsonOpt,
    scale: Annotated[Optional[list[int]], typer.Option(
        "--scale", help="Cohort scales to time (repeat): every participant k times. Default: 1 and 4.")] = None,
    cores: Annotated[int, typer.Option(help="Cores snakemake may use.")] = 2,
    keep: Annotated[Optional[Path], typer.Option(help="Move each scale's results folder here (<keep>/x<k>).")] = None,
    baseline: Annotated[Optional[Path], typer.Option(
        "--baseline", help="Another checkout of the project (e.g. `git worktree add ../before <commit>`, with its "
                           ".venv made by its ./run) to run on the same logs just before this one, for the robot "
                           "stage's cost per trial as a ratio measured on one machine.")] = None,
    baseline_scale: Annotated[Optional[list[int]], typer.Option(
        "--baseline-scale", help="Scales at which the baseline runs (repeat). Default: 1.")] = None,
) -> None:
    """The whole workflow from an empty results folder, and a no-op rerun, per cohort scale (run in the repository)."""
    from carefulness.bench.workflow import run

    _done(run(scales=tuple(scale or (1, 4)), cores=cores, keep=keep, baseline=baseline,
              baseline_scales=tuple(baseline_scale or (1,))), json_out)


@app.command("table")
def table(
    folder: Annotated[Path, typer.Option(help="The folder of the bench JSON files.")] = Path("bench/results"),
    readme: Annotated[Path, typer.Option(help="The README whose table is rewritten.")] = Path("README.md"),
    check: Annotated[bool, typer.Option("--check", help="Only check that the README holds the table; exit 1 if not.")] = False,
) -> None:
    """Rewrite the README's benchmark table from the bench JSON files (between its markers)."""
    from carefulness.bench.table import update_readme

    ok = update_readme(readme, folder, check=check)
    if check and not ok:
        echo(f"{readme}: the benchmark table differs from {folder}/*.json; run `carefulness bench table`")
        raise typer.Exit(1)
    echo(f"{readme}")


@app.command("outcomes")
def outcomes(
    json_out: JsonOpt,
    before: Annotated[Path, typer.Option(help="The robot outcome table before (results/report/robot_outcomes.csv).")],
    after: Annotated[Path, typer.Option(help="The robot outcome table after.")],
) -> None:
    """Compare two robot outcome tables trial by trial within the stated tolerances; exit 1 if they differ."""
    from carefulness.bench.outcomes import compare

    result = compare(before, after)
    _done(result, json_out)
    if not result["ok"]:
        echo("\n".join(result["failures"]))
        raise typer.Exit(1)
