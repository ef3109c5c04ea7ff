"""The one error path of the command line (carefulness.cli.main): every command, a missing input and a wrong file.

Each case runs ``main([...])`` in this process (the commands' heavy imports
happen once) and checks the whole of stderr: exactly one line,
``error: <file>[:<line>]: <reason>``, no traceback, and a non-zero status.
"""

from __future__ import annotations

from pathlib import Path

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
    """A missing path, a text file, an empty folder, and a folder that holds a text file as a 'model'."""
    text = tmp_path / "notes.txt"
    text.write_text("participant,trial\np01,1\n")
    empty = tmp_path / "empty"
    empty.mkdir()
    models = tmp_path / "models"
    models.mkdir()
    for label in ("careful", "not_careful"):
        (models / f"{label}.json").write_text("{not a model")
    return {"missing": tmp_path / "missing.parquet", "text": text, "empty": empty, "models": models,
            "out": tmp_path / "out"}


def test_usage_errors_are_one_line_with_status_2(capsys: pytest.CaptureFixture[str]) -> None:
    code, line = one_error(capsys, "bogus")
    assert code == 2 and line == "error: carefulness: No such command 'bogus'."
    code, line = one_error(capsys, "stage", "fit")
    assert code == 2 and line == "error: carefulness stage fit: Missing argument 'trials'."
    code, line = one_error(capsys, "stage", "fit", "x.parquet", "--out-dir", "m", "--bogus")
    assert code == 2 and line == "error: carefulness stage fit: No such option: --bogus"
    code, line = one_error(capsys, "bench", "lasa", "--json", "x.json", "--k", "seven")
    assert code == 2 and "'seven' is not a number of components, 'bic' or 'cv'" in line


def test_help_is_not_an_error(capsys: pytest.CaptureFixture[str]) -> None:
    for args in ((), ("--help",), ("stage",), ("stage", "--help"), ("bench", "--help")):
        code, out, err = run(capsys, *args)
        assert code == 0 and "Usage" in out and err == "", args


def _stage_cases(f: dict[str, Path]) -> dict[str, tuple[tuple[object, ...], Path]]:
    """Per stage command: (arguments, the file the error must name), once with a missing input, once with a text file."""
    cfg = ("--config", CONFIG)
    out = f["out"]
    cases: dict[str, tuple[tuple[object, ...], Path]] = {}
    for kind in ("missing", "text"):
        src = f[kind]
        cases[f"kinematics-{kind}"] = (("stage", "kinematics", src, "--steps", out / "s.parquet", "--summary",
                                        out / "u.parquet", "--manifest", out / "m.tsv", *cfg), src)
        cases[f"collect-{kind}"] = (("stage", "collect", "--steps", src, "--summary", src, "--manifest", src,
                                     "--trials", out / "t.parquet", "--trial-summary", out / "u.parquet",
                                     "--rejected", out / "r.tsv"), src)
        cases[f"train-set-{kind}"] = (("stage", "train-set", src, "-o", out / "train.parquet", *cfg), src)
        cases[f"fit-{kind}"] = (("stage", "fit", src, "-o", out / "models", *cfg), src)
        cases[f"model-selection-{kind}"] = (("stage", "model-selection", src, "-o", out / "ms.csv", *cfg), src)
        cases[f"replay-{kind}"] = (("stage", "replay", src, "--models", f["models"], "--train", src, "--out-dir",
                                    out / "replay", "--predictions", out / "p.parquet", *cfg), src)
        cases[f"robot-predictions-{kind}"] = (("stage", "robot", f["empty"], "--predictions", src, "--rrd-dir",
                                               out / "rrd", "--outcomes", out / "o.parquet", *cfg), src)
        cases[f"fig2-{kind}"] = (("stage", "fig2", "--summary", src, "-o", out / "fig2", *cfg), src)
        cases[f"fig4-{kind}"] = (("stage", "fig4", "--trials", src, "--summary", src, "--models", f["models"],
                                  "-o", out / "fig4", *cfg), src)
        cases[f"report-classifiers-{kind}"] = (("stage", "report-classifiers", "--predictions", src, "--replay",
                                                f["empty"], "--out-dir", out / "report"), src)
        cases[f"report-robot-{kind}"] = (("stage", "report-robot", "--predictions", src, "--outcomes", src,
                                          "--out-dir", out / "report", *cfg), src)
        cases[f"inspect-{kind}"] = (("inspect", src), src)
        cases[f"export-{kind}"] = (("export", src, "-o", out / "x.csv"), src)
        cases[f"ingest-{kind}"] = (("ingest", src, "-o", out / "x.mcap", "--participant", "p", "--object", "o",
                                    "--condition", "full", "--trial", "1", *cfg), src)
    cases["summary-missing"] = (("stage", "summary", "--results", f["empty"], "--logs", "logs", "-o",
                                 out / "summary.md"), f["empty"] / "report" / "predictions.csv")
    cases["sweep-models"] = (("stage", "sweep", "--models", f["models"], "--train", f["text"], "-o", out / "sw.csv",
                              *cfg), f["models"])
    cases["bench-classifier-models"] = (("bench", "classifier", "--json", out / "b.json", "--models", f["models"],
                                         *cfg), f["models"])
    cases["bench-replay-trials"] = (("bench", "replay", "--json", out / "b.json", "--trials", f["text"], *cfg),
                                    f["text"])
    cases["ingest-logs-missing"] = (("stage", "ingest", "p01", "--logs", f["missing"], "--task", "handover",
                                     "--out-dir", out / "mcap", "--manifest", out / "i.tsv", *cfg), f["missing"])
    cases["robot-replay-missing"] = (("stage", "robot", f["missing"], "--predictions", f["text"], "--rrd-dir",
                                      out / "rrd", "--outcomes", out / "o.parquet", *cfg), f["missing"])
    return cases


CASES = sorted(_stage_cases({k: Path(k) for k in ("missing", "text", "empty", "models", "out")}))


@pytest.mark.parametrize("case", CASES)
def test_every_command_names_the_bad_input_in_one_line(
    capsys: pytest.CaptureFixture[str], files: dict[str, Path], case: str
) -> None:
    args, culprit = _stage_cases(files)[case]
    _, line = one_error(capsys, *args)
    assert line.startswith(f"error: {culprit}"), line
    assert not (files["out"] / "models" / "careful.json").exists()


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
    code, said = _job(["stage", "fit", str(missing), "-o", str(tmp_path / "m"), "--config", str(CONFIG)],
                      full_disk / "fit.log")
    assert code == 1 and said == f"error: {missing}: no such file\n"
    # A command that succeeds but cannot write its output line to the log: the log is named.
    trial = tmp_path / "trial.mcap"
    assert main(["ingest", str(TRIAL), "-o", str(trial), "--config", str(CONFIG)]) == 0
    log = full_disk / "inspect.log"
    code, said = _job(["inspect", str(trial)], log)
    assert code == 1 and said == f"error: {log}: {ENOSPC}\n"
    assert log.stat().st_size == 0
