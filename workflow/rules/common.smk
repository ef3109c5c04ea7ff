# Shared by every stage: paths, the participants table, and job settings.
import json
import os
import shlex
from pathlib import Path

import pandas as pd
from snakemake.exceptions import WorkflowError

LOGS = Path(config["logs"])
RESULTS = config["results"].rstrip("/")
PARTICIPANTS_TSV = LOGS / "participants.tsv"
# The software of every rule (see the file; ./run uses the uv.lock environment).
ENV = "../envs/carefulness.yaml"


def _code_version():
    """SHA-256 of the package's source: a rule param, so changing the code reruns the jobs.

    Snakemake tracks a rule's own code, not the library its shell command
    calls; without this, results made by older code would look up to date.
    """
    import hashlib

    h = hashlib.sha256()
    src = Path(workflow.basedir) / "src" / "carefulness"
    for f in sorted(src.rglob("*")):
        rel = f.relative_to(src)
        # The benchmarks and the cohort generator are not part of any job.
        if rel.parts[0] in ("bench", "synth"):
            continue
        if f.is_file() and f.suffix in (".py", ".yaml") and "__pycache__" not in f.parts:
            h.update(rel.as_posix().encode())
            h.update(f.read_bytes())
    return h.hexdigest()[:16]


CODE_VERSION = _code_version()


def _read_participants():
    """logs/participants.tsv, validated; every folder has a row and every row a folder."""
    if not PARTICIPANTS_TSV.is_file():
        raise WorkflowError(
            f"{PARTICIPANTS_TSV}: missing. Each folder under {LOGS}/ needs a row "
            "(participant<TAB>task<TAB>synthetic<TAB>notes); see README 'Adding a participant'."
        )
    table = pd.read_csv(PARTICIPANTS_TSV, sep="\t", dtype=str, keep_default_na=False, comment=None)
    validate(table, "../schemas/participants.schema.yaml")
    from carefulness.io.layout import check_layout

    problems = check_layout(LOGS, conditions=config["conditions"])
    if problems:
        raise WorkflowError("\n".join(str(p) for p in problems))
    return table.set_index("participant", drop=False).sort_index()


PARTICIPANTS = _read_participants()
PARTICIPANT_IDS = PARTICIPANTS.index.tolist()
SYNTHETIC = bool((PARTICIPANTS.get("synthetic", pd.Series(dtype=str)) == "yes").any())

wildcard_constraints:
    participant="|".join(map(lambda p: p.replace(".", r"\."), PARTICIPANT_IDS)) or "NONE",


def settings(*sections):
    """The named config sections as one shell-quoted JSON object (a job's --settings).

    Passing only the sections a job uses means changing, say, the classifier's
    gains does not rerun ingest.
    """
    return shlex.quote(json.dumps({k: config[k] for k in sections}, sort_keys=True))


def participant_files(wildcards):
    """Every log file of a participant, so editing or adding one reruns that participant only."""
    from carefulness.io.layout import discover_trials

    return [str(p) for p in discover_trials(LOGS, wildcards.participant)]


def task_of(participant):
    return PARTICIPANTS.loc[participant, "task"]


def synthetic_flag(participant):
    value = PARTICIPANTS.loc[participant, "synthetic"] if "synthetic" in PARTICIPANTS else "no"
    return "--synthetic" if value == "yes" else "--no-synthetic"


def repeat_option(flag, files):
    """``--flag a --flag b``: a list of files for a CLI option that repeats."""
    return " ".join(f"{flag} {shlex.quote(str(f))}" for f in files)


def parent_of(name):
    """params: the folder of a named input or output file (not hard-coded, per the linter)."""

    def get(wildcards, input, output):
        files = {**dict(input.items()), **dict(output.items())}
        return os.path.dirname(files[name])

    return get


def stem_of(name):
    """params: a named output file without its suffix (figures write <stem>.png and .svg)."""

    def get(wildcards, output):
        return os.path.splitext(dict(output.items())[name])[0]

    return get


def results_of(wildcards, output):
    """params: the results folder, as the grandparent of the rule's first output (results/report/<file>)."""
    return os.path.dirname(os.path.dirname(output[0]))


def _folds():
    """The folds (carefulness.split.folds): the paper's split and, with evaluation.lopo, leave-one-participant-out."""
    from carefulness.split import folds

    return folds(config, {p: PARTICIPANTS.loc[p, "task"] for p in PARTICIPANT_IDS})


FOLDS = _folds()
FOLD_NAMES = list(FOLDS)

wildcard_constraints:
    fold="|".join(map(lambda f: f.replace(".", r"\."), FOLD_NAMES)),


def folds_of(participant):
    """The fold folders that predict a participant: the paper's, and its leave-one-participant-out fold."""
    from carefulness.split import PAPER_FOLD, lopo_fold_of

    names = [PAPER_FOLD]
    lopo = lopo_fold_of(participant, FOLD_NAMES)
    if lopo is not None:
        names.append(lopo)
    return [f"{RESULTS}/folds/{f}" for f in names]
