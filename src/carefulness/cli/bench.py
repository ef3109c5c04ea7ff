"""Benchmarks: each writes a JSON file of medians and of ratios against a baseline measured in the same run."""

from __future__ import annotations

import platform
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
    payload.setdefault("machine", {})
    payload["machine"].update({"python": platform.python_version(), "platform": platform.platform()})
    write_json(out, payload)
    echo(f"{out}")


def _load_models(folder: Optional[Path]) -> Optional[list[Any]]:
    """The fitted (not_careful, careful) models from a folder, or None."""
    if folder is None:
        return None
    from carefulness.io.modelfile import load_model
    from carefulness.trial import LABELS

    return [load_model(folder / f"{label}.json") for label in LABELS]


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
    n_steps: Annotated[int, typer.Option(help="Control steps timed.")] = 5000,
    seed: Annotated[int, typer.Option(help="Seed of the random states.")] = 0,
) -> None:
    """One QP control step (Pinocchio terms + ProxSuite) and the simulation's real-time factor."""
    from carefulness.bench.controller import run

    _done(run(n_steps=n_steps, seed=seed), json_out)


@app.command("classifier")
def classifier(
    json_out: JsonOpt,
    models: Annotated[Optional[Path], typer.Option(
        help="The folder holding fitted model files (results/models); default: built-in 1-D models.")] = None,
    config: ConfigOpt = None,
) -> None:
    """Streaming step latency (us) and batch replay throughput (trial-steps/s) of the classifiers."""
    from carefulness.bench.classifier import run
    from carefulness.config import get

    cfg = load_config(config, None)
    kw = dict(eps=float(get(cfg, "classifier.eps")), dt=float(get(cfg, "classifier.dt")),
              llr_threshold=float(get(cfg, "classifier.llr_threshold")))
    _done(run(models=_load_models(models), **kw), json_out)


@app.command("replay")
def replay(
    json_out: JsonOpt,
    models: Annotated[Optional[Path], typer.Option(
        help="The folder holding fitted model files (default: built-in 1-D models).")] = None,
    trials: Annotated[Optional[Path], typer.Option(help="A per-step table to draw real trials from (results/trials.parquet).")] = None,
    n_trials: Annotated[int, typer.Option(help="Trials timed (the median is reported).")] = 6,
    config: ConfigOpt = None,
) -> None:
    """Per-trial cost of the closed loop: classifier, controller (Pinocchio + QP), physics."""
    from carefulness.bench.replay import run
    from carefulness.config import get

    cfg = load_config(config, None)
    _done(run(models=_load_models(models), trials=trials, n_trials=n_trials, eps=float(get(cfg, "classifier.eps")),
              dt=float(get(cfg, "classifier.dt"))), json_out)
