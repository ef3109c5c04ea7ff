"""Checks shared by the tests of both cohort profiles (realistic and easy)."""

from __future__ import annotations

import csv
from pathlib import Path


def check_participants_tsv(out: Path) -> None:
    """A generated logs/participants.tsv: p01-p06 hand over, p07-p10 pick and place, every row synthetic."""
    with open(out / "participants.tsv", encoding="utf-8", newline="") as f:
        rows = list(csv.DictReader(f, delimiter="\t"))
    assert list(rows[0]) == ["participant", "task", "synthetic", "notes"]
    assert [r["participant"] for r in rows] == [f"p{i:02d}" for i in range(1, 11)]
    assert {r["participant"]: r["task"] for r in rows} == {
        **{f"p{i:02d}": "handover" for i in range(1, 7)}, **{f"p{i:02d}": "pick-place" for i in range(7, 11)}}
    assert all(r["synthetic"] == "yes" and "SYNTHETIC virtual participant" in r["notes"] for r in rows)
