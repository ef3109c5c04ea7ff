"""A tiny copy of the demo cohort run through ingest, kinematics and collect, shared by the pipeline tests.

p03 (legacy CSV, with files the readers must reject) and p07 (pick and place),
plus one still recording that ingest accepts and kinematics rejects.
"""

from __future__ import annotations

import csv
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from carefulness.pipeline.ingest import ingest_participant
from carefulness.pipeline.kinematics import collect, kinematics_participant

REPO = Path(__file__).resolve().parents[1]
PARTICIPANTS = ("p03", "p07")
STILL = "p03/mug/empty/still.csv"


#: Kinds of intended bad file that ingest accepts and the kinematics stage rejects (the notes column of
#: logs/synthetic_truth.tsv starts with the kind): a frozen marker that jumps back, a wrist that hardly moves.
KINEMATICS_REJECTS = ("damaged:", "near-static:")


def truth_rejects(participants, stage: str | None = None) -> set[str]:
    """Files the generator says a reader must reject (logs/synthetic_truth.tsv); ``stage``: only those the
    ``ingest`` or the ``kinematics`` stage rejects."""
    with (REPO / "logs" / "synthetic_truth.tsv").open(encoding="utf-8") as fh:
        rows = [r for r in csv.DictReader(fh, delimiter="\t") if r["participant"] in participants and r["reject"]]
    if stage is not None:
        kinematic = {r["path"] for r in rows if r["reject"].startswith(KINEMATICS_REJECTS)}
        rows = [r for r in rows if (r["path"] in kinematic) == (stage == "kinematics")]
    return {r["path"] for r in rows}


def make_logs(root: Path, participants=PARTICIPANTS, objects=None) -> Path:
    """A logs folder with these participants' folders (only ``objects`` of them, when given) and their rows."""
    root.mkdir(parents=True)
    for p in participants:
        shutil.copytree(REPO / "logs" / p, root / p)
        if objects is not None:
            for o in (root / p).iterdir():
                if o.is_dir() and o.name not in objects:
                    shutil.rmtree(o)
    lines = (REPO / "logs" / "participants.tsv").read_text(encoding="utf-8").splitlines()
    rows = [lines[0]] + [ln for ln in lines[1:] if ln.split("\t")[0] in participants]
    (root / "participants.tsv").write_text("\n".join(rows) + "\n", encoding="utf-8")
    return root


def write_still(path: Path) -> None:
    """A legacy t,x,y,z recording of a hand that never moves (noise only): readable, no reach."""
    rng = np.random.default_rng(0)
    t = np.arange(240) / 120
    pos = np.array([0.1, 0.2, 0.9]) + 0.0001 * rng.normal(size=(t.size, 3))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text("".join(f"{a:.6f},{b:.6f},{c:.6f},{d:.6f}\n" for a, (b, c, d) in zip(t, pos)))


def tasks_of(participants) -> dict[str, str]:
    """participant -> task, from logs/participants.tsv."""
    with (REPO / "logs" / "participants.tsv").open(encoding="utf-8") as fh:
        return {r["participant"]: r["task"] for r in csv.DictReader(fh, delimiter="\t") if r["participant"] in participants}


