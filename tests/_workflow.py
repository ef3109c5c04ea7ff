"""The Snakemake workflow on a small copy of the demo cohort (p01, p03, p07): shared by test_workflow and test_faults.

Both files use :func:`workflow_runs`, two from-scratch runs into two results
folders (run concurrently, to use both cores); the fault tests compare their
interrupted-then-rerun folders with run ``a``. The two files are one xdist
group (``./run tests`` distributes by group), so the runs happen once.

The runs target ingest, kinematics, the models, Fig. 2 / Fig. 4 and the
classifier reports only: the robot simulation, the Rerun recordings, the sweep,
model selection, Table I and summary.md are left out to keep them fast.
"""

from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
BIN = Path(sys.executable).parent
SNAKEMAKE = BIN / "snakemake"
COHORT = ("p01", "p03", "p07")
SPLIT = "split={train: {participants: [p01], objects: [red-cup]}}"
#: One value per selection grid (a grid of one value is a setting: no inner runs), a short bootstrap: the
#: runs keep every fold (the paper's, leave-one-participant-out, the pool) at a fraction of the cost.
SMALL = ("selection={n_components: [2], eps: [4.0], paper_commit: [0.7], llr_commit: [0.9], baseline_C: [1.0], "
         "baseline_commit: [0.7], transfer_C: [0.1], transfer_calibration: [participant], transfer_commit: [0.7]}",
         "evaluation={bootstrap: 100}")
KEYS = ["participant", "object", "condition", "trial"]
#: What differs between two runs of the same inputs: timings (logs, benchmarks).
VOLATILE = ("logs", "benchmarks")


def targets(results: Path) -> list[str]:
    r = results
    return [str(p) for p in (
        r / "trials.parquet", r / "trial_summary.parquet", r / "ingest" / "rejected.tsv",
        r / "folds" / "paper" / "models" / "not_careful.json", r / "folds" / "paper" / "models" / "careful.json",
        r / "report" / "figures" / "fig2_duration_speed.png", r / "report" / "figures" / "fig4_models.png",
        r / "report" / "predictions.csv",
    )]


def snakemake_cmd(logs: Path, results: Path, *extra: str, config: tuple[str, ...] = (), target=None,
                  cores: str = "-c2") -> list[str]:
    """A plain `snakemake` from the project root (it finds workflow/Snakefile and the default profile)."""
    return [
        str(SNAKEMAKE), cores, "--nolock",
        "--config", f"logs={logs}", f"results={results}", SPLIT, *SMALL, *config,
        *extra, "--", *(targets(results) if target is None else target),
    ]


def env() -> dict[str, str]:
    e = dict(os.environ)
    e["PATH"] = f"{BIN}{os.pathsep}{e.get('PATH', '')}"  # the rules call the venv's `carefulness`
    return e


def snakemake(logs: Path, results: Path, *extra: str, timeout: float = 900, **kw) -> subprocess.CompletedProcess:
    return subprocess.run(snakemake_cmd(logs, results, *extra, **kw), cwd=REPO, env=env(),
                          capture_output=True, text=True, timeout=timeout)


def participants_tsv(logs: Path, participants) -> None:
    lines = (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
    rows = [lines[0]] + [ln for ln in lines[1:] if ln.split("\t")[0] in participants]
    (logs / "participants.tsv").write_text("\n".join(rows) + "\n", encoding="utf-8")


def make_cohort(logs: Path, participants=COHORT) -> Path:
    logs.mkdir(parents=True)
    for p in participants:
        shutil.copytree(REPO / "logs" / p, logs / p)
    participants_tsv(logs, participants)
    return logs


def add_participant(logs: Path, p: str) -> None:
    shutil.copytree(REPO / "logs" / p, logs / p)
    row = [ln for ln in (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
           if ln.split("\t")[0] == p]
    with (logs / "participants.tsv").open("a", encoding="utf-8") as fh:
        fh.write(row[0] + "\n")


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


def result_files(results: Path) -> list[Path]:
    """Every file of a results folder but the volatile ones, relative to it."""
    return sorted(p.relative_to(results) for p in results.rglob("*")
                  if p.is_file() and p.relative_to(results).parts[0] not in VOLATILE)


def differing(a: Path, b: Path) -> tuple[list[str], list[str]]:
    """(files present in one folder only, files whose bytes differ) between two results folders."""
    fa, fb = result_files(a), result_files(b)
    only = sorted(str(f) for f in set(fa) ^ set(fb))
    differ = sorted(str(f) for f in set(fa) & set(fb) if (a / f).read_bytes() != (b / f).read_bytes())
    return only, differ


@pytest.fixture(scope="session")
def workflow_runs(tmp_path_factory):
    """Two uninterrupted from-scratch runs (``a``, ``b``) of the small cohort, run concurrently."""
    base = tmp_path_factory.mktemp("workflow")
    logs = make_cohort(base / "logs")
    runs, procs = {}, {}
    for name in ("a", "b"):
        res = base / f"results_{name}"
        procs[name] = subprocess.Popen(snakemake_cmd(logs, res), cwd=REPO, env=env(), stdout=subprocess.PIPE,
                                       stderr=subprocess.STDOUT, text=True)
        runs[name] = res
    outs = {name: p.communicate(timeout=900)[0] for name, p in procs.items()}
    for name, p in procs.items():
        assert p.returncode == 0, f"snakemake run {name} failed:\n{outs[name][-4000:]}"
    return {"base": base, "logs": logs, "a": runs["a"], "b": runs["b"], "out": outs}
