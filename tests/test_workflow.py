"""End to end: the Snakemake workflow on a small copy of the demo cohort (p01, p03, p07).

Two from-scratch runs into two results folders (run concurrently, to use both
cores) back every test here: the outputs, determinism across the runs, the
no-op rerun, and the incremental dry-run after adding a participant. Strict
mode and layout errors are checked with one ingest job and a dry-run.

The runs target the ingest, kinematics, models, Fig. 2 / Fig. 4 and the
classifier reports only; the robot simulation, the Rerun recordings, the sweep,
model selection, Table I and summary.md are left out to keep this file fast.
"""

from __future__ import annotations

import csv
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import polars as pl
import pytest

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SNAKEMAKE = BIN / "snakemake"
COHORT = ("p01", "p03", "p07")
SPLIT = "split={train: {participants: [p01], objects: [red-cup]}}"
KEYS = ["participant", "object", "condition", "trial"]


def targets(results: Path) -> list[str]:
    r = results
    return [str(p) for p in (
        r / "trials.parquet", r / "trial_summary.parquet", r / "ingest" / "rejected.tsv",
        r / "models" / "not_careful.json", r / "models" / "careful.json",
        r / "report" / "figures" / "fig2_duration_speed.png", r / "report" / "figures" / "fig4_models.png",
        r / "report" / "predictions.csv",
    )]


def snakemake_cmd(logs: Path, results: Path, *extra: str, config: tuple[str, ...] = (), target=None) -> list[str]:
    return [
        str(SNAKEMAKE), "-c2", "--nolock", "--directory", str(REPO),
        "--config", f"logs={logs}", f"results={results}", SPLIT, *config,
        *extra, "--", *(targets(results) if target is None else target),
    ]


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PATH"] = f"{BIN}{os.pathsep}{e.get('PATH', '')}"  # the rules call the venv's `carefulness`
    return e


