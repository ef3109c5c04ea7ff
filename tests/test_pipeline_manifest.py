"""Tests of carefulness.pipeline.manifest: one row per input file, stable, lossless TSV."""

from __future__ import annotations

from pathlib import Path

import pytest

from carefulness.errors import StrictModeError, TableError
from carefulness.pipeline.manifest import ManifestRow, read_manifest, reject, write_manifest
from carefulness.schema import MANIFEST_COLUMNS


def test_write_read_tsv_round_trip(tmp_path: Path) -> None:
    rows = [
        ManifestRow("p02", "mug", "full", "2", "p02/mug/full/2.csv", "ingest", "accepted", "", "out/2.mcap"),
        ManifestRow("p01", "red cup", "empty", "1_right", "p01/red cup/empty/1_right.csv", "kinematics", "rejected",
                    'p01/red cup/empty/1_right.csv:3: "quoted", comma; ünïcode'),
        ManifestRow("p01", "", "", "x", "p01/x.csv", "ingest", "rejected", "not in the layout"),
    ]
    path = tmp_path / "m.tsv"
    write_manifest(path, rows)
    back = read_manifest(path)
    assert back == sorted(rows, key=lambda r: (r.participant, r.object, r.condition, r.trial, r.source, r.stage))
    text = path.read_text(encoding="utf-8")
    assert text.splitlines()[0].split("\t") == list(MANIFEST_COLUMNS)
    assert text.endswith("\n") and "\r" not in text
    # the order of the input does not change the file
    write_manifest(tmp_path / "m2.tsv", list(reversed(rows)))
    assert (tmp_path / "m2.tsv").read_bytes() == path.read_bytes()


def test_tabs_and_newlines_in_reason_stay_one_row(tmp_path: Path) -> None:
    rows = [ManifestRow("p01", "o", "c", "t", "s", "ingest", "rejected", "a\tb\nc")]
    write_manifest(tmp_path / "m.tsv", rows)
    assert len((tmp_path / "m.tsv").read_bytes().splitlines()) == 2
    (back,) = read_manifest(tmp_path / "m.tsv")
    assert back.reason == "a b c"


def test_carriage_return_in_reason_stays_one_row(tmp_path: Path) -> None:
    rows = [ManifestRow("p01", "o", "c", "t", "s", "ingest", "rejected", "line 3: 'x\r' garbled\r\nrest")]
    write_manifest(tmp_path / "m.tsv", rows)
    (back,) = read_manifest(tmp_path / "m.tsv")
    assert back.status == "rejected" and "\r" not in back.reason


def test_write_tsv_empty(tmp_path: Path) -> None:
    write_manifest(tmp_path / "m.tsv", [])
    assert read_manifest(tmp_path / "m.tsv") == []
    assert (tmp_path / "m.tsv").read_text() == "\t".join(MANIFEST_COLUMNS) + "\n"


def test_read_tsv_refuses_other_files(tmp_path: Path) -> None:
    f = tmp_path / "x.tsv"
    f.write_text("a\tb\n1\t2\n")
    with pytest.raises(TableError, match=r"x\.tsv:1: not a carefulness manifest"):
        read_manifest(f)
    with pytest.raises(TableError, match=r"none\.tsv: no such manifest"):
        read_manifest(tmp_path / "none.tsv")
    (tmp_path / "empty.tsv").write_text("")
    with pytest.raises(TableError, match=r"empty\.tsv: empty file, not a carefulness manifest"):
        read_manifest(tmp_path / "empty.tsv")
    good = tmp_path / "short.tsv"
    good.write_text("\t".join(MANIFEST_COLUMNS) + "\np01\to\n")
    with pytest.raises(TableError, match=r"short\.tsv:2: 2 fields, expected 9"):
        read_manifest(good)


def test_reject_marks_the_row_or_raises_in_strict_mode() -> None:
    row = ManifestRow("p01", "o", "full", "1", "p01/o/full/1.csv", "ingest", "accepted")
    with pytest.raises(StrictModeError, match=r"^p01/o/full/1\.csv:3: bad line \(strict: true makes every rejected"):
        reject(row, "p01/o/full/1.csv:3: bad line", strict=True)
    assert row.accepted
    assert reject(row, "p01/o/full/1.csv:3: bad line", strict=False) is row
    assert (row.status, row.reason, row.accepted) == ("rejected", "p01/o/full/1.csv:3: bad line", False)

