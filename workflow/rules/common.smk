# Shared by every stage: the checks at start, paths, the participants table, and job settings.
import json
import os
import shlex
import sys
from pathlib import Path

from carefulness.config import coerce_overrides, load_schema, participants_problems, schema_problems, workflow_problems
from carefulness.io.layout import check_layout, read_participants

SCHEMAS = Path(workflow.basedir) / "schemas"
# The software of every rule (see the file; ./run uses the uv.lock environment).
ENV = "../envs/carefulness.yaml"


def _stop(problems):
    """Print every problem as one line `error: ...` (as the CLI does) and stop before anything runs."""
    for p in problems:
        print(f"error: {p}", file=sys.stderr)
    sys.exit(1)


# --config values arrive as text when nested (snakemake reads them with YAML's
# BaseLoader): type them as the schema asks, then check the whole config.
_CONFIG_SCHEMA = load_schema(SCHEMAS / "config.schema.yaml")
coerce_overrides(config, workflow.config_settings.overwrite_config or {}, _CONFIG_SCHEMA)
if schema_problems(config, _CONFIG_SCHEMA):
    _stop(schema_problems(config, _CONFIG_SCHEMA))

LOGS = Path(config["logs"])
RESULTS = config["results"].rstrip("/")
PARTICIPANTS_TSV = LOGS / "participants.tsv"


def _code_version():
    """SHA-256 of the package's source: a rule param, so changing the code reruns the jobs.

    Snakemake tracks a rule's own code, not the library its shell command
    calls; without this, results made by older code would look up to date.
    """
    import hashlib

    h = hashlib.sha256()
    src = Path(workflow.basedir).parent / "src" / "carefulness"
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
    """logs/participants.tsv, checked (file and line of every problem); every folder has a row and every row a folder.

    Also checks the config against the logs folder (the training split, see
    carefulness.config.workflow_problems). Stops the workflow on any problem.
    """
    from carefulness.errors import LogFormatError

    problems = list(check_layout(LOGS, conditions=config["conditions"]))
    rows = []
    if PARTICIPANTS_TSV.is_file():
        try:
            rows = read_participants(PARTICIPANTS_TSV)
        except LogFormatError:
            pass  # check_layout named the file and line
    if rows:
        problems += participants_problems(PARTICIPANTS_TSV, rows, load_schema(SCHEMAS / "participants.schema.yaml"))
        problems += workflow_problems(config, rows, LOGS, RESULTS)
    if problems:
        _stop(problems)
    return {r["participant"]: r for r in sorted(rows, key=lambda r: r["participant"])}


PARTICIPANTS = _read_participants()
PARTICIPANT_IDS = list(PARTICIPANTS)
SYNTHETIC = any(r["synthetic"] for r in PARTICIPANTS.values())

# Every job gets the terminal's stderr as fd 3: a job whose log cannot take its
# error line (the log sits on a full disk) writes it there (carefulness.cli.main).
shell.prefix("set -euo pipefail; exec 3>&2; export CAREFULNESS_ERROR_FD=3; ")


def child_config_args():
    """This run's --config overrides (but logs and results) and --configfile files, as options for a snakemake
    that a job starts (the rule graph): it then reads the same config, and passes the same checks at start."""
    items = sorted((workflow.config_settings.overwrite_config or {}).items())
    out = [shlex.quote(f"{k}={json.dumps(v)}") for k, v in items if k not in ("logs", "results")]
    files = [shlex.quote(str(Path(f).resolve())) for f in (workflow.overwrite_configfiles or [])]
    if files:
        out += ["--configfile", *files]
    return " ".join(out)


def rejection_notes():
    """Lines for the terminal after a successful run: how many files were rejected and where they are listed,
    every participant left with no usable trial (all its files rejected), and every fold left untrained."""
    from carefulness.errors import CarefulnessError
    from carefulness.pipeline.manifest import read_manifest

    notes = []
    rejected = Path(RESULTS) / "ingest" / "rejected.tsv"
    n_files = 0
    for p in PARTICIPANT_IDS:
        ingest = Path(RESULTS) / "ingest" / f"{p}.tsv"
        kin = Path(RESULTS) / "kinematics" / f"{p}.tsv"
        if not ingest.is_file():
            continue
        try:
            files = read_manifest(ingest)
            usable = [r for r in read_manifest(kin) if r.accepted] if kin.is_file() else None
        except CarefulnessError:
            continue
        n_files += len(files)
        if usable is not None and files and not usable:
            notes.append(f"warning: participant {p} has no usable trial: all {len(files)} of its files were "
                         f"rejected (each with its reason in {rejected}); it is in no model, prediction or report")
    for f in FOLD_NAMES:
        selection = Path(RESULTS) / "folds" / f / "selection.json"
        try:
            why = json.loads(selection.read_text(encoding="utf-8")).get("untrained") if selection.is_file() else None
        except (OSError, ValueError, AttributeError):
            why = None
        if why:
            notes.append(f"warning: fold {f} was not trained ({why}); its trials have no prediction from it "
                         "(summary.md lists it)")
    if rejected.is_file():
        try:
            n_rejected = len(read_manifest(rejected))
        except CarefulnessError:
            n_rejected = 0
        if n_rejected:
            of = f" of {n_files}" if n_files else ""
            notes.insert(0, f"note: {n_rejected}{of} log files were rejected; {rejected} lists each with its reason")
    return notes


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
    return PARTICIPANTS[participant]["task"]


def synthetic_flag(participant):
    return "--synthetic" if PARTICIPANTS[participant]["synthetic"] else "--no-synthetic"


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

    return folds(config, {p: PARTICIPANTS[p]["task"] for p in PARTICIPANT_IDS})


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
