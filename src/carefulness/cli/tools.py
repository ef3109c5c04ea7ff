"""The commands a user runs by hand: ingest one file, inspect or export a trial log, view recordings, write the demo cohort."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated, Optional

import typer

from carefulness.cli.common import ConfigOpt, SettingsOpt, echo, load_config

__all__ = ["app"]

app = typer.Typer()


@app.command()
def ingest(
    file: Annotated[Path, typer.Argument(help="A log file: Motive CSV export, legacy per-trial CSV, C3D or a ROS 2 bag (.mcap, .db3).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The MCAP trial log to write.")],
    body: Annotated[Optional[str], typer.Option(help="The tracked rigid body or marker (default: the config's, by task).")] = None,
    participant: Annotated[Optional[str], typer.Option(help="The participant, if the path does not follow the logs/ layout.")] = None,
    object: Annotated[Optional[str], typer.Option("--object", help="The object (cup) handled.")] = None,
    condition: Annotated[Optional[str], typer.Option(help="The condition: a folder name of the config's conditions table (empty, full, half).")] = None,
    trial: Annotated[Optional[str], typer.Option(help="The trial's name.")] = None,
    task: Annotated[str, typer.Option(help="The task (handover or pick-place); picks the tracked body from the config.")] = "handover",
    config: ConfigOpt = None,
    settings: SettingsOpt = None,
) -> None:
    """Read one log file, validate it, and write it as an MCAP trial log."""
    from carefulness.config import conditions, get
    from carefulness.config import condition as condition_of
    from carefulness.errors import CarefulnessError
    from carefulness.io import mcap, read_trial
    from carefulness.io.layout import identity_from_path
    from carefulness.pipeline.ingest import reader_limits
    from carefulness.trial import TrialId

    cfg = load_config(config, settings)
    if condition is not None:
        condition_of(cfg, condition)  # an unknown --condition is refused, naming the known ones
    ident = identity_from_path(file, conditions=conditions(cfg))
    given = [participant, object, condition, trial]
    if any(v is not None for v in given):
        if ident is None and not all(v is not None for v in given):
            raise CarefulnessError(
                "give all of --participant --object --condition --trial (the path does not follow the logs/ layout)",
                path=file)
        base = ident or TrialId("", "", "", "")
        ident = TrialId(participant or base.participant, object or base.object, condition or base.condition,
                        trial or base.trial)
    if ident is None:
        raise CarefulnessError("path does not follow <participant>/<object>/<condition>/<trial>.<ext>; "
                               "give --participant --object --condition --trial", path=file)
    if body is None:
        body = get(cfg, f"tasks.{task}.body")
    label = condition_of(cfg, ident.condition).label
    tr = read_trial(file, body=body, identity=ident, task=task, label=label, **reader_limits(cfg))
    mcap.write_trial(tr, output, raw=file.read_bytes(), raw_name=file.name)
    echo(f"{output}: {tr.n_samples} samples at {tr.rate_hz:g} Hz, body {tr.body!r}, "
         f"label {tr.label or 'none (unlabelled condition)'}")


@app.command()
def inspect(file: Annotated[Path, typer.Argument(help="An MCAP trial log (results/mcap/...).")]) -> None:
    """Print an MCAP trial log's metadata as JSON."""
    from carefulness.io import mcap

    echo(json.dumps(mcap.read_metadata(file), indent=2, sort_keys=True, ensure_ascii=False))


@app.command()
def export(
    file: Annotated[Path, typer.Argument(help="An MCAP trial log (results/mcap/...).")],
    output: Annotated[Path, typer.Option("-o", "--output", help="The table to write: .csv or .parquet.")],
) -> None:
    """Write a trial's samples in SI units (time, position, orientation) as CSV or Parquet."""
    from carefulness.errors import CarefulnessError
    from carefulness.io import mcap

    if output.suffix.lower() not in (".csv", ".parquet"):
        raise CarefulnessError("the output must end in .csv or .parquet", path=output)
    mcap.export_samples(file, output)
    echo(f"{output}")


