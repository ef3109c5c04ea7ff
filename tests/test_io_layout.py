"""logs/ layout: trial identity from paths, participants.tsv, discovery, layout problems."""

from __future__ import annotations

from pathlib import Path

import pytest

from carefulness.io import LogFormatError, check_layout, discover_trials, identity_from_path, read_participants
from carefulness.trial import TrialId

TSV_HEAD = "participant\ttask\tsynthetic\tnotes\n"


def make_logs(root: Path, rows: str, files: list[str]) -> Path:
    root.mkdir(parents=True, exist_ok=True)
    (root / "participants.tsv").write_text(TSV_HEAD + rows, encoding="utf-8")
    for f in files:
        (root / f).parent.mkdir(parents=True, exist_ok=True)
        (root / f).write_text("0,1,2,3\n")
    return root


def test_identity_from_path() -> None:
    known = ("empty", "full", "half")
    assert identity_from_path("logs/p01/red-cup/full/1_right.csv", conditions=known) == TrialId(
        "p01", "red-cup", "full", "1_right")
    # without a root, only a known condition folder makes the last four parts an identity
    assert identity_from_path("logs/p01/red-cup/full/1_right.csv") is None
    assert identity_from_path("some/deep/folder/take.csv", conditions=known) is None
    assert identity_from_path("/x/logs/p02/mug/empty/trial03.C3D", "/x/logs") == TrialId("p02", "mug", "empty", "trial03")
    assert identity_from_path("/x/logs/p02/mug/trial03.c3d", "/x/logs") is None  # too shallow
    assert identity_from_path("/y/p02/mug/empty/trial03.c3d", "/x/logs") is None  # not under the root
    assert identity_from_path("logs/p01/red-cup/full/notes.md", conditions=known) is None
    assert identity_from_path("full/1.csv") is None
    assert identity_from_path("logs/p01/.red-cup/full/1.csv", conditions=known) is None


def test_read_participants(tmp_path: Path) -> None:
    tsv = tmp_path / "participants.tsv"
    tsv.write_text("# cohort\n" + TSV_HEAD + "p01\thandover\tno\tfirst\n\np02\tpick-place\n"
                   "p03\thandover\tyes\t\n", encoding="utf-8")
    rows = read_participants(tsv)
    assert [r["participant"] for r in rows] == ["p01", "p02", "p03"]
    assert rows[1] == {"participant": "p02", "task": "pick-place", "synthetic": False, "notes": "", "line": 5}
    assert rows[2]["synthetic"] is True and rows[0]["notes"] == "first"


@pytest.mark.parametrize(
    ("body", "line", "words"),
    [
        ("p01\tdancing\tno\t\n", 2, "task 'dancing' of 'p01' is not one of handover, pick-place"),
        ("p01\thandover\tmaybe\t\n", 2, "synthetic 'maybe' of 'p01' is not yes or no"),
        ("p01\thandover\tno\t\np01\tpick-place\tno\t\n", 3, "participant 'p01' is listed twice (also on line 2)"),
        ("p01\thandover\tno\tx\textra\n", 2, "5 tab-separated fields where the header has 4"),
        ("\thandover\n", 2, "participant '' is not a folder name"),
    ],
)
def test_read_participants_errors(tmp_path: Path, body: str, line: int, words: str) -> None:
    tsv = tmp_path / "participants.tsv"
    tsv.write_text(TSV_HEAD + body, encoding="utf-8")
    with pytest.raises(LogFormatError) as info:
        read_participants(tsv)
    assert str(info.value) == f"{tsv}:{line}: {words}"


def test_read_participants_bad_header(tmp_path: Path) -> None:
    tsv = tmp_path / "participants.tsv"
    tsv.write_text("id\ttask\n", encoding="utf-8")
    with pytest.raises(LogFormatError, match=r"participants\.tsv:1: header row must name"):
        read_participants(tsv)


def test_discover_trials(tmp_path: Path) -> None:
    root = make_logs(tmp_path / "logs", "p01\thandover\tno\t\n", [
        "p01/red-cup/full/2_right.csv", "p01/red-cup/full/1_right.CSV", "p01/red-cup/empty/t.c3d",
        "p01/red-cup/empty/t.txt", "p01/red-cup/empty/.hidden.csv", "p01/red-cup/empty/readme.md",
        "p01/.git/x/y.csv", "p01/red-cup/loose.csv"])
    got = [p.relative_to(root).as_posix() for p in discover_trials(root, "p01")]
    assert got == ["p01/red-cup/empty/t.c3d", "p01/red-cup/empty/t.txt",
                   "p01/red-cup/full/1_right.CSV", "p01/red-cup/full/2_right.csv"]
    assert discover_trials(root, "p99") == []


def test_check_layout_clean(tmp_path: Path) -> None:
    root = make_logs(tmp_path / "logs", "p01\thandover\tno\t\n", ["p01/cup/full/1.csv"])
    assert check_layout(root) == []


def test_check_layout_problems(tmp_path: Path) -> None:
    root = make_logs(tmp_path / "logs", "p01\thandover\tno\t\np02\thandover\tno\t\np03\thandover\tno\t\n",
                     ["p01/cup/full/1.csv", "p01/cup/stray.csv", "p03/cup/full/notes.md", "p09/cup/full/1.csv"])
    tsv = root / "participants.tsv"
    msgs = [str(e) for e in check_layout(root)]
    assert msgs == [
        f"{tsv}: folder p09/ has no row in participants.tsv (add: p09<TAB>handover|pick-place<TAB>no<TAB>notes)",
        f"{tsv}:3: participant 'p02' has no folder {root / 'p02'}",
        f"{tsv}:4: participant 'p03' has no log files at p03/<object>/<condition>/<trial>.csv|c3d|txt",
        f"{root / 'p01/cup/stray.csv'}: log file not at <participant>/<object>/<condition>/<trial>.<ext>; it is not read",
    ]


def test_check_layout_missing_tsv(tmp_path: Path) -> None:
    (tmp_path / "logs").mkdir()
    (problem,) = check_layout(tmp_path / "logs")
    assert str(problem).startswith(f"{tmp_path / 'logs' / 'participants.tsv'}: missing participants.tsv")


def test_check_layout_unknown_condition_folders(tmp_path: Path) -> None:
    root = make_logs(tmp_path / "logs", "p01\thandover\tno\t\n",
                     ["p01/red-cup/full/1.csv", "p01/red-cup/medium/1.csv", "p01/mug/half/1.csv"])
    known = ("empty", "full", "half")
    msgs = [str(e) for e in check_layout(root, conditions=known)]
    assert msgs == [f"{root / 'p01' / 'red-cup' / 'medium'}: unknown condition folder 'medium'; the known ones are "
                    "empty, full, half (add it to the conditions table of the config, with its label or null, or "
                    "rename the folder)"]
    assert check_layout(root) == []  # without the table, condition names are not judged
