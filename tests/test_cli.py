"""The one error path of the command line (carefulness.cli.main): every command, a missing input and a wrong file.

Each case runs ``main([...])`` in this process (the commands' heavy imports
happen once) and checks the whole of stderr: exactly one line,
``error: <file>[:<line>]: <reason>``, no traceback, and a non-zero status.
"""

from __future__ import annotations

from pathlib import Path

import re

import numpy as np
import pytest

from carefulness.cli import main

REPO = Path(__file__).resolve().parents[1]
CONFIG = REPO / "workflow" / "config.yaml"


def run(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str, str]:
    code = main([str(a) for a in args])
    out, err = capsys.readouterr()
    return code, out, err


def one_error(capsys: pytest.CaptureFixture[str], *args: object) -> tuple[int, str]:
    code, out, err = run(capsys, *args)
    assert code != 0, out
    assert "Traceback" not in err and "Traceback" not in out
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("error: "), lines[0]
    return code, lines[0]


@pytest.fixture()
def files(tmp_path: Path) -> dict[str, Path]:
    """A missing path, a text file, an empty folder, a folder that holds a text file as a 'model', an empty
    table, and fold folders: one whose models are text, one with models and no selection.json."""
    import polars as pl

    from carefulness.ds import SEDS
    from carefulness.io.modelfile import save_model

    text = tmp_path / "notes.txt"
    text.write_text("participant,trial\np01,1\n")
    empty = tmp_path / "empty"
    empty.mkdir()
    models = tmp_path / "models"
    models.mkdir()
    for label in ("careful", "not_careful"):
        (models / f"{label}.json").write_text("{not a model")
    table = tmp_path / "empty.parquet"
    pl.DataFrame().write_parquet(table)
    bad_fold = tmp_path / "folds" / "paper"
    bad_fold.mkdir(parents=True)
    (bad_fold / "models").symlink_to(models, target_is_directory=True)
    no_selection = tmp_path / "folds2" / "paper"
    x = np.linspace(0.4, 0.0, 40)[:, None]
    for label in ("careful", "not_careful"):
        save_model(SEDS(n_components=1, random_state=0).fit(x, -x), no_selection / "models" / f"{label}.json",
                   provenance={"label": label})
    return {"missing": tmp_path / "missing.parquet", "text": text, "empty": empty, "models": models,
            "out": tmp_path / "out", "table": table, "bad_fold": bad_fold, "no_selection": no_selection}


def test_usage_errors_are_one_line_with_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, line = one_error(capsys, "bogus")
    assert code == 2 and line == "error: carefulness: No such command 'bogus'."
    code, line = one_error(capsys, "stage", "fit")
    assert code == 2 and line == "error: carefulness stage fit: Missing argument 'fold'."
    code, line = one_error(capsys, "stage", "fit", "paper", "--out-dir", "m", "--bogus")
    assert code == 2 and line == "error: carefulness stage fit: No such option: --bogus"
    # the commands the folds replaced are gone, and say so in one line
    for gone in ("train-set", "model-selection", "sweep"):
        code, line = one_error(capsys, "stage", gone)
        assert code == 2 and line == f"error: carefulness stage: No such command '{gone}'."
    code, line = one_error(capsys, "bench", "lasa", "--json", "x.json", "--k", "seven")
    assert code == 2 and "'seven' is not a number of components, 'bic' or 'cv'" in line


def test_help_is_not_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    for args in ((), ("--help",), ("stage",), ("stage", "--help"), ("bench", "--help"), ("robot", "--help"),
                 ("stage", "fold-data", "--help"), ("stage", "fit", "--help"), ("stage", "replay", "--help")):
        code, out, err = run(capsys, *args)
        assert code == 0 and "Usage" in out and err == "", args


#: Every command a user or a rule runs (``carefulness --help`` and ``carefulness stage --help``), each of which
#: reads a file: the case list below must cover each with a missing input and a file of the wrong kind.
COMMANDS = (
    "ingest", "inspect", "export", "synth", "robot demo",
    "stage ingest", "stage kinematics", "stage collect", "stage fold-data", "stage fit", "stage replay",
    "stage robot", "stage fig2", "stage fig4", "stage reality", "stage report-classifiers", "stage report-robot",
    "stage summary", "bench classifier", "bench replay", "bench outcomes", "bench table", "readme-results",
    "view",
)


