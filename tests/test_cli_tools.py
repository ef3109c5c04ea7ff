"""The user tools of the `carefulness` command line (ingest, inspect, export), run as a user runs them: a subprocess.

Each command starts Python with the scientific stack (about a second), so the
independent commands run concurrently in two module-scoped batches (the
second inspects what the first wrote); the tests then check the results.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import polars as pl
import pytest

REPO = Path(__file__).resolve().parents[1]
EXE = Path(sys.executable).parent / "carefulness"
CONFIG = REPO / "workflow" / "config.yaml"
GOOD = REPO / "logs" / "p01" / "red-cup" / "full" / "1.csv"
TRUNCATED = REPO / "logs" / "p01" / "plastic-cup" / "full" / "5.csv"


def cli(*args, cwd: Path) -> subprocess.CompletedProcess:
    env = {**os.environ, "COLUMNS": "200", "NO_COLOR": "1", "TERM": "dumb"}
    env["PATH"] = f"{EXE.parent}{os.pathsep}{env.get('PATH', '')}"
    return subprocess.run([str(EXE), *map(str, args)], cwd=cwd, env=env, capture_output=True, text=True, timeout=120)


def run_all(commands: dict[str, tuple], cwd: Path) -> dict[str, subprocess.CompletedProcess]:
    with ThreadPoolExecutor(max_workers=3) as pool:
        futures = {name: pool.submit(cli, *args, cwd=cwd) for name, args in commands.items()}
        return {name: f.result() for name, f in futures.items()}


def ok(res: subprocess.CompletedProcess) -> subprocess.CompletedProcess:
    assert res.returncode == 0, res.stderr
    return res


def assert_one_error_line(res: subprocess.CompletedProcess, file: Path | str) -> str:
    assert res.returncode != 0, res.stdout
    assert "Traceback" not in res.stderr and "Traceback" not in res.stdout
    lines = res.stderr.splitlines()
    assert len(lines) == 1, res.stderr
    assert lines[0].startswith(f"error: {file}"), lines[0]
    return lines[0]


def put(root: Path, src: Path | None, rel: str, data: bytes | None = None) -> Path:
    dst = root / rel
    dst.parent.mkdir(parents=True, exist_ok=True)
    if src is not None:
        shutil.copy(src, dst)
    else:
        dst.write_bytes(data or b"")
    return dst


@pytest.fixture(scope="module")
def w(tmp_path_factory):
    """Inputs, and the results of every command (two concurrent batches)."""
    d = tmp_path_factory.mktemp("cli")
    logs = d / "logs"
    f = {
        "good": put(logs, GOOD, "p01/red-cup/full/1.csv"),
        "empty": put(logs, None, "p01/red-cup/empty/9.csv", b""),
        "trunc": put(logs, TRUNCATED, "p01/plastic-cup/full/5.csv"),
        "missing": logs / "p01" / "red-cup" / "full" / "missing.csv",
        "loose": put(d, GOOD, "loose.csv"),
        "notmcap": put(d, None, "not.mcap", b"this is not an mcap file"),
    }
    o = {k: d / "out" / f"{k}.mcap" for k in ("good", "empty", "trunc", "body", "missing", "loose", "partial",
                                              "noident", "override", "json", "key", "ful", "half")}
    cfg = ("--config", CONFIG)
    first = {
        "help": ("--help",),
        "noargs": (),
        "good": ("ingest", f["good"], "-o", o["good"], *cfg),
        "empty": ("ingest", f["empty"], "-o", o["empty"], *cfg),
        "trunc": ("ingest", f["trunc"], "-o", o["trunc"], *cfg),
        "body": ("ingest", f["good"], "-o", o["body"], "--body", "nope", *cfg),
        "missing": ("ingest", f["missing"], "-o", o["missing"], *cfg),
        "json": ("ingest", f["good"], "-o", o["json"], "--settings", "{not json"),
        "key": ("ingest", f["good"], "-o", o["key"], "--settings",
                '{"tasks": {"handover": {"body": "wrist"}}, "conditions": {"full": {"label": "careful", "fill": 0.9}}}'),
        "ful": ("ingest", "loose.csv", "-o", o["ful"], "--participant", "p42", "--object", "mug",
                "--condition", "ful", "--trial", "t7", *cfg),
        "half": ("ingest", "loose.csv", "-o", o["half"], "--participant", "p42", "--object", "mug",
                 "--condition", "half", "--trial", "t8", *cfg),
        # relative, shallow paths: outside the <participant>/<object>/<condition>/<trial> layout
        "loose": ("ingest", "loose.csv", "-o", o["loose"], "--participant", "p42", "--object", "mug",
                  "--condition", "empty", "--trial", "t7", *cfg),
        "partial": ("ingest", "loose.csv", "-o", o["partial"], "--participant", "p42", *cfg),
        "noident": ("ingest", "loose.csv", "-o", o["noident"], *cfg),
        "override": ("ingest", f["good"], "-o", o["override"], "--trial", "renamed", *cfg),
        "inspect_bad": ("inspect", f["notmcap"]),
    }
    res = run_all(first, d)
    second = {
        "inspect": ("inspect", o["good"]),
        "inspect_loose": ("inspect", o["loose"]),
        "inspect_override": ("inspect", o["override"]),
        "csv": ("export", o["good"], "-o", d / "export" / "x.csv"),
        "parquet": ("export", o["good"], "-o", d / "export" / "x.parquet"),
        "badsuffix": ("export", o["good"], "-o", d / "export" / "x.json"),
    }
    res.update(run_all(second, d))
    return {"dir": d, "files": f, "out": o, "res": res}


def test_help_lists_commands(w) -> None:
    res = ok(w["res"]["help"])
    from carefulness.cli import app

    names = [c.name or c.callback.__name__.replace("_", "-") for c in app.registered_commands]
    names += [g.name for g in app.registered_groups]
    assert set(names) == {"ingest", "inspect", "export", "view", "synth", "robot", "stage", "bench", "readme-results"}
    for name in names:
        assert f" {name} " in res.stdout, name


def test_no_args_shows_help(w) -> None:
    res = w["res"]["noargs"]
    assert "Usage" in res.stdout + res.stderr and "Traceback" not in res.stderr


def test_ingest_good_file_writes_mcap(w) -> None:
    res = ok(w["res"]["good"])
    out = w["out"]["good"]
    assert res.stdout.startswith(f"{out}: ") and "label careful" in res.stdout
    assert out.read_bytes()[:8] == b"\x89MCAP0\r\n"
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")]  # no temporaries


def test_inspect_prints_json(w) -> None:
    meta = json.loads(ok(w["res"]["inspect"]).stdout)
    assert (meta["participant"], meta["object"], meta["condition"], meta["trial"]) == ("p01", "red-cup", "full", "1")
    assert meta["label"] == "careful" and meta["task"] == "handover" and meta["body"] == "wrist"
    assert int(meta["n_samples"]) > 24 and float(meta["rate_hz"]) == pytest.approx(120.0)
    assert meta["source_format"] == "motive-csv"


def test_inspect_bad_file_one_line(w) -> None:
    assert_one_error_line(w["res"]["inspect_bad"], w["files"]["notmcap"])


def test_export_csv_and_parquet(w) -> None:
    ok(w["res"]["csv"])
    ok(w["res"]["parquet"])
    d = w["dir"] / "export"
    ca, pb = pl.read_csv(d / "x.csv"), pl.read_parquet(d / "x.parquet")
    meta = json.loads(w["res"]["inspect"].stdout)
    assert ca.height == pb.height == int(meta["n_samples"])
    assert ca.columns == pb.columns
    numeric = [c for c, t in zip(pb.columns, pb.dtypes) if t.is_numeric()]
    assert len(numeric) >= 4  # time and x, y, z at least
    for c in numeric:  # the CSV holds the same numbers
        a, b = ca[c].cast(pl.Float64).to_numpy(), pb[c].cast(pl.Float64).to_numpy()
        assert a == pytest.approx(b, rel=1e-6, abs=1e-9, nan_ok=True), c


def test_export_bad_suffix(w) -> None:
    out = w["dir"] / "export" / "x.json"
    assert_one_error_line(w["res"]["badsuffix"], out)
    assert not out.exists()


def test_ingest_empty_file(w) -> None:
    assert_one_error_line(w["res"]["empty"], w["files"]["empty"])
    assert not w["out"]["empty"].exists()


def test_ingest_truncated_names_line(w) -> None:
    f = w["files"]["trunc"]
    line = assert_one_error_line(w["res"]["trunc"], f)
    assert line.startswith(f"error: {f}:")  # file:line
    assert "truncated" in line
    assert not w["out"]["trunc"].exists()


def test_ingest_missing_body(w) -> None:
    line = assert_one_error_line(w["res"]["body"], w["files"]["good"])
    assert "nope" in line
    assert not w["out"]["body"].exists()


def test_ingest_missing_file(w) -> None:
    assert_one_error_line(w["res"]["missing"], w["files"]["missing"])


def test_ingest_bad_settings_json(w) -> None:
    res = w["res"]["json"]
    assert res.returncode != 0 and "Traceback" not in res.stderr
    assert len(res.stderr.splitlines()) == 1
    assert res.stderr.startswith("error: --settings is not valid JSON")


def test_ingest_settings_missing_key_named(w) -> None:
    res = w["res"]["key"]
    assert res.returncode != 0 and "Traceback" not in res.stderr
    assert len(res.stderr.splitlines()) == 1 and res.stderr.startswith("error: ")
    assert "ingest.max_gap_s" in res.stderr


def test_unknown_condition_is_refused_and_half_is_unlabelled(w) -> None:
    res = w["res"]["ful"]
    assert res.returncode == 1 and "Traceback" not in res.stderr
    assert res.stderr == ("error: unknown condition 'ful'; the known condition folders are empty, full, half "
                          "(the conditions table of workflow/config.yaml)\n")
    assert not w["out"]["ful"].exists()
    assert ok(w["res"]["half"]).stdout.endswith("label none (unlabelled condition)\n")


def test_identity_from_options_outside_layout(w) -> None:
    ok(w["res"]["loose"])
    meta = json.loads(ok(w["res"]["inspect_loose"]).stdout)
    assert (meta["participant"], meta["object"], meta["condition"], meta["trial"]) == ("p42", "mug", "empty", "t7")
    assert meta["label"] == "not_careful"


def test_identity_partial_outside_layout_fails(w) -> None:
    line = assert_one_error_line(w["res"]["partial"], "loose.csv")
    assert "--object" in line
    line = assert_one_error_line(w["res"]["noident"], "loose.csv")
    assert "--participant" in line
    assert not w["out"]["partial"].exists() and not w["out"]["noident"].exists()


def test_identity_option_overrides_layout(w) -> None:
    ok(w["res"]["override"])
    meta = json.loads(ok(w["res"]["inspect_override"]).stdout)
    assert (meta["participant"], meta["object"], meta["trial"]) == ("p01", "red-cup", "renamed")


def test_deep_path_outside_layout_needs_identity(tmp_path: Path) -> None:
    f = put(tmp_path, GOOD, "some/deep/folder/take.csv")  # 'folder' is not a condition
    res = cli("ingest", f, "-o", tmp_path / "x.mcap", "--config", CONFIG, cwd=tmp_path)
    assert_one_error_line(res, f)


def test_cli_import_is_lazy(tmp_path: Path) -> None:
    code = (
        "import sys, carefulness.cli\n"
        "heavy = ['numpy', 'polars', 'mujoco', 'rerun', 'scipy', 'sklearn', 'matplotlib', 'pinocchio', 'pandas']\n"
        "print(','.join(m for m in heavy if m in sys.modules))\n"
    )
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == ""


def test_view_opens_a_trial_or_a_participant_with_the_trials_blueprint(tmp_path: Path) -> None:
    """`carefulness view` (dry run): trial keys, folders and files, with the folder's trials.rbl."""
    from carefulness.record import write_blueprint

    rrd = tmp_path / "results" / "rrd" / "p01"
    for rel in ("red-cup/full/1.rrd", "red-cup/empty/2.rrd"):
        (rrd / rel).parent.mkdir(parents=True, exist_ok=True)
        (rrd / rel).write_bytes(b"")
    write_blueprint(rrd / "trials.rbl")
    one = ok(cli("view", "p01/red-cup/full/1", "--dry-run", cwd=tmp_path)).stdout.split()
    assert one[1:] == ["results/rrd/p01/red-cup/full/1.rrd", "results/rrd/p01/trials.rbl"]
    every = ok(cli("view", "results/rrd/p01", "--dry-run", "--web", "--port", "9200", cwd=tmp_path)).stdout.split()
    assert every[1:6] == ["--serve-web", "--web-viewer-port", "9200", "--port", "9201"]
    assert every[6:] == ["results/rrd/p01/red-cup/empty/2.rrd", "results/rrd/p01/red-cup/full/1.rrd",
                         "results/rrd/p01/trials.rbl"]
    res = cli("view", "p02/red-cup/full/1", "--dry-run", cwd=tmp_path)
    assert_one_error_line(res, "results/rrd/p02/red-cup/full/1.rrd")