def snakemake(logs: Path, results: Path, *extra: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(snakemake_cmd(logs, results, *extra, **kw), cwd=REPO, env=env(),
                          capture_output=True, text=True, timeout=600)


def participants_tsv(logs: Path, participants) -> None:
    lines = (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
    rows = [lines[0]] + [ln for ln in lines[1:] if ln.split("\t")[0] in participants]
    (logs / "participants.tsv").write_text("\n".join(rows) + "\n", encoding="utf-8")


def add_participant(logs: Path, p: str) -> None:
    shutil.copytree(REPO / "logs" / p, logs / p)
    row = [ln for ln in (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
           if ln.split("\t")[0] == p]
    with (logs / "participants.tsv").open("a", encoding="utf-8") as fh:
        fh.write(row[0] + "\n")


def truth() -> list[dict[str, str]]:
    """The generator's ground truth for every file of the cohort (one row per file)."""
    with (REPO / "logs" / "synthetic_truth.tsv").open(encoding="utf-8") as fh:
        return [r for r in csv.DictReader(fh, delimiter="\t") if r["participant"] in COHORT]


def key_of(rel: str) -> tuple[str, ...]:
    return Path(rel).with_suffix("").parts


def dry_run_jobs(out: str) -> list[tuple[str, str | None]]:
    """(rule, participant wildcard or None) for every job a dry-run lists."""
    jobs: list[tuple[str, str | None]] = []
    rule, wc = None, None
    for line in out.splitlines():
        m = re.match(r"^(?:local)?rule (\S+):$", line.strip())
        if m:
            if rule is not None:
                jobs.append((rule, wc))
            rule, wc = m.group(1), None
            continue
        m = re.match(r"^wildcards: .*\bparticipant=([^,\s]+)", line.strip())
        if m and rule is not None:
            wc = m.group(1)
    if rule is not None:
        jobs.append((rule, wc))
    return jobs


@pytest.fixture(scope="module")
def wf(tmp_path_factory):
    base = tmp_path_factory.mktemp("workflow")
    logs = base / "logs"
    logs.mkdir()
    for p in COHORT:
        shutil.copytree(REPO / "logs" / p, logs / p)
    participants_tsv(logs, COHORT)
    runs = {}
    procs = {}
    for name in ("a", "b"):
        res = base / f"results_{name}"
        procs[name] = subprocess.Popen(snakemake_cmd(logs, res), cwd=REPO, env=env(), stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, text=True)
        runs[name] = res
    outs = {name: p.communicate(timeout=900)[0] for name, p in procs.items()}
    for name, p in procs.items():
        assert p.returncode == 0, f"snakemake run {name} failed:\n{outs[name][-4000:]}"
    return {"base": base, "logs": logs, "a": runs["a"], "b": runs["b"], "out": outs}


def test_rejected_lists_the_bad_files_with_reasons(wf) -> None:
    rows = list(csv.DictReader((wf["a"] / "ingest" / "rejected.tsv").open(encoding="utf-8"), delimiter="\t"))
    want = {r["path"]: r["reject"] for r in truth() if r["reject"]}
    assert len(want) == 3  # p01: truncated; p03: single row, too short
    got = {r["source"]: r for r in rows}
    assert len(got) == len(rows)  # each file once
    assert set(got) == set(want)
    for src, r in got.items():
        assert r["status"] == "rejected" and r["stage"] in ("ingest", "kinematics")
        assert src in r["reason"], r["reason"]  # the reason names the file (file[:line]: why)
        assert len(r["reason"]) > len(str(wf["logs"] / src)) + 10
    assert "truncated" in got["p01/plastic-cup/full/5.csv"]["reason"]


def test_trials_are_the_accepted_files(wf) -> None:
    trials = pl.read_parquet(wf["a"] / "trials.parquet")
    summary = pl.read_parquet(wf["a"] / "trial_summary.parquet")
    want = {key_of(r["path"]) for r in truth() if not r["reject"]}
    files = {tuple(f.relative_to(wf["logs"]).with_suffix("").parts) for f in wf["logs"].glob("*/*/*/*.*")}
    assert want <= files and len(files) == len(truth())
    assert set(summary.select(KEYS).iter_rows()) == want
    assert summary.height == len(want)
    assert set(trials.select(KEYS).unique().iter_rows()) == want
    assert set(trials["participant"].unique()) == set(COHORT)
    assert trials.filter(pl.col("participant") == "p07")["task"].unique().to_list() == ["pick-place"]
    assert trials["synthetic"].all()


def test_models_fitted_on_the_split(wf) -> None:
    for label in ("not_careful", "careful"):
        doc = json.loads((wf["a"] / "models" / f"{label}.json").read_text(encoding="utf-8"))
        text = json.dumps(doc)
        # provenance: only p01 red-cup trials of this label trained the model
        keys = re.findall(r'"(p\d\d/[^/"]+/(?:empty|full)/[^/"]+)"', text)
        assert keys, "the model file lists its training trials"
        cond = "empty" if label == "not_careful" else "full"
        assert all(k.startswith(f"p01/red-cup/{cond}/") for k in keys), keys


def test_report_files_exist(wf) -> None:
    report = wf["a"] / "report"
    for rel in ("predictions.csv", "confusion.csv", "confusion.md", "anticipation.csv", "by_participant.csv",
                "by_object.csv", "fig2_duration_speed.csv"):
        assert (report / rel).stat().st_size > 0, rel
    for stem in ("fig2_duration_speed", "fig4_models", "fig5_beliefs", "fig6_confusion", "anticipation"):
        for ext in ("png", "svg"):
            assert (report / "figures" / f"{stem}.{ext}").stat().st_size > 1000, f"{stem}.{ext}"
    md = (report / "confusion.md").read_text(encoding="utf-8")
    assert "SYNTHETIC" in md  # made from the synthetic cohort, and it says so
    pred = pl.read_csv(report / "predictions.csv")
    summary = pl.read_parquet(wf["a"] / "trial_summary.parquet")
    assert pred.height == 3 * summary.height  # every trial, three classifiers
    assert set(pred["split"]) == {"train", "test", "pick-place"}
    assert set(pred.filter(pl.col("split") == "train")["participant"]) == {"p01"}
    assert set(pred.filter(pl.col("split") == "train")["object"]) == {"red-cup"}


def test_no_temporaries_left(wf) -> None:
    leftovers = [p for p in wf["a"].rglob("*") if p.is_file() and p.name != ".snakemake_timestamp"
                 and (p.name.startswith(".") or ".tmp" in p.name)]
    assert leftovers == []


def test_second_run_is_a_no_op(wf) -> None:
    res = snakemake(wf["logs"], wf["a"], "-n")
    assert res.returncode == 0, res.stderr
    assert "Nothing to be done" in res.stdout + res.stderr
    assert dry_run_jobs(res.stdout + res.stderr) == []


def test_rerun_from_scratch_is_byte_identical(wf) -> None:
    a, b = wf["a"], wf["b"]
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file())
    assert sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file()) == files
    # Logs and benchmarks differ (timings); the per-participant ingest manifests name their output path.
    skip = {Path("ingest") / f"{p}.tsv" for p in COHORT}
    compared = [f for f in files if f.parts[0] not in ("logs", "benchmarks") and f not in skip]
    assert any(f.suffix == ".png" for f in compared) and any(f.suffix == ".json" for f in compared)
    assert any(f.suffix == ".mcap" for f in compared) and any(f.suffix == ".md" for f in compared)
    differ = [str(f) for f in compared if (a / f).read_bytes() != (b / f).read_bytes()]
    assert differ == []


def test_strict_mode_fails_on_the_bad_file(wf) -> None:
    results = wf["base"] / "results_strict"
    # Snakemake reads --config values with YAML's BaseLoader plus int/float/True/False: `strict=true`
    # would be the string 'true' (and fail the schema); `strict=True` is the boolean.
    res = snakemake(wf["logs"], results, config=("strict=True",), target=[str(results / "ingest" / "p01.tsv")])
    assert res.returncode != 0
    log = (results / "logs" / "ingest" / "p01.log").read_text(encoding="utf-8")
    assert "Traceback" not in log
    errors = [ln for ln in log.splitlines() if ln.startswith("error: ")]
    assert len(errors) == 1 and "p01/plastic-cup/full/5.csv" in errors[0], log
    assert not (results / "ingest" / "p01.tsv").exists()


def test_folder_without_row_stops_at_start(wf) -> None:
    logs = wf["base"] / "logs_bad"
    (logs / "p07" / "blue-mug" / "empty").mkdir(parents=True)
    shutil.copy(REPO / "logs" / "p07" / "blue-mug" / "empty" / "1.csv", logs / "p07" / "blue-mug" / "empty" / "1.csv")
    shutil.copytree(logs / "p07", logs / "p99")
    participants_tsv(logs, ("p07", "p01"))  # p99: a folder without a row; p01: a row without a folder
    results = wf["base"] / "results_bad"
    res = snakemake(logs, results, "-n")
    assert res.returncode != 0
    out = res.stdout + res.stderr
    assert "p99" in out and "no row" in out
    assert "p01" in out and "no folder" in out
    assert not results.exists()  # nothing ran


def test_adding_a_participant_runs_only_its_jobs(wf) -> None:
    logs = wf["logs"]
    add_participant(logs, "p08")
    try:
        res = snakemake(logs, wf["a"], "-n")
        assert res.returncode == 0, res.stderr
        jobs = dry_run_jobs(res.stdout + res.stderr)
    finally:
        shutil.rmtree(logs / "p08")
        participants_tsv(logs, COHORT)
    per_participant = {(r, p) for r, p in jobs if p is not None}
    assert {("ingest", "p08"), ("kinematics", "p08"), ("replay", "p08")} <= per_participant
    assert {p for _, p in per_participant} == {"p08"}, jobs  # nothing for p01, p03, p07
    aggregate = {r for r, p in jobs if p is None}
    assert "fit" not in aggregate and "train_set" not in aggregate  # a test participant does not refit
    assert {"trials", "report_classifiers"} <= aggregate
    assert aggregate <= {"trials", "report_classifiers", "fig2", "fig4"}, aggregate