def _stage_cases(f: dict[str, Path]) -> dict[str, tuple[tuple[object, ...], Path]]:
    """Per command: (arguments, the file the error must name), once with a missing input, once with a text file."""
    cfg = ("--config", CONFIG)
    out = f["out"]
    cases: dict[str, tuple[tuple[object, ...], Path]] = {}
    for kind in ("missing", "text"):
        src = f[kind]
        cases[f"stage-ingest-{kind}"] = (("stage", "ingest", "p01", "--logs", src, "--task", "handover",
                                          "--out-dir", out / "mcap", "--manifest", out / "i.tsv", *cfg), src)
        cases[f"stage-kinematics-{kind}"] = (("stage", "kinematics", src, "--steps", out / "s.parquet", "--summary",
                                              out / "u.parquet", "--manifest", out / "m.tsv",
                                              "--stream", out / "c.parquet", *cfg), src)
        cases[f"stage-collect-{kind}"] = (("stage", "collect", "--steps", src, "--summary", src, "--manifest", src,
                                           "--trials", out / "t.parquet", "--trial-summary", out / "u.parquet",
                                           "--rejected", out / "r.tsv"), src)
        cases[f"stage-fold-data-{kind}"] = (("stage", "fold-data", "paper", "--participant", "p01", "--steps", src,
                                             "--stream", src, "-o", out / "train.parquet",
                                             "--stream-out", out / "train_stream.parquet"), src)
        cases[f"stage-fold-data-stream-{kind}"] = (("stage", "fold-data", "paper", "--participant", "p01",
                                                    "--steps", f["table"], "--stream", src,
                                                    "-o", out / "train.parquet",
                                                    "--stream-out", out / "train_stream.parquet"), src)
        cases[f"stage-fit-{kind}"] = (("stage", "fit", "paper", "--participant", "p01", "--train", src,
                                       "--stream", src, "-o", out / "folds" / "paper", *cfg), src)
        cases[f"stage-replay-{kind}"] = (("stage", "replay", src, "--stream", src, "--fold", f["no_selection"],
                                          "--out-dir", out / "replay", "--predictions", out / "p.parquet",
                                          "--anticipation", out / "a.parquet", *cfg), src)
        cases[f"stage-robot-predictions-{kind}"] = (("stage", "robot", f["empty"], "--predictions", src,
                                                     "--rrd-dir", out / "rrd", "--outcomes", out / "o.parquet",
                                                     *cfg), src)
        cases[f"stage-fig2-{kind}"] = (("stage", "fig2", "--summary", src, "-o", out / "fig2", *cfg), src)
        cases[f"bench-outcomes-before-{kind}"] = (("bench", "outcomes", "--json", out / "b.json", "--before", src,
                                                   "--after", src), src)
        cases[f"bench-table-readme-{kind}"] = (("bench", "table", "--readme", src, "--folder", out), src)
        cases[f"stage-fig4-{kind}"] = (("stage", "fig4", "--trials", src, "--summary", src, "--models", f["models"],
                                        "-o", out / "fig4", *cfg), src)
        cases[f"stage-reality-{kind}"] = (("stage", "reality", "--summary", src, "-o", out / "reality.csv",
                                           "--markdown", out / "reality.md"), src)
        cases[f"stage-report-classifiers-{kind}"] = (("stage", "report-classifiers", "--predictions", src,
                                                      "--anticipation", src, "--replay", f["empty"],
                                                      "--fold", f["empty"], "--out-dir", out / "report", *cfg), src)
        cases[f"stage-report-classifiers-anticipation-{kind}"] = (
            ("stage", "report-classifiers", "--predictions", f["table"], "--anticipation", src, "--replay",
             f["empty"], "--fold", f["empty"], "--out-dir", out / "report", *cfg), src)
        cases[f"stage-report-robot-{kind}"] = (("stage", "report-robot", "--predictions", src, "--outcomes", src,
                                                "--out-dir", out / "report", *cfg), src)
        cases[f"inspect-{kind}"] = (("inspect", src), src)
        cases[f"export-{kind}"] = (("export", src, "-o", out / "x.csv"), src)
        cases[f"ingest-{kind}"] = (("ingest", src, "-o", out / "x.mcap", "--participant", "p", "--object", "o",
                                    "--condition", "full", "--trial", "1", *cfg), src)
        # a config that is missing, or not a mapping (a CSV is a YAML string)
        cases[f"synth-config-{kind}"] = (("synth", "-o", out / "logs", "--config", src), src)
        cases[f"robot-demo-config-{kind}"] = (("robot", "demo", "--rrd", out / "demo.rrd", "--config", src), src)
        cases[f"stage-fit-config-{kind}"] = (("stage", "fit", "paper", "--participant", "p01", "--train",
                                              f["table"], "--stream", f["table"], "-o", out / "folds" / "paper",
                                              "--config", src), src)
    cases["stage-summary-missing"] = (("stage", "summary", "--results", f["empty"], "--logs", "logs", "-o",
                                       out / "summary.md", *cfg), f["empty"] / "report" / "predictions.csv")
    # a fold folder that is missing, whose models are not models, or that has no selection.json
    cases["stage-replay-fold-missing"] = (("stage", "replay", f["table"], "--stream", f["table"], "--fold",
                                           f["missing"], "--out-dir", out / "replay", "--predictions",
                                           out / "p.parquet", "--anticipation", out / "a.parquet", *cfg), f["missing"])
    cases["stage-replay-fold-models-text"] = (("stage", "replay", f["table"], "--stream", f["table"], "--fold",
                                               f["bad_fold"], "--out-dir", out / "replay", "--predictions",
                                               out / "p.parquet", "--anticipation", out / "a.parquet", *cfg),
                                              f["bad_fold"] / "models" / "not_careful.json")
    cases["stage-replay-fold-no-selection"] = (("stage", "replay", f["table"], "--stream", f["table"], "--fold",
                                                f["no_selection"], "--out-dir", out / "replay", "--predictions",
                                                out / "p.parquet", "--anticipation", out / "a.parquet", *cfg),
                                               f["no_selection"] / "selection.json")
    cases["stage-report-classifiers-fold-no-selection"] = (
        ("stage", "report-classifiers", "--predictions", f["table"], "--anticipation", f["table"], "--replay",
         f["empty"], "--fold", f["no_selection"], "--out-dir", out / "report", *cfg),
        f["no_selection"] / "selection.json")
    cases["bench-classifier-fold-models-text"] = (("bench", "classifier", "--json", out / "b.json", "--fold",
                                                   f["bad_fold"], *cfg), f["bad_fold"] / "models" / "not_careful.json")
    cases["bench-classifier-fold-missing"] = (("bench", "classifier", "--json", out / "b.json", "--fold",
                                               f["missing"], *cfg), f["missing"])
    cases["bench-replay-fold-no-selection"] = (("bench", "replay", "--json", out / "b.json", "--fold",
                                                f["no_selection"], *cfg), f["no_selection"] / "selection.json")
    # the README's results block: a missing summary, a summary or README without the block
    cases["readme-results-summary-missing"] = (("readme-results", f["missing"], "--readme", f["text"]), f["missing"])
    cases["readme-results-summary-text"] = (("readme-results", f["text"], "--readme", f["text"]), f["text"])
    cases["bench-replay-trials"] = (("bench", "replay", "--json", out / "b.json", "--trials", f["text"], *cfg),
                                    f["text"])
    cases["bench-replay-trials-missing"] = (("bench", "replay", "--json", out / "b.json", "--trials", f["missing"],
                                             *cfg), f["missing"])
    cases["stage-robot-replay-missing"] = (("stage", "robot", f["missing"], "--predictions", f["text"],
                                            "--rrd-dir", out / "rrd", "--outcomes", out / "o.parquet", *cfg),
                                           f["missing"])
    cases["view-not-a-recording"] = (("view", f["text"], "--dry-run"), f["text"])
    cases["view-folder-without-recordings"] = (("view", f["empty"], "--dry-run"), f["empty"])
    return cases