def run_stages(base: Path, cfg: dict[str, Any], participants=PARTICIPANTS, objects=None) -> dict[str, Any]:
    """Ingest and kinematics of ``participants`` (default p03 and p07, with the still recording in p03; only
    ``objects``' folders when given), then collect."""
    logs = make_logs(base / "logs", participants, objects)
    if "p03" in participants and (objects is None or "mug" in objects):
        write_still(logs / STILL)
    res = base / "results"
    out = {"logs": logs, "res": res, "ingest": {}, "kin": {}}
    tasks = tasks_of(participants)
    for p in participants:
        # as the workflow calls it: task and synthetic from the participants.tsv row
        out["ingest"][p] = ingest_participant(logs, p, cfg, res / "mcap" / p, res / "ingest" / f"{p}.tsv",
                                              task=tasks[p], synthetic=True)
        out["kin"][p] = kinematics_participant(
            res / "ingest" / f"{p}.tsv", cfg, res / "kinematics" / f"{p}.parquet",
            res / "kinematics" / f"{p}.summary.parquet", res / "kinematics" / f"{p}.tsv",
            res / "kinematics" / f"{p}.stream.parquet",
        )
    out["collect"] = collect(
        [res / "kinematics" / f"{p}.parquet" for p in participants],
        [res / "kinematics" / f"{p}.summary.parquet" for p in participants],
        [res / stage / f"{p}.tsv" for stage in ("ingest", "kinematics") for p in participants],
        res / "trials.parquet", res / "trial_summary.parquet", res / "ingest" / "rejected.tsv",
    )
    return out



# --------------------------------------------------------------------------
# folds fitted on a tiny cohort (models and replay tests)
# --------------------------------------------------------------------------

#: Three handover participants (the paper's training three) and one pick-and-place participant, two cups each.
FOLD_PARTICIPANTS = ("p01", "p02", "p03", "p07")
FOLD_OBJECTS = ("red-cup", "plastic-cup", "blue-mug")
#: Tiny grids: some settings with two values (chosen), the others with one (set, not chosen).
TINY_SELECTION = {
    "objective": ["likelihood"], "n_components": [1, 2], "eps": [4.0, 40.0], "paper_commit": [0.6, 0.8],
    "llr_commit": [0.9], "baseline_C": [1.0], "baseline_commit": [0.7], "transfer_C": [1.0],
    "transfer_calibration": ["none", "participant"], "transfer_commit": [0.8],
}
#: The folds fitted: the paper's and p03's leave-one-out (which never saw p03, nor p07: it stands in for
#: lopo-all when p07 is replayed, to keep the tests fast).
TINY_FOLDS = ("paper", "lopo-p03")


def tiny_config() -> dict[str, Any]:
    """The shipped config with tiny selection grids, sparser SEDS samples and a short bootstrap."""
    import copy

    import yaml

    cfg = yaml.safe_load((REPO / "workflow" / "config.yaml").read_text(encoding="utf-8"))
    cfg = copy.deepcopy(cfg)
    cfg["selection"] = {k: list(v) for k, v in TINY_SELECTION.items()}
    cfg["models"]["subsample"] = 12
    cfg["evaluation"]["bootstrap"] = 100
    return cfg


def kinematics_tables(res: Path, participants, kind: str) -> list[Path]:
    """The per-participant kinematics tables (kind: steps or stream) under ``res``."""
    suffix = {"steps": "parquet", "stream": "stream.parquet"}[kind]
    return [res / "kinematics" / f"{p}.{suffix}" for p in participants]


def fit_folds(base: Path, names=TINY_FOLDS) -> dict[str, Any]:
    """Ingest and kinematics of the tiny cohort, then fold data and selection + models for ``names``, as the
    workflow lays them out (``results/folds/<fold>/``)."""
    from carefulness.pipeline.models import fold_data, select_and_fit
    from carefulness.split import folds

    cfg = tiny_config()
    out = run_stages(base, cfg, FOLD_PARTICIPANTS, FOLD_OBJECTS)
    res = out["res"]
    all_folds = folds(cfg, tasks_of(FOLD_PARTICIPANTS))
    out.update(cfg=cfg, folds=all_folds, fold_dir={}, chosen={}, n_train={})
    for name in names:
        f = all_folds[name]
        d = res / "folds" / name
        out["n_train"][name] = fold_data(f, kinematics_tables(res, f.participants, "steps"),
                                         kinematics_tables(res, f.participants, "stream"),
                                         d / "train.parquet", d / "train_stream.parquet")
        out["chosen"][name] = select_and_fit(f, d / "train.parquet", d / "train_stream.parquet", cfg, d)
        out["fold_dir"][name] = d
    return out
