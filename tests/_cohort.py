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


def truth_rejects(participants) -> set[str]:
    """Files the generator says a reader must reject (logs/synthetic_truth.tsv)."""
    with (REPO / "logs" / "synthetic_truth.tsv").open(encoding="utf-8") as fh:
        return {r["path"] for r in csv.DictReader(fh, delimiter="\t") if r["participant"] in participants and r["reject"]}


def make_logs(root: Path, participants=PARTICIPANTS) -> Path:
    root.mkdir(parents=True)
    for p in participants:
        shutil.copytree(REPO / "logs" / p, root / p)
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


def run_stages(base: Path, cfg: dict[str, Any]) -> dict[str, Any]:
    """Ingest and kinematics of p03 and p07, then collect."""
    logs = make_logs(base / "logs")
    write_still(logs / STILL)
    res = base / "results"
    out = {"logs": logs, "res": res, "ingest": {}, "kin": {}}
    tasks = {"p03": "handover", "p07": "pick-place"}
    for p in PARTICIPANTS:
        # as the workflow calls it: task and synthetic from the participants.tsv row
        out["ingest"][p] = ingest_participant(logs, p, cfg, res / "mcap" / p, res / "ingest" / f"{p}.tsv",
                                              task=tasks[p], synthetic=True)
        out["kin"][p] = kinematics_participant(
            res / "ingest" / f"{p}.tsv", cfg, res / "kinematics" / f"{p}.parquet",
            res / "kinematics" / f"{p}.summary.parquet", res / "kinematics" / f"{p}.tsv",
            res / "kinematics" / f"{p}.stream.parquet",
        )
    out["collect"] = collect(
        [res / "kinematics" / f"{p}.parquet" for p in PARTICIPANTS],
        [res / "kinematics" / f"{p}.summary.parquet" for p in PARTICIPANTS],
        [res / stage / f"{p}.tsv" for stage in ("ingest", "kinematics") for p in PARTICIPANTS],
        res / "trials.parquet", res / "trial_summary.parquet", res / "ingest" / "rejected.tsv",
    )
    return out