_NAMES = ("missing", "text", "empty", "models", "out", "table", "bad_fold", "no_selection")
CASES = sorted(_stage_cases({k: Path(k) for k in _NAMES}))


#: Commands that read no input file (they generate their own data): no missing-input case for them.
NO_INPUT = {"bench ingest", "bench lasa", "bench controller", "bench workflow"}


def test_the_cases_cover_every_command(capsys: pytest.CaptureFixture[str]) -> None:
    """Each command of the app has cases (so a new command needs its own), and no case runs a removed one."""
    listed = set()
    for group in ((), ("stage",), ("robot",), ("bench",)):
        code, out, _ = run(capsys, *group, "--help")
        assert code == 0
        listed |= {" ".join((*group, c)) for c in _commands_in_help(out)}
    listed -= {"stage", "robot", "bench"}  # the groups themselves
    assert listed - NO_INPUT == set(COMMANDS), listed ^ set(COMMANDS)
    covered = {" ".join(str(a) for a in args[:2]) if args[0] in ("stage", "robot", "bench") else str(args[0])
               for args, _ in _stage_cases({k: Path(k) for k in _NAMES}).values()}
    assert covered == set(COMMANDS), set(COMMANDS) ^ covered


def _commands_in_help(text: str) -> set[str]:
    """Command names of a typer/rich help screen's Commands panel."""
    names = set()
    in_panel = False
    for line in text.splitlines():
        if "Commands" in line:
            in_panel = True
            continue
        if in_panel:
            m = re.match(r"[│|]\s(\S+)\s{2,}", line)
            if m:
                names.add(m.group(1))
    return names