@app.command()
def view(
    targets: Annotated[list[str], typer.Argument(help="Recordings: .rrd or .mcap files, folders (every .rrd below), or trial keys participant/object/condition/trial (under --results).")],
    results: Annotated[Path, typer.Option(help="The results folder trial keys are looked up in.")] = Path("results"),
    web: Annotated[bool, typer.Option("--web", help="Serve Rerun's web viewer on this machine instead of opening the native viewer.")] = False,
    port: Annotated[int, typer.Option(help="With --web: the web viewer's port (the data's is the next one).")] = 9090,
    dry_run: Annotated[bool, typer.Option("--dry-run", help="Print the rerun command line and exit.")] = False,
) -> None:
    """Open trial recordings in one Rerun viewer, laid out by the trials' blueprint (trials.rbl).

    A participant at once: ``carefulness view results/rrd/p01``; one trial:
    ``carefulness view p01/red-cup/full/1``; an MCAP trial log opens under
    its trial's application id.
    """
    import subprocess
    import tempfile

    from carefulness.errors import CarefulnessError
    from carefulness.record import BLUEPRINT_FILE, application_id_for, rerun_cli, write_blueprint

    files: list[Path] = []
    for target in targets:
        path = Path(target)
        if not path.exists() and not path.suffix:
            path = results / "rrd" / f"{target.strip('/')}.rrd"
        if path.is_dir():
            found = sorted(path.rglob("*.rrd"))
            if not found:
                raise CarefulnessError("no .rrd recordings in this folder", path=path)
            files += found
        elif path.is_file() and path.suffix.lower() in (".rrd", ".mcap"):
            files.append(path)
        else:
            raise CarefulnessError("not a recording (.rrd, .mcap), a folder of them, or a trial key with a "
                                   f"recording under {results / 'rrd'}", path=path)
    work = Path(tempfile.mkdtemp(prefix="carefulness-view-"))
    opened: list[Path] = []
    for f in files:
        if f.suffix.lower() == ".mcap":  # named after its trial: converted with the trial's application id
            from carefulness.io import mcap

            meta = mcap.read_metadata(f)
            key = "/".join(meta.get(k, "") for k in ("participant", "object", "condition", "trial"))
            out = work / f"{len(opened)}_{f.stem}.rrd"
            if not dry_run:
                subprocess.run([rerun_cli(), "mcap", "convert", str(f), "-o", str(out), "--application-id",
                                application_id_for(key)], check=True, capture_output=True)
            opened.append(out)
        else:
            opened.append(f)
    blueprints = sorted({p for f in files if f.suffix.lower() == ".rrd"
                         for p in [next((d / BLUEPRINT_FILE for d in f.parents if (d / BLUEPRINT_FILE).is_file()),
                                        None)] if p is not None})
    if any(f.suffix.lower() == ".rrd" for f in files) and not blueprints:
        blueprints = [write_blueprint(work / BLUEPRINT_FILE)]
    cmd = [rerun_cli(), *map(str, opened), *map(str, blueprints[:1])]
    if web:
        cmd[1:1] = ["--serve-web", "--web-viewer-port", str(port), "--port", str(port + 1)]
    if dry_run:
        echo(" ".join(cmd))
        return
    if web:
        echo(f"http://127.0.0.1:{port}/?url=rerun%2Bhttp%3A%2F%2F127.0.0.1%3A{port + 1}%2Fproxy (Ctrl-C to stop)")
    subprocess.run(cmd, check=False)


@app.command()
def synth(
    out: Annotated[Path, typer.Option("-o", "--out", help="The folder to write the demo cohort to.")] = Path("logs"),
    seed: Annotated[Optional[int], typer.Option(help="The cohort's seed (default: the config's seed).")] = None,
    config: ConfigOpt = None,
) -> None:
    """Write the synthetic demo cohort (virtual participants), byte for byte from a seed."""
    from carefulness.synth import generate

    if seed is None:
        from carefulness.config import get

        seed = int(get(load_config(config, None), "seed"))
    paths = generate(out, seed=seed)
    echo(f"{out}: {len(paths)} files written (synthetic cohort, seed {seed})")


@app.command("readme-results")
def readme_results(
    summary: Annotated[Path, typer.Argument(help="The workflow's summary (results/report/summary.md).")] = Path(
        "results/report/summary.md"),
    readme: Annotated[Path, typer.Option(help="The README whose results block to rewrite.")] = Path("README.md"),
    check: Annotated[bool, typer.Option("--check", help="Only check that the README's block equals the summary's.")] = False,
) -> None:
    """Copy the headline results block of summary.md into the README (or check that they agree)."""
    from carefulness.errors import CarefulnessError
    from carefulness.io import atomic
    from carefulness.report.summary import HEADLINE_BEGIN, HEADLINE_END

    def block(text: str, where: Path) -> tuple[int, int]:
        a, b = text.find(HEADLINE_BEGIN), text.find(HEADLINE_END)
        if a < 0 or b < a:
            raise CarefulnessError(f"no results block ({HEADLINE_BEGIN} ... {HEADLINE_END})", path=where)
        return a, b + len(HEADLINE_END)

    s_text, r_text = summary.read_text(encoding="utf-8"), readme.read_text(encoding="utf-8")
    sa, sb = block(s_text, summary)
    ra, rb = block(r_text, readme)
    if check:
        if r_text[ra:rb] != s_text[sa:sb]:
            raise CarefulnessError(f"the results block differs from {summary}'s; run `carefulness readme-results`",
                                   path=readme)
        echo(f"{readme}: the results block equals {summary}'s")
        return
    atomic.write_text(readme, r_text[:ra] + s_text[sa:sb] + r_text[rb:])
    echo(f"{readme}: results block rewritten from {summary}")