@pytest.mark.parametrize("case", CASES)
def test_every_command_names_the_bad_input_in_one_line(
    capsys: pytest.CaptureFixture[str], files: dict[str, Path], case: str
) -> None:
    args, culprit = _stage_cases(files)[case]
    _, line = one_error(capsys, *args)
    assert line.startswith(f"error: {culprit}"), line
    assert not (files["out"] / "folds" / "paper" / "selection.json").exists()
    assert not (files["out"] / "p.parquet").exists()


# --------------------------------------------------------------------------- a full disk


ENOSPC = "no space left on device (free some space, or point results: at a larger disk)"
TRIAL = REPO / "logs" / "p01" / "red-cup" / "full" / "1.csv"


@pytest.fixture()
def full_disk(tmp_path: Path):
    from _tmpfs import fill, small_tmpfs

    with small_tmpfs(tmp_path / "disk", "256k") as disk:
        fill(disk)
        yield disk


def test_full_disk_names_the_output_file(capsys: pytest.CaptureFixture[str], tmp_path: Path,
                                         full_disk: Path) -> None:
    trial = tmp_path / "trial.mcap"
    assert main(["ingest", str(TRIAL), "-o", str(trial), "--config", str(CONFIG)]) == 0
    capsys.readouterr()
    out = full_disk / "export" / "trial.csv"
    code, line = one_error(capsys, "export", trial, "-o", out)
    assert code == 1 and line == f"error: {out}: {ENOSPC}"
    mcap_out = full_disk / "again.mcap"
    code, line = one_error(capsys, "ingest", TRIAL, "-o", mcap_out, "--config", CONFIG)
    assert code == 1 and line == f"error: {mcap_out}: {ENOSPC}"
    assert sorted(p.name for p in full_disk.rglob("*")) == ["export", "filler"]  # no partial output


def _job(args: list[str], log: Path) -> tuple[int, str]:
    """Run the CLI as a workflow job does (common.smk's shell prefix): output into ``log``, the terminal's
    stderr handed over as fd 3. Returns the status and what reached the terminal."""
    import os
    import shlex
    import subprocess
    import sys

    exe = Path(sys.executable).parent / "carefulness"
    cmd = f"exec 3>&2; export CAREFULNESS_ERROR_FD=3; {shlex.quote(str(exe))} {shlex.join(args)} > {shlex.quote(str(log))} 2>&1"
    res = subprocess.run(["bash", "-c", cmd], capture_output=True, text=True, timeout=120, env=dict(os.environ))
    return res.returncode, res.stderr


def test_a_log_on_a_full_disk_still_gets_the_error_to_the_terminal(tmp_path: Path, full_disk: Path) -> None:
    """The job's log cannot take the error line: it goes to the workflow's error descriptor instead."""
    missing = tmp_path / "missing.parquet"
    code, said = _job(["stage", "fit", "paper", "--participant", "p01", "--train", str(missing), "--stream",
                       str(missing), "-o", str(tmp_path / "m"), "--config", str(CONFIG)], full_disk / "fit.log")
    assert code == 1 and said == f"error: {missing}: no such file\n"
    # A command that succeeds but cannot write its output line to the log: the log is named.
    trial = tmp_path / "trial.mcap"
    assert main(["ingest", str(TRIAL), "-o", str(trial), "--config", str(CONFIG)]) == 0
    log = full_disk / "inspect.log"
    code, said = _job(["inspect", str(trial)], log)
    assert code == 1 and said == f"error: {log}: {ENOSPC}\n"
    assert log.stat().st_size == 0


@pytest.mark.parametrize("user_gl", [None, "egl"])
def test_simulation_only_skips_the_opengl_backend_unless_the_user_chose_one(user_gl: str | None) -> None:
    # In a fresh interpreter (this one has MuJoCo imported already): the robot commands call
    # simulation_only() before their imports, so MuJoCo loads no OpenGL backend; a MUJOCO_GL the user
    # set wins.
    import os
    import subprocess
    import sys

    env = {k: v for k, v in os.environ.items() if k != "MUJOCO_GL"}
    if user_gl is not None:
        env["MUJOCO_GL"] = user_gl
    code = ("from carefulness.cli.common import simulation_only; simulation_only(); import os, sys, mujoco; "
            "print(os.environ['MUJOCO_GL'], hasattr(mujoco, 'GLContext'), 'glfw' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True).stdout
    assert out.split() == (["disable", "False", "False"] if user_gl is None else ["egl", "True", "False"])
